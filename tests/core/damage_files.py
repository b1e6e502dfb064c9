"""Files damaged on purpose, and what the mcap library itself says of them (the reference)."""

from __future__ import annotations

import io
from collections import defaultdict
from pathlib import Path

import numpy as np
from conftest import make_frames
from mcap.data_stream import ReadDataStream
from mcap.reader import make_reader
from mcap.records import Chunk, ChunkIndex
from mcap.stream_reader import breakup_chunk
from mcap.writer import CompressionType, Writer

from rliac_data.camera import Camera
from rliac_data.grid import OccupancyGrid
from rliac_data.mcap.writer import DatasetWriter

#: Bytes of messages per chunk: one or two 64x48 frames, so a dozen frames make many chunks.
CHUNK_BYTES = 12_000
FRAMES = 10
COMPRESSIONS = ("zstd", "lz4", "none")
_LIBRARY = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}


def write_ours(path: Path, compression: str) -> Path:
    """A dataset of :data:`FRAMES` frames through our DatasetWriter."""
    camera = Camera.kinect(64, 48)
    frames = make_frames(FRAMES, width=camera.width, height=camera.height)
    with DatasetWriter(
        path,
        dataset_name="damaged",
        camera=camera,
        compression=compression,
        chunk_size=CHUNK_BYTES,
    ) as w:
        w.write_map(OccupancyGrid(np.full((20, 30), -1, np.int8), 0.05, -0.5, -0.5))
        for f in frames:
            w.write_frame(f)
        w.set_eval_split([frames[-1].name, frames[0].name])
    return path


def rewrite_with_library(source: Path, path: Path, compression: str) -> Path:
    """The same records written by the mcap library's own Writer (its chunking, CRCs, indexes)."""
    with open(source, "rb") as f, open(path, "wb") as out:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        writer = Writer(out, chunk_size=CHUNK_BYTES, compression=_LIBRARY[compression])
        writer.start(profile="ros2", library="mcap test")
        schema_ids = {
            k: writer.register_schema(s.name, s.encoding, s.data)
            for k, s in summary.schemas.items()
        }
        channel_ids = {
            k: writer.register_channel(
                c.topic, c.message_encoding, schema_ids[c.schema_id], c.metadata
            )
            for k, c in summary.channels.items()
        }
        for _, channel, m in reader.iter_messages(log_time_order=False):
            writer.add_message(channel_ids[channel.id], m.log_time, m.data, m.publish_time)
        for record in reader.iter_metadata():
            writer.add_metadata(record.name, record.metadata)
        writer.finish()
    return path


def chunk_indexes(path: Path) -> list[ChunkIndex]:
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    return list(summary.chunk_indexes)


def frames_of(path: Path) -> dict[int, tuple[str, list[tuple[str, bytes]]]]:
    """stamp -> (frame name, sorted (topic, data) of every message at that stamp), by the mcap library."""
    by_stamp: dict[int, list[tuple[str, bytes]]] = defaultdict(list)
    names: dict[int, str] = {}
    with open(path, "rb") as f:
        for _, channel, m in make_reader(f, validate_crcs=True).iter_messages():
            by_stamp[m.log_time].append((channel.topic, bytes(m.data)))
            if channel.topic == "/frame":
                names[m.log_time] = bytes(m.data)[8:-1].decode()  # CDR string: header, length, NUL
    return {s: (names[s], sorted(by_stamp[s])) for s in names}


def library_damaged(data: bytes, indexes: list[ChunkIndex]) -> list[ChunkIndex]:
    """The chunks of ``data`` that the mcap library cannot read back with CRC checks."""
    bad = []
    for index in indexes:
        raw = data[index.chunk_start_offset + 9 : index.chunk_start_offset + index.chunk_length]
        try:
            chunk = Chunk.read(ReadDataStream(io.BytesIO(raw)))
            breakup_chunk(chunk, validate_crc=True)
            ok = (
                chunk.message_start_time == index.message_start_time
                and chunk.message_end_time == index.message_end_time
            )
        except Exception:  # the library's own verdict: unreadable
            ok = False
        if not ok:
            bad.append(index)
    return bad


def flip(data: bytes, index: ChunkIndex, at: float, bits: int) -> bytes:
    """``data`` with ``bits`` (1..255) xored into one byte of chunk ``index``'s compressed records.

    Args:
        at: where in the records, 0..1.
    """
    head = 9 + 8 + 8 + 8 + 4 + 4 + len(index.compression) + 8
    start = index.chunk_start_offset + head
    pos = start + min(int(at * index.compressed_size), index.compressed_size - 1)
    out = bytearray(data)
    out[pos] ^= bits
    return bytes(out)
