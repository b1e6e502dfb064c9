"""The chunked MCAP writer against the mcap library's own readers (CRCs checked) and hashlib."""

from __future__ import annotations

import hashlib
import io

import numpy as np
import pytest
from mcap.reader import SeekingReader
from mcap.stream_reader import StreamReader

from rliac_data.errors import DatasetError
from rliac_data.mcap.chunked import ChunkedWriter


def _write(compression: str, chunk_size: int) -> tuple[bytes, str, list[tuple[str, int, bytes]]]:
    rng = np.random.default_rng(0)
    sent = []
    buf = io.BytesIO()
    w = ChunkedWriter(buf, compression=compression, chunk_size=chunk_size, content_hash=True)
    w.start(profile="ros2", library="test")
    sid = w.register_schema(name="std_msgs/msg/String", encoding="ros2msg", data=b"string data")
    channels = {t: w.register_channel(topic=t, message_encoding="cdr", schema_id=sid, metadata={})
                for t in ("/a", "/b")}  # fmt: skip
    for i in range(200):
        topic = "/a" if i % 3 else "/b"
        data = rng.integers(0, 4, int(rng.integers(1, 5000)), dtype=np.uint8).tobytes()
        w.add_message(channels[topic], log_time=1000 + i, data=data, publish_time=1000 + i)
        sent.append((topic, 1000 + i, data))
    w.flush()
    digest = w.content_hash
    w.add_metadata("m", {"k": "v"})
    w.finish()
    w.finish()  # safe twice
    return buf.getvalue(), digest, sent


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
@pytest.mark.parametrize("chunk_size", [3000, 1 << 22])
def test_the_mcap_library_reads_back_every_message(compression: str, chunk_size: int) -> None:
    data, digest, sent = _write(compression, chunk_size)
    records = list(StreamReader(io.BytesIO(data), validate_crcs=True).records)
    got = [(m.log_time, m.data) for m in records if type(m).__name__ == "Message"]
    assert got == [(t, d) for _, t, d in sent]
    reader = SeekingReader(io.BytesIO(data), validate_crcs=True)
    summary = reader.get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == 200
    if chunk_size == 3000:
        assert summary.statistics.chunk_count > 10
    assert {c.compression for c in summary.chunk_indexes} == {
        "" if compression == "none" else compression
    }
    by_topic = [
        (c.topic, m.log_time, m.data) for _, c, m in reader.iter_messages(log_time_order=True)
    ]
    assert by_topic == sent
    # random access by time through the chunk and message indexes
    one = list(reader.iter_messages(topics=["/b"], starting_at=1090, ending_before=1100))
    assert [m.log_time for _, _, m in one] == [
        t for topic, t, _ in sent if topic == "/b" and 1090 <= t < 1100
    ]
    assert [m.name for m in reader.iter_metadata()] == ["m"]
    h = hashlib.sha256()
    for topic, t, d in sent:
        h.update(topic.encode())
        h.update(t.to_bytes(8, "little", signed=True))
        h.update(d)
    assert digest == h.hexdigest()


def test_bad_options_are_refused() -> None:
    with pytest.raises(DatasetError, match="compression among zstd, lz4, none"):
        ChunkedWriter(io.BytesIO(), compression="gzip")
    with pytest.raises(DatasetError, match="positive chunk size"):
        ChunkedWriter(io.BytesIO(), chunk_size=0)
