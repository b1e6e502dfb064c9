"""``rliac-data recover``: the intact part of a damaged or cut-short MCAP file, as a sound file.

Like ``mcap recover``, the file is read in order without its summary
(:func:`rliac_data.mcap.damage.walk`): every record of every intact chunk
is kept, and of a chunk cut short, every whole record. A damaged chunk
loses every message with a log time in its range (from the summary's chunk
index when the summary is intact, else from the chunk's own header), so a
frame whose messages straddle it is dropped whole; a cut loses the last
stamp read (its frame may have had more messages). The summary, the
message and chunk indexes and the statistics are rebuilt by
:class:`rliac_data.mcap.chunked.ChunkedWriter`; readable metadata records
are kept, and the ``rliac`` record is rewritten: frame count, eval split,
a new content hash (so no cache or result of the damaged file is reused)
and a ``recovered`` note. Where the cut took the ``rliac`` record with it,
a new one is made from the messages (camera from camera_info) and the
note says what was assumed.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from mcap.reader import SeekingReader
from mcap.records import Channel, Header, McapRecord, Message, Metadata, Schema
from mcap.summary import Summary

from rliac_data import schema
from rliac_data.errors import DatasetError
from rliac_data.files import atomic_path
from rliac_data.mcap import damage, messages
from rliac_data.mcap.chunked import ChunkedWriter
from rliac_data.mcap.typestore import deserialize
from rliac_data.version import __version__


@dataclass(frozen=True)
class TopicCount:
    """Messages of one topic: kept, and lost (None = unknown: no summary to count from)."""

    topic: str
    kept: int
    lost: int | None


@dataclass
class RecoverReport:
    """What :func:`recover` kept and lost.

    Attributes:
        source, output: the files.
        frames_kept: frames written.
        frames_lost: frames of the source that were not (None = unknown).
        topics: per topic, messages kept and lost.
        damage: what was found, in file order.
        metadata: ``kept`` or what was rebuilt of the ``rliac`` record.
        origin_ns: first message time, so damage reads as seconds into the recording.
    """

    source: str
    output: str
    frames_kept: int = 0
    frames_lost: int | None = None
    topics: list[TopicCount] = field(default_factory=list)
    damage: list[damage.Damage] = field(default_factory=list)
    metadata: str = "kept"
    origin_ns: int | None = None


@dataclass
class _Scan:
    """Pass 1: the damage and the log-time ranges it loses."""

    damage: list[damage.Damage] = field(default_factory=list)
    lost: list[tuple[float, float]] = field(default_factory=list)
    header: Header | None = None
    compression: str = ""


def _open_summary(stream: IO[bytes], size: int) -> Summary | None:
    """The summary when footer and summary are intact, else None."""
    if damage.check_end(stream, size) is not None:
        return None
    try:
        stream.seek(0)
        return SeekingReader(stream).get_summary()
    except Exception:  # the mcap library raises assorted errors on garbage
        return None


def _scan(stream: IO[bytes], size: int, summary: Summary | None) -> _Scan:
    """Walk once: damage, and the [start, end] log-time range (ns) each loses."""
    scan = _Scan()
    last = -math.inf  # latest log time of a message read
    open_ranges: list[int] = []  # lost ranges waiting for the next message's time
    for item in damage.walk(stream, size, summary=summary):
        if isinstance(item, damage.Damage):
            scan.damage.append(item)
            if item.what == "truncated":
                scan.lost.append((last, math.inf))
            elif item.start_ns is not None and item.end_ns is not None:
                low, high = float(item.start_ns), float(item.end_ns)
                if summary is None:  # a header's times may be damaged: within the neighbours
                    low = max(low, last)
                    open_ranges.append(len(scan.lost))
                scan.lost.append((low, high))
            else:
                open_ranges.append(len(scan.lost))
                scan.lost.append((last, math.inf))
        elif isinstance(item, Message):
            for k in open_ranges:
                low, high = scan.lost[k]
                scan.lost[k] = (min(low, item.log_time), min(high, item.log_time))
            open_ranges.clear()
            last = max(last, item.log_time)
        elif isinstance(item, Header):
            scan.header = item
    if summary is not None and summary.chunk_indexes:
        scan.compression = summary.chunk_indexes[0].compression
    return scan


def _records(stream: IO[bytes], size: int, summary: Summary | None) -> Iterator[McapRecord]:
    for item in damage.walk(stream, size, summary=summary):
        if not isinstance(item, damage.Damage):
            yield item


def recover(
    source: str | os.PathLike[str], output: str | os.PathLike[str], *, force: bool = False
) -> RecoverReport:
    """Write the intact part of ``source`` to ``output`` (see the module docstring).

    Args:
        source: a damaged or cut-short MCAP file (an intact one is copied anew).
        output: the recovered file (``.mcap``), written atomically.
        force: overwrite ``output``.

    Raises:
        DatasetError: ``source`` is missing or no MCAP file, ``output`` exists
            without ``force``, or no whole frame is left (no output is written).
    """
    src, out = Path(source), Path(output)
    if not src.is_file():
        msg = f"{src}: no such file"
        raise DatasetError(msg)
    if out.suffix != ".mcap":
        msg = f"{out}: expected a file name ending in .mcap"
        raise DatasetError(msg)
    if out.exists() and not force:
        msg = f"{out}: exists; pass --force to overwrite it"
        raise DatasetError(msg)
    if out.resolve() == src.resolve():
        msg = f"{out}: is the damaged file itself; write the recovered file elsewhere"
        raise DatasetError(msg)
    size = src.stat().st_size
    report = RecoverReport(str(src), str(out))
    with open(src, "rb") as stream:
        if stream.read(len(damage.MAGIC)) != damage.MAGIC:
            msg = f"{src}: not an MCAP file (it does not start with the MCAP magic bytes)"
            raise DatasetError(msg)
        summary = _open_summary(stream, size)
        scan = _scan(stream, size, summary)
        end = damage.check_end(stream, size)
        if end is not None and not any(d.what == end.what for d in scan.damage):
            scan.damage.append(end)  # after the data (a cut summary): no message is lost
        report.damage = scan.damage
        if summary is not None and summary.statistics is not None:
            report.origin_ns = summary.statistics.message_start_time
        out.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(out, clean=True) as tmp, open(tmp, "wb") as sink:
            _Copy(stream, size, summary, scan, report).run(sink)
    return report


class _Copy:
    """Pass 2: the kept records into a new file, the metadata rewritten."""

    def __init__(
        self,
        stream: IO[bytes],
        size: int,
        summary: Summary | None,
        scan: _Scan,
        report: RecoverReport,
    ) -> None:
        self.stream, self.size, self.summary, self.scan, self.report = (
            stream,
            size,
            summary,
            scan,
            report,
        )
        self.schemas: dict[int, Schema] = dict(summary.schemas) if summary else {}
        self.channels: dict[int, Channel] = dict(summary.channels) if summary else {}
        self.new_schema: dict[int, int] = {}
        self.new_channel: dict[int, int] = {}
        self.kept: dict[str, int] = {}
        self.dropped: dict[str, int] = {}
        self.frames: list[tuple[str, int]] = []
        self.metadata: list[Metadata] = []
        self.camera_info: Any = None

    def _lost(self, log_time: int) -> bool:
        return any(low <= log_time <= high for low, high in self.scan.lost)

    def _channel(self, writer: ChunkedWriter, old: int) -> int | None:
        new = self.new_channel.get(old)
        if new is not None:
            return new
        channel = self.channels.get(old)
        if channel is None:
            return None
        sch = self.schemas.get(channel.schema_id)
        schema_id = 0
        if sch is not None:
            schema_id = self.new_schema.get(sch.id, 0)
            if not schema_id:
                schema_id = writer.register_schema(
                    name=sch.name, encoding=sch.encoding, data=sch.data
                )
                self.new_schema[sch.id] = schema_id
        new = writer.register_channel(
            topic=channel.topic,
            message_encoding=channel.message_encoding,
            schema_id=schema_id,
            metadata=channel.metadata,
        )
        self.new_channel[old] = new
        return new

    def run(self, sink: IO[bytes]) -> None:
        compression = {"": "none", "zstd": "zstd", "lz4": "lz4"}.get(self.scan.compression, "zstd")
        writer = ChunkedWriter(sink, compression=compression, content_hash=True)
        header = self.scan.header
        writer.start(
            profile=header.profile if header is not None else schema.PROFILE,
            library=f"rliac {__version__} (rliac-data recover)",
        )
        try:
            for record in _records(self.stream, self.size, self.summary):
                if isinstance(record, Schema):
                    self.schemas.setdefault(record.id, record)
                elif isinstance(record, Channel):
                    self.channels.setdefault(record.id, record)
                elif isinstance(record, Metadata):
                    self.metadata.append(record)
                elif isinstance(record, Message):
                    self._message(writer, record)
            if not self.frames:
                found = "; ".join(d.describe(self.report.origin_ns) for d in self.report.damage)
                msg = f"{self.report.source}: nothing to recover: no whole frame is left ({found or 'no frames'})"
                raise DatasetError(msg)
            writer.flush()
            for name, data in self._metadata(writer.content_hash):
                writer.add_metadata(name, data)
            writer.finish()
        except BaseException:
            writer.abort()
            raise

    def _message(self, writer: ChunkedWriter, record: Message) -> None:
        channel = self.channels.get(record.channel_id)
        topic = channel.topic if channel is not None else f"channel {record.channel_id}"
        new = None if self._lost(record.log_time) else self._channel(writer, record.channel_id)
        if new is None:
            self.dropped[topic] = self.dropped.get(topic, 0) + 1
            return
        writer.add_message(
            new, log_time=record.log_time, data=record.data, publish_time=record.publish_time
        )
        self.kept[topic] = self.kept.get(topic, 0) + 1
        if topic == schema.FRAME.name:
            name = str(deserialize(record.data, schema.FRAME.msgtype).data)
            self.frames.append((name, record.log_time))
        if self.report.origin_ns is None:
            self.report.origin_ns = record.log_time
        elif topic == schema.CAMERA_INFO.name and self.camera_info is None:
            self.camera_info = deserialize(record.data, schema.CAMERA_INFO.msgtype)

    def _metadata(self, content_hash: str) -> list[tuple[str, dict[str, str]]]:
        """The metadata records to write: ``rliac`` rewritten, ``rliac.index`` rebuilt."""
        report = self.report
        old = next(
            (dict(m.metadata) for m in self.metadata if m.name == schema.METADATA_NAME), None
        )
        meta = old if old is not None else self._rebuilt_meta()
        names = {n for n, _ in self.frames}
        report.frames_kept = len(self.frames)
        if old is not None and old.get("frame_count", "").isdigit():
            report.frames_lost = int(old["frame_count"]) - len(self.frames)
        elif self.summary is not None and self.summary.statistics is not None:
            frame_ids = [
                i for i, c in self.summary.channels.items() if c.topic == schema.FRAME.name
            ]
            counts = self.summary.statistics.channel_message_counts
            report.frames_lost = sum(counts.get(i, 0) for i in frame_ids) - len(self.frames)
        report.topics = self._topic_counts()
        split = [n for n in json.loads(meta.get("eval_split", "[]")) if n in names]
        note = {
            "source": Path(report.source).name,
            "source_content_hash": (old or {}).get("content_hash", ""),
            "frames_kept": report.frames_kept,
            "frames_lost": report.frames_lost,
            "damage": [d.describe(report.origin_ns) for d in report.damage],
            "metadata": report.metadata,
            "tool": f"rliac-data recover {__version__}",
        }
        meta.update(
            frame_count=str(len(self.frames)),
            eval_split=json.dumps(split),
            content_hash=content_hash,
            recovered=json.dumps(note),
        )
        out = [
            (schema.METADATA_NAME, meta),
            (
                schema.INDEX_METADATA_NAME,
                {"frames": json.dumps(self.frames, separators=(",", ":"))},
            ),
        ]
        fixed = (schema.METADATA_NAME, schema.INDEX_METADATA_NAME)
        out += [(m.name, dict(m.metadata)) for m in self.metadata if m.name not in fixed]
        return out

    def _rebuilt_meta(self) -> dict[str, str]:
        """A ``rliac`` record from the messages, for a file whose own was lost with its end."""
        topics = set(self.kept)
        assumed = ["dataset name from the file name", "source format unknown", "depth metric (mm)"]
        meta = {
            "schema_version": schema.SCHEMA_VERSION,
            "kind": "dataset" if schema.RGB.name in topics else "layer",
            "dataset_name": Path(self.report.source).stem,
            "source_format": "unknown",
            "converter": "rliac-data recover",
            "converter_version": __version__,
            "depth_unit": schema.DEPTH_UNIT,
            "depth_metric": "true",
            "poses": "measured" if schema.POSE.name in topics else "none",
            "intrinsics": "calibrated",
            "segmentation_profile": "",
            "source_content_hash": "",
            "layer_name": "",
            "eval_split": "[]",
            "areas": "[]",
        }
        if schema.POSE.name in topics:
            assumed.append("poses measured")
        if self.camera_info is not None:
            meta["camera"] = json.dumps(messages.camera_from_info(self.camera_info).to_dict())
        else:
            assumed.append("no camera (no camera_info message kept)")
        self.report.metadata = "rebuilt from the messages (" + "; ".join(assumed) + ")"
        return meta

    def _topic_counts(self) -> list[TopicCount]:
        expected: dict[str, int] = {}
        if self.summary is not None and self.summary.statistics is not None:
            for cid, n in self.summary.statistics.channel_message_counts.items():
                channel = self.summary.channels.get(cid)
                if channel is not None:
                    expected[channel.topic] = expected.get(channel.topic, 0) + n
        topics = sorted(set(self.kept) | set(self.dropped) | set(expected))
        out = []
        for t in topics:
            kept = self.kept.get(t, 0)
            lost = expected[t] - kept if t in expected else None  # None: the cut took the count
            out.append(TopicCount(t, kept, lost))
        return out


def format_report(report: RecoverReport) -> str:
    """The lines ``rliac-data recover`` prints: the damage, per-topic counts, a summary."""
    lines = [f"{report.source}: {d.describe(report.origin_ns)}" for d in report.damage]
    if not report.damage:
        lines.append(f"{report.source}: no damage found; written anew")
    width = max((len(t.topic) for t in report.topics), default=5)
    lines.append(f"  {'topic':<{width}}  {'kept':>7}  {'lost':>7}")
    for t in report.topics:
        lost = "?" if t.lost is None else str(t.lost)
        lines.append(f"  {t.topic:<{width}}  {t.kept:>7}  {lost:>7}")
    lost = (
        "lost unknown (the cut took the summary that counted them)"
        if report.frames_lost is None
        else f"{report.frames_lost} lost"
    )
    lines.append(
        f"{report.output}: {report.frames_kept} frames kept, {lost}"
        + ("" if report.metadata == "kept" else f"; metadata {report.metadata}")
    )
    return "\n".join(lines)


__all__ = ["RecoverReport", "TopicCount", "format_report", "recover"]
