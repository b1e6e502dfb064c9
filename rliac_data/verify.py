"""Full check of a unified MCAP file: records, CRCs, messages, frame structure."""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from mcap.reader import SeekingReader
from mcap.records import Channel, McapRecord, Message, Metadata, Schema

from rliac_data import schema
from rliac_data.errors import DatasetError
from rliac_data.mcap import messages
from rliac_data.mcap.damage import MAGIC, Damage, check_end, walk
from rliac_data.mcap.images import image_array

_IMAGE_TOPICS = (schema.RGB.name, schema.DEPTH.name, schema.GT_SALIENCY.name, schema.SEG_MASK.name)


@dataclass
class VerifyReport:
    """What :func:`verify` found.

    Attributes:
        path: the file.
        messages: messages decoded.
        frames: frames found (``/frame`` messages).
        problems: one line per problem; empty when the file is sound.
    """

    path: str
    messages: int = 0
    frames: int = 0
    problems: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when no problem was found."""
        return not self.problems


@dataclass
class _FrameCheck:
    name: str
    stamp: int
    sizes: dict[str, tuple[int, int]] = field(default_factory=dict)


def _check_frame(frame: _FrameCheck, kind: str, report: VerifyReport) -> None:
    where = f"frame {frame.name} ({frame.stamp} ns)"
    if kind == "dataset":
        for topic in (schema.RGB.name, schema.DEPTH.name, schema.CAMERA_INFO.name):
            if topic not in frame.sizes:
                report.problems.append(f"{where}: no {topic} at the frame's stamp")
    sizes = set(frame.sizes.values())
    if len(sizes) > 1:
        detail = ", ".join(f"{t} {w}x{h}" for t, (w, h) in sorted(frame.sizes.items()))
        report.problems.append(f"{where}: inconsistent image sizes: {detail}")


class _Decoders:
    """Message decoders built from the schemas the file itself holds.

    A ``ros2msg`` schema is parsed with rosbags into a type store of the
    file's own, so a message is decoded as the writer defined it (a foreign
    file's types need not be ours). A schema that cannot be parsed, or a
    channel in another encoding, is one problem, not one per message.
    """

    def __init__(self, report: VerifyReport) -> None:
        from rosbags.typesys import Stores, get_typestore

        self.report = report
        self.store = get_typestore(Stores.EMPTY)
        self.ok: dict[int, str] = {}  # schema id -> type name
        self.refused: set[int] = set()  # channel ids already reported

    def add_schema(self, sch: Schema) -> None:
        from rosbags.typesys import get_types_from_msg

        if sch.encoding != schema.SCHEMA_ENCODING:
            return  # reported once per channel that uses it
        try:
            typs = get_types_from_msg(sch.data.decode(), sch.name)
            self.store.register({k: v for k, v in typs.items() if k not in self.store.fielddefs})
        except Exception as err:  # rosbags raises several kinds on a bad definition
            first = (str(err).splitlines() or [type(err).__name__])[0]
            self.report.problems.append(
                f"schema {sch.name}: its definition cannot be parsed ({first})"
            )
            return
        self.ok[sch.id] = sch.name

    def decode(self, channel: Channel, sch: Schema, data: bytes) -> Any | None:
        """The message, or None when its channel cannot be decoded (reported once)."""
        if channel.message_encoding != schema.MESSAGE_ENCODING or sch.id not in self.ok:
            if channel.id not in self.refused:
                self.refused.add(channel.id)
                if channel.message_encoding != schema.MESSAGE_ENCODING:
                    self.report.problems.append(
                        f"{channel.topic}: messages in {channel.message_encoding or 'no encoding'} "
                        f"({sch.encoding or 'no'} schema {sch.name}), expected ROS 2 cdr"
                    )
            return None
        return self.store.deserialize_cdr(data, sch.name)


def verify(path: str | os.PathLike[str]) -> VerifyReport:
    """Read every record of ``path`` with CRC checks and decode every message.

    Checks that each frame has rgb, depth and camera_info at the frame's
    stamp with consistent sizes, that header stamps equal log times, that
    stamps never decrease and that the ``rliac`` metadata is present. Messages
    are decoded with the schemas the file holds. A file without the ``rliac``
    metadata record is no unified dataset: that comes first in the problems.

    Raises:
        DatasetError: when the file does not exist.
    """
    p = Path(path)
    if not p.is_file():
        msg = f"{p}: no such file"
        raise DatasetError(msg)
    report = VerifyReport(str(p))
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    meta: dict[str, str] | None = None
    index: list[Any] | None = None
    last_time = -1
    frame: _FrameCheck | None = None
    frames: list[_FrameCheck] = []  # checked at the end: the metadata (kind) comes last
    names: set[str] = set()
    decoders = _Decoders(report)
    damage: list[Damage] = []
    with open(p, "rb") as stream:
        for record in _records(p, stream, damage, schemas, channels, decoders):
            if isinstance(record, Schema):
                if record.id not in schemas:
                    decoders.add_schema(record)
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Metadata):
                if record.name == schema.METADATA_NAME:
                    meta = dict(record.metadata)
                elif record.name == schema.INDEX_METADATA_NAME:
                    try:
                        index = json.loads(record.metadata.get("frames", "[]"))
                    except ValueError:
                        report.problems.append(f"{record.name}: its frame list does not parse")
            elif isinstance(record, Message):
                report.messages += 1
                channel = channels.get(record.channel_id)
                if channel is None:
                    report.problems.append(f"message on unknown channel {record.channel_id}")
                    continue
                if record.log_time < last_time:
                    report.problems.append(
                        f"{channel.topic} at {record.log_time} ns: stamps decrease"
                    )
                last_time = record.log_time
                sch = schemas.get(channel.schema_id)
                if sch is None:
                    report.problems.append(f"{channel.topic}: channel without schema")
                    continue
                try:
                    message: Any = decoders.decode(channel, sch, record.data)
                except Exception as err:
                    report.problems.append(
                        f"{channel.topic} at {record.log_time} ns: does not decode as "
                        f"{sch.name} ({err})"
                    )
                    continue
                if message is None:
                    continue
                hdr = getattr(message, "header", None)
                if hdr is not None and messages.stamp_ns(hdr.stamp) != record.log_time:
                    report.problems.append(
                        f"{channel.topic} at {record.log_time} ns: header stamp "
                        f"{messages.stamp_ns(hdr.stamp)} ns differs from log time"
                    )
                if channel.topic == schema.FRAME.name:
                    name = str(message.data)
                    if name in names:
                        report.problems.append(f"frame name {name!r} appears twice")
                    names.add(name)
                    report.frames += 1
                    frame = _FrameCheck(name, record.log_time)
                    frames.append(frame)
                elif frame is not None and record.log_time == frame.stamp:
                    if channel.topic in _IMAGE_TOPICS or channel.topic.startswith(
                        schema.SALIENCY_PREFIX
                    ):
                        try:
                            arr = image_array(message)
                        except DatasetError as err:
                            report.problems.append(f"frame {frame.name}: {channel.topic}: {err}")
                            continue
                        frame.sizes[channel.topic] = (arr.shape[1], arr.shape[0])
                    elif channel.topic == schema.CAMERA_INFO.name:
                        frame.sizes[channel.topic] = (int(message.width), int(message.height))
    lost = [(d.start_ns, d.end_ns) for d in damage if d.start_ns is not None]
    truncated = bool(damage) and damage[-1].what == "truncated"
    # The last frame before a cut may have lost its last messages.
    cut = frames[-1].stamp if truncated and frames else None
    for each in frames:
        if any(a <= each.stamp <= b for a, b in lost if b is not None) or each.stamp == cut:
            continue  # its messages are in the damage, named first
        _check_frame(each, meta_kind(meta), report)
    if damage:  # first: the damage explains what follows
        origin = frames[0].stamp if frames else None
        lines = [f"damaged: {d.describe(origin)}" for d in damage]
        lines.append(
            f"`rliac-data recover {p} OUT.mcap` keeps the intact part and rebuilds the rest"
        )
        if meta is None:
            lines.append("no 'rliac' metadata record could be read (lost with the damaged part)")
        report.problems[:0] = lines
    elif meta is None:  # first: it says why the rest does not look like a dataset
        report.problems.insert(
            0,
            "no 'rliac' metadata record: not a unified dataset (rliac-data convert makes one)",
        )
    if meta is not None and not damage and int(meta.get("frame_count", "-1")) != report.frames:
        report.problems.append(
            f"metadata frame_count {meta.get('frame_count')} but {report.frames} frames found"
        )
    if index is not None and not damage and len(index) != report.frames:
        report.problems.append(f"frame index lists {len(index)} frames, file has {report.frames}")
    return report


def _records(
    path: Path,
    stream: IO[bytes],
    damage: list[Damage],
    schemas: dict[int, Schema],
    channels: dict[int, Channel],
    decoders: _Decoders,
) -> Iterator[McapRecord]:
    """The records of ``path`` in file order, damage collected into ``damage``.

    The footer and summary are checked first; an intact summary's schemas and
    channels are known from the start (a damaged first chunk does not hide them).
    """
    size = path.stat().st_size
    end = check_end(stream, size)
    summary = None
    if end is not None:
        if end.what != "truncated":  # a cut is found by the walk, at its place
            damage.append(end)
    else:
        try:
            stream.seek(0)
            summary = SeekingReader(stream).get_summary()
        except Exception as err:  # the mcap library raises assorted errors on garbage
            damage.append(Damage("summary", f"it does not parse ({type(err).__name__}: {err})"))
    frame_names: list[tuple[str, int]] = []
    if summary is not None:
        for sch in summary.schemas.values():
            decoders.add_schema(sch)
            schemas[sch.id] = sch
        channels.update(summary.channels)
        frame_names = _frame_names(stream)
    stream.seek(0)
    if stream.read(8) != MAGIC:
        damage.append(Damage("header", "the file does not start with the MCAP magic bytes"))
        return
    for item in walk(stream, size, summary=summary, frame_names=frame_names):
        if isinstance(item, Damage):
            damage.append(item)
        else:
            yield item
    if end is not None and end.what == "truncated" and not any(d.what == end.what for d in damage):
        damage.append(end)  # cut in the summary section, after the data


def _frame_names(stream: IO[bytes]) -> list[tuple[str, int]]:
    """(name, stamp ns) of the frames from ``rliac.index``, as the reader has them; [] when unreadable.

    A damaged chunk then names the frames it loses as every other command does.
    """
    try:
        stream.seek(0)
        for record in SeekingReader(stream).iter_metadata():
            if record.name == schema.INDEX_METADATA_NAME:
                return [(str(n), int(t)) for n, t in json.loads(record.metadata["frames"])]
    except Exception:  # a damaged metadata record: the walk reports it at its place
        return []
    return []


def meta_kind(meta: dict[str, str] | None) -> str:
    """``dataset`` or ``layer`` from a metadata record (dataset when unknown)."""
    return "dataset" if meta is None else meta.get("kind", "dataset")


__all__ = ["VerifyReport", "verify"]
