"""Read unified-schema MCAP files: one dataset from one or several files.

Frames are located through the MCAP summary (chunk indexes by time) and the
``rliac.index`` metadata record (frame names and stamps), so random access
decompresses only the chunk(s) holding the frame, and iteration holds one
chunk at a time.
"""

from __future__ import annotations

import heapq
import json
import os
import re
import warnings
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import IO, Any

import numpy as np
from mcap.reader import SeekingReader
from mcap.records import ChunkIndex, Message

from rliac_data import schema
from rliac_data.camera import Camera
from rliac_data.errors import DamagedFileError, DatasetError, RliacError, RliacWarning
from rliac_data.frame import Frame
from rliac_data.grid import OccupancyGrid
from rliac_data.mcap import damage, messages
from rliac_data.mcap.images import depth_mm_array, image_array, rgb_array
from rliac_data.mcap.typestore import deserialize

#: Frame fields that ``fields=`` may name, and the topics each needs.
FIELD_TOPICS: dict[str, tuple[str, ...]] = {
    "rgb": (schema.RGB.name,),
    "depth_mm": (schema.DEPTH.name,),
    "pose_map_camera": (schema.POSE.name,),
    "gt_saliency": (schema.GT_SALIENCY.name,),
    "gt_boxes": (schema.GT_BOXES.name,),
    "area": (schema.AREA.name,),
    "segmentation": (schema.SEG_MASK.name,),
    "seg_boxes": (schema.SEG_BOXES.name,),
    "saliency": (),  # every /saliency/<method> topic
}
ALL_FIELDS = tuple(FIELD_TOPICS)
MCAP_MAGIC = b"\x89MCAP0\r\n"


@dataclass(frozen=True)
class DatasetInfo:
    """The ``rliac`` metadata record of a dataset (summed over its files).

    Attributes:
        schema_version: unified schema version.
        dataset_name: name of the dataset.
        source_format: format converted from.
        converter, converter_version: program that wrote it.
        frame_count: frames over all base files.
        depth_unit: ``mm``.
        depth_metric: False when depth is normalised, not metric.
        poses: ``measured``, ``estimated`` or ``none``.
        eval_split: frame names held out for evaluation.
        areas: area names of the building.
        content_hash: sha256 of the messages (joined with ``+`` over files).
        segmentation_profile: profile hint or "".
        intrinsics: ``calibrated`` or ``assumed`` (defaults, no calibration in the source).
        files: the files, base files first.
        layers: topics provided by layer files.
        ground_truth: where the ground truth comes from: ``""`` (none),
            ``dataset`` (the base files) or ``layer`` (a ground-truth layer).
        ground_truth_hash: content hash of the file(s) holding the ground
            truth ("" when none), recorded by every result computed on it.
        lost_frames: frames skipped because a chunk holding their messages is
            damaged (``--skip-damaged``); the content hash then ends in
            ``~lost<N>``, so nothing computed on the whole file is mistaken for it.
    """

    schema_version: str
    dataset_name: str
    source_format: str
    converter: str
    converter_version: str
    frame_count: int
    depth_unit: str
    depth_metric: bool
    poses: str
    eval_split: tuple[str, ...]
    areas: tuple[str, ...]
    content_hash: str
    segmentation_profile: str = ""
    intrinsics: str = "calibrated"
    files: tuple[str, ...] = ()
    layers: tuple[str, ...] = ()
    ground_truth: str = ""
    ground_truth_hash: str = ""
    lost_frames: tuple[str, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "schema_version": self.schema_version,
            "dataset_name": self.dataset_name,
            "source_format": self.source_format,
            "converter": self.converter,
            "converter_version": self.converter_version,
            "frame_count": self.frame_count,
            "depth_unit": self.depth_unit,
            "depth_metric": self.depth_metric,
            "poses": self.poses,
            "eval_split": list(self.eval_split),
            "areas": list(self.areas),
            "content_hash": self.content_hash,
            "segmentation_profile": self.segmentation_profile,
            "intrinsics": self.intrinsics,
            "files": list(self.files),
            "layers": list(self.layers),
            "ground_truth": self.ground_truth,
            "ground_truth_hash": self.ground_truth_hash,
            "lost_frames": list(self.lost_frames),
        }


@dataclass
class _FrameMessages:
    name: str
    stamp_ns: int
    topics: dict[str, tuple[str, bytes]] = field(default_factory=dict)


@dataclass(frozen=True)
class FileRecord:
    """What one file of a dataset is, typed (its ``rliac`` metadata record, read once).

    Attributes:
        path: the file.
        kind: ``dataset`` (frames) or ``layer`` (derived topics matched by frame name).
        layer_name: what a layer holds (``segmentation``, ``ground-truth``, ...); "" for a base file.
        content_hash: sha256 over the file's messages ("" when not recorded).
        source_content_hash: a layer's: the content hash of the dataset it derives from.
        topics: topic -> message type of the file's channels.
    """

    path: Path
    kind: str
    layer_name: str
    content_hash: str
    source_content_hash: str
    topics: Mapping[str, str]

    @property
    def is_layer(self) -> bool:
        """True for a layer file."""
        return self.kind != "dataset"


class McapFile:
    """One unified-schema MCAP file opened for indexed reading.

    Every chunk is read through :func:`rliac_data.mcap.damage.read_chunk`:
    a chunk that fails its CRC or does not decompress raises
    :class:`~rliac_data.errors.DamagedFileError`, as do a file cut short and
    a damaged footer or summary. With ``skip_damaged`` every chunk is checked
    when the file opens and the damaged ones are skipped (:attr:`damaged`).
    """

    def __init__(self, path: Path, *, skip_damaged: bool = False) -> None:
        self.path = path
        if not path.exists():
            msg = f"{path}: no such file"
            raise DatasetError(msg)
        if path.is_dir():
            msg = f"{path}: is a folder, expected an .mcap file"
            raise DatasetError(msg)
        size = path.stat().st_size
        if size == 0:
            msg = f"{path}: empty file, expected an MCAP file"
            raise DatasetError(msg)
        self._stream: IO[bytes] = open(path, "rb")  # noqa: SIM115
        try:
            self._open(size, skip_damaged=skip_damaged)
        except BaseException:
            self._stream.close()
            raise

    def _open(self, size: int, *, skip_damaged: bool) -> None:
        path = self.path
        if self._stream.read(8) != MCAP_MAGIC:
            msg = f"{path}: not an MCAP file (it does not start with the MCAP magic bytes)"
            raise DatasetError(msg)
        end = damage.check_end(self._stream, size)
        if end is not None:
            raise damage.damaged_file_error(path, [end], skippable=False)
        self._stream.seek(0)
        try:
            self._reader = SeekingReader(self._stream)
            summary = self._reader.get_summary()
        except Exception as err:  # the mcap library raises assorted errors on garbage
            reason = f"it does not parse: {type(err).__name__}: {err}"
            raise damage.damaged_file_error(
                path, [damage.Damage("summary", reason)], skippable=False
            ) from err
        if summary is None:
            msg = f"{path}: MCAP file without a summary section (not finished); `rliac-data recover {path} OUT.mcap` rebuilds it"
            raise DamagedFileError(msg)
        self.summary = summary
        try:
            self.topic_types = {
                c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()
            }
        except KeyError as err:
            reason = f"channel of unknown schema {err}"
            raise damage.damaged_file_error(
                path, [damage.Damage("summary", reason)], skippable=False
            ) from err
        stats = summary.statistics
        self.origin_ns: int | None = stats.message_start_time if stats is not None else None
        self.metadata = self._read_metadata()
        meta = self.metadata.get(schema.METADATA_NAME)
        if meta is None:
            msg = f"{path}: MCAP file without the 'rliac' metadata record; convert it with rliac-data convert"
            raise DatasetError(msg)
        self.meta = meta
        self.kind = meta.get("kind", "dataset")
        self._bad: set[int] = set()  # chunk offsets skipped
        self.damaged: list[damage.Damage] = []
        self.names: list[str] = []
        self.stamps: list[int] = []
        self.record = FileRecord(
            path=path,
            kind=self.kind,
            layer_name=meta.get("layer_name", ""),
            content_hash=meta.get("content_hash", ""),
            source_content_hash=meta.get("source_content_hash", ""),
            topics=MappingProxyType(dict(self.topic_types)),
        )
        index = self.metadata.get(schema.INDEX_METADATA_NAME)
        if index is not None:
            try:
                pairs = json.loads(index["frames"])
                self.names = [str(n) for n, _ in pairs]
                self.stamps = [int(s) for _, s in pairs]
            except (KeyError, ValueError, TypeError) as err:
                reason = f"{schema.INDEX_METADATA_NAME} does not parse ({err})"
                raise damage.damaged_file_error(
                    path, [damage.Damage("metadata", reason)], skippable=False
                ) from err
        if skip_damaged:
            self.damaged = damage.check_chunks(
                self._stream,
                summary,
                frame_topic=schema.FRAME.name,
                frame_names=list(zip(self.names, self.stamps, strict=True)),
            )
            self._bad = {d.offset for d in self.damaged}
        if index is None:
            for stamp, _, data in self._messages([schema.FRAME.name]):
                self.names.append(str(deserialize(data, schema.FRAME.msgtype).data))
                self.stamps.append(stamp)
        self.stamp_of = dict(zip(self.names, self.stamps, strict=True))
        if self.kind == "dataset":
            missing = [t for t in (schema.RGB.name, schema.DEPTH.name) if t not in self.topic_types]
            if missing and self.names:
                msg = f"{path}: required topics missing: {', '.join(missing)}"
                raise DatasetError(msg)

    def lost_ranges(self) -> list[tuple[int, int]]:
        """[start, end] log-time ranges (ns) of the damaged chunks skipped."""
        return [
            (d.start_ns, d.end_ns)
            for d in self.damaged
            if d.start_ns is not None and d.end_ns is not None
        ]

    def _read_metadata(self) -> dict[str, dict[str, str]]:
        out: dict[str, dict[str, str]] = {}
        try:
            for record in self._reader.iter_metadata():
                out[record.name] = dict(record.metadata)
        except Exception as err:  # a metadata record the index points at does not parse
            reason = f"a metadata record does not parse ({type(err).__name__}: {err})"
            raise damage.damaged_file_error(
                self.path, [damage.Damage("metadata", reason)], skippable=False
            ) from err
        return out

    def close(self) -> None:
        """Close the file."""
        self._stream.close()

    def camera(self) -> Camera:
        """Intrinsics from the metadata (px)."""
        return Camera.from_dict(json.loads(self.meta["camera"]))

    def _chunks(
        self, wanted: set[int] | None, start: int | None, end: int | None
    ) -> list[tuple[int, ChunkIndex]]:
        """(position, index) of the chunks that may hold ``wanted`` channels in [start, end)."""
        out = []
        for position, index in enumerate(self.summary.chunk_indexes):
            if start is not None and index.message_end_time < start:
                continue
            if end is not None and index.message_start_time >= end:
                continue
            if index.chunk_start_offset in self._bad:
                continue
            offsets = index.message_index_offsets
            if wanted is not None and offsets and not wanted & set(offsets):
                continue
            out.append((position, index))
        return out

    def _chunk_messages(self, position: int, index: ChunkIndex) -> list[Message]:
        """The messages of one chunk, checked (see :func:`rliac_data.mcap.damage.read_chunk`)."""
        try:
            records = damage.read_chunk(self._stream, index)
        except damage.Unreadable as err:
            found = damage.chunk_damage(
                self._stream,
                self.summary,
                position,
                str(err),
                frame_topic=schema.FRAME.name,
                frame_names=list(zip(self.names, self.stamps, strict=True)),
            )
            raise damage.damaged_file_error(self.path, [found], origin_ns=self.origin_ns) from err
        return [r for r in records if isinstance(r, Message)]

    def _messages(
        self,
        topics: Sequence[str] | None,
        start: int | None = None,
        end: int | None = None,
        *,
        reverse: bool = False,
    ) -> Iterator[tuple[int, int, bytes]]:
        """(log time ns, channel id, data) of ``topics`` in [start, end), in log-time order.

        Chunks are read one at a time as their time comes (a heap merges
        chunks whose times overlap); ties keep file order.
        """
        channels = self.summary.channels
        wanted = None if topics is None else {i for i, c in channels.items() if c.topic in topics}
        if not self.summary.chunk_indexes:  # an unchunked file: the library reads it in order
            for _, channel, message in self._reader.iter_messages(
                topics=topics, starting_at=start, ending_before=end, reverse=reverse
            ):
                yield int(message.log_time), channel.id, bytes(message.data)
            return
        sign = -1 if reverse else 1
        chunks = sorted(
            self._chunks(wanted, start, end),
            key=lambda c: sign * (c[1].message_end_time if reverse else c[1].message_start_time),
        )
        heap: list[tuple[int, int, int, Message]] = []
        k = 0
        while k < len(chunks) or heap:
            if k < len(chunks):
                index = chunks[k][1]
                first = index.message_end_time if reverse else index.message_start_time
                if not heap or sign * first <= heap[0][0]:
                    for n, m in enumerate(self._chunk_messages(*chunks[k])):
                        if wanted is not None and m.channel_id not in wanted:
                            continue
                        if (start is not None and m.log_time < start) or (
                            end is not None and m.log_time >= end
                        ):
                            continue
                        key = (sign * m.log_time, sign * index.chunk_start_offset, sign * n, m)
                        heapq.heappush(heap, key)
                    k += 1
                    continue
            _, _, _, message = heapq.heappop(heap)
            yield int(message.log_time), message.channel_id, bytes(message.data)

    def iter_raw(
        self, topics: Sequence[str] | None, start: int | None = None, end: int | None = None
    ) -> Iterator[tuple[str, str, int, bytes]]:
        """(topic, msgtype, log_time ns, cdr bytes) in log-time order.

        Raises:
            DamagedFileError: a chunk read fails its CRC or does not decompress.
        """
        wanted = None if topics is None else [t for t in topics if t in self.topic_types]
        if wanted is not None and not wanted:
            return
        channels, schemas = self.summary.channels, self.summary.schemas
        for stamp, channel_id, data in self._messages(wanted, start, end):
            channel = channels[channel_id]
            sch = schemas.get(channel.schema_id)
            yield channel.topic, sch.name if sch is not None else "", stamp, data

    def frame_topics(self, fields: Iterable[str]) -> list[str]:
        """Topics of this file that carry ``fields``."""
        topics: list[str] = []
        for f in fields:
            if f == "saliency":
                topics += [t for t in self.topic_types if t.startswith(schema.SALIENCY_PREFIX)]
            else:
                topics += [t for t in FIELD_TOPICS[f] if t in self.topic_types]
        return topics

    def iter_frames(
        self, fields: Iterable[str], start: int | None = None, end: int | None = None
    ) -> Iterator[_FrameMessages]:
        """Messages of each frame with a stamp in [start, end) ns, in stamp order."""
        topics = [schema.FRAME.name, *self.frame_topics(fields)]
        current: _FrameMessages | None = None
        for topic, msgtype, stamp, data in self.iter_raw(topics, start, end):
            if topic == schema.FRAME.name:
                if current is not None:
                    yield current
                name = str(deserialize(data, msgtype).data)
                current = _FrameMessages(name, stamp)
            elif current is not None and stamp == current.stamp_ns:
                current.topics[topic] = (msgtype, data)
        if current is not None:
            yield current

    def read_frame(self, name: str, fields: Iterable[str]) -> _FrameMessages:
        """Messages of frame ``name`` (only the chunks at its stamp are read)."""
        stamp = self.stamp_of[name]
        out = _FrameMessages(name, stamp)
        for topic, msgtype, _, data in self.iter_raw(self.frame_topics(fields), stamp, stamp + 1):
            out.topics[topic] = (msgtype, data)
        return out


def _decode_frame(parts: Sequence[_FrameMessages], camera: Camera) -> Frame:
    topics: dict[str, tuple[str, bytes]] = {}
    for part in parts:
        topics.update(part.topics)
    base = parts[0]

    def msg(topic: str) -> Any | None:
        entry = topics.get(topic)
        return None if entry is None else deserialize(entry[1], entry[0])

    rgb = msg(schema.RGB.name)
    depth = msg(schema.DEPTH.name)
    pose = msg(schema.POSE.name)
    gt = msg(schema.GT_SALIENCY.name)
    gt_boxes = msg(schema.GT_BOXES.name)
    area = msg(schema.AREA.name)
    seg = msg(schema.SEG_MASK.name)
    seg_boxes = msg(schema.SEG_BOXES.name)
    saliency = {
        t.removeprefix(schema.SALIENCY_PREFIX): image_array(msg(t))
        for t in sorted(topics)
        if t.startswith(schema.SALIENCY_PREFIX)
    }
    return Frame(
        name=base.name,
        stamp_ns=base.stamp_ns,
        rgb=None if rgb is None else rgb_array(rgb),
        depth_mm=None if depth is None else depth_mm_array(depth),
        pose_map_camera=None if pose is None else messages.pose_matrix(pose.pose),
        gt_saliency=None if gt is None else image_array(gt),
        gt_boxes=None if gt_boxes is None else messages.boxes_from_msg(gt_boxes),
        area=None if area is None else str(area.data),
        segmentation=None if seg is None else image_array(seg),
        seg_boxes=None if seg_boxes is None else messages.boxes_from_msg(seg_boxes),
        saliency=MappingProxyType(saliency),
        width=camera.width,
        height=camera.height,
    )


class Dataset:
    """Frames of one or several unified MCAP files, as one dataset.

    Base files (``kind = dataset``) provide frames; layer files add derived
    topics (segmentation, saliency maps) to the frames of the same name.
    Iteration is in stamp order over all base files.
    """

    def __init__(self, files: Sequence[McapFile]) -> None:
        self._base = [f for f in files if f.kind == "dataset"]
        self._layers = [f for f in files if f.kind != "dataset"]
        if not self._base:
            paths = ", ".join(str(f.path) for f in files)
            msg = f"{paths}: only layer files given; add the dataset file they derive from"
            raise DatasetError(msg)
        self.camera: Camera = self._base[0].camera()
        self._check_bases()
        lost = [r for f in files for r in f.lost_ranges()]
        everything = sorted(
            (stamp, i, name)
            for i, f in enumerate(self._base)
            for name, stamp in zip(f.names, f.stamps, strict=True)
        )
        entries = [e for e in everything if not any(a <= e[0] <= b for a, b in lost)]
        #: Frames skipped because a damaged chunk holds some of their messages.
        self.lost_frames: tuple[str, ...] = tuple(
            name for stamp, _, name in everything if any(a <= stamp <= b for a, b in lost)
        )
        self._order: list[tuple[int, int, str]] = entries
        self._file_of: dict[str, int] = {}
        for _, i, name in entries:
            if name in self._file_of:
                msg = f"{self._base[i].path}: frame name {name!r} appears in two files"
                raise DatasetError(msg)
            self._file_of[name] = i
        self.names: tuple[str, ...] = tuple(name for _, _, name in entries)
        self._position = {name: k for k, name in enumerate(self.names)}
        self._check_layers()
        self.info = self._make_info()

    def _check_bases(self) -> None:
        """Refuse base files of different datasets: one name, one camera, one depth kind."""
        first = self._base[0]
        facts = ("dataset_name", "depth_metric")
        for other in self._base[1:]:
            differ = [k for k in facts if other.meta.get(k, "") != first.meta.get(k, "")]
            if other.camera() != self.camera:
                differ.append("camera")
            if differ:
                detail = "; ".join(f"{k} {_fact(first, k)} vs {_fact(other, k)}" for k in differ)
                msg = (
                    f"{first.path} and {other.path} are not one dataset ({detail}); "
                    "open each on its own (several base files must share name, camera and depth)"
                )
                raise DatasetError(msg)

    def _check_layers(self) -> None:
        """Refuse a layer made from another version of the dataset (no base file in common)."""
        hashes = [f.meta.get("content_hash", "") for f in self._base]
        for lay in self._layers:
            # A layer made with --skip-damaged records "<hash>~lost<N>": the same base file.
            made_from = re.sub(r"~lost\d+$", "", lay.meta.get("source_content_hash", ""))
            if made_from and not set(made_from.split("+")) & set(hashes):
                msg = (
                    f"{lay.path}: a layer of another version of the dataset (made from content "
                    f"hash {made_from[:12]}..., {self._base[0].path} has {hashes[0][:12]}...); "
                    "recompute it from this dataset"
                )
                raise DatasetError(msg)

    def _make_info(self) -> DatasetInfo:
        first = self._base[0].meta
        split: list[str] = []
        areas: list[str] = []
        for f in [*self._base, *self._layers]:
            areas += [a for a in json.loads(f.meta.get("areas", "[]")) if a not in areas]
        for f in self._base:
            split += json.loads(f.meta.get("eval_split", "[]"))
        truth_topics = {schema.GT_SALIENCY.name, schema.GT_BOXES.name}
        base_truth = [f for f in self._base if truth_topics & set(f.topic_types)]
        layer_truth = [f for f in self._layers if truth_topics & set(f.topic_types)]
        truth, truth_hash = "", ""
        if base_truth:
            truth = "dataset"
            truth_hash = "+".join(f.meta.get("content_hash", "") for f in base_truth)
        if layer_truth:
            if base_truth:
                warnings.warn(
                    f"the ground truth of {layer_truth[-1].path} replaces the ground truth in "
                    f"{base_truth[0].path}",
                    RliacWarning,
                    stacklevel=3,
                )
            truth = "layer"
            truth_hash = "+".join(f.meta.get("content_hash", "") for f in layer_truth)
        for lay in self._layers:
            layer_split = json.loads(lay.meta.get("eval_split", "[]"))
            if lay.meta.get("layer_name") == schema.GROUND_TRUTH_LAYER and layer_split:
                if split and set(split) != set(layer_split):
                    warnings.warn(
                        f"the eval split of {lay.path} ({len(layer_split)} frames) replaces "
                        f"that of the dataset ({len(split)} frames)",
                        RliacWarning,
                        stacklevel=3,
                    )
                split = layer_split
        layer_topics = sorted(
            {t for f in self._layers for t in f.topic_types if t != schema.FRAME.name}
        )
        return DatasetInfo(
            schema_version=first.get("schema_version", ""),
            dataset_name=first.get("dataset_name", ""),
            source_format=first.get("source_format", ""),
            converter=first.get("converter", ""),
            converter_version=first.get("converter_version", ""),
            frame_count=len(self.names),
            depth_unit=first.get("depth_unit", schema.DEPTH_UNIT),
            depth_metric=first.get("depth_metric", "true") == "true",
            poses=first.get("poses", "none"),
            eval_split=tuple(split),
            areas=tuple(areas),
            content_hash="+".join(f.meta.get("content_hash", "") for f in self._base)
            + (f"~lost{len(self.lost_frames)}" if self.lost_frames else ""),
            segmentation_profile=first.get("segmentation_profile", ""),
            intrinsics=first.get("intrinsics", "calibrated"),
            files=tuple(str(f.path) for f in [*self._base, *self._layers]),
            layers=tuple(layer_topics),
            ground_truth=truth,
            ground_truth_hash=truth_hash,
            lost_frames=self.lost_frames,
        )

    # -- container protocol ---------------------------------------------------------

    def __len__(self) -> int:
        return len(self.names)

    def __iter__(self) -> Iterator[Frame]:
        return self.iter_frames()

    def __getitem__(self, key: int | str) -> Frame:
        return self.read(key)

    def __contains__(self, name: object) -> bool:
        return name in self._position

    def index(self, name: str) -> int:
        """Position of frame ``name`` in stamp order."""
        try:
            return self._position[name]
        except KeyError:
            msg = f"{self.info.files[0]}: no frame named {name!r}"
            raise DatasetError(msg) from None

    def stamp_ns(self, name: str) -> int:
        """Stamp (ns) of frame ``name``, read from the index (no message is decoded)."""
        self.index(name)
        return self._base[self._file_of[name]].stamp_of[name]

    @property
    def eval_split(self) -> tuple[str, ...]:
        """Frame names held out for evaluation."""
        return self.info.eval_split

    @property
    def files(self) -> tuple[McapFile, ...]:
        """The open files, base files first."""
        return (*self._base, *self._layers)

    @property
    def file_records(self) -> tuple[FileRecord, ...]:
        """What each open file is (kind, layer name, content hashes, topics), base files first."""
        return tuple(f.record for f in self.files)

    def metadata(self, name: str) -> dict[str, str] | None:
        """An extra metadata record (e.g. ``rliac.regions``) of the first file that has it."""
        for f in self.files:
            if name in f.metadata:
                return dict(f.metadata[name])
        return None

    def message_counts(self) -> dict[str, int]:
        """Topic -> messages over all files (from the MCAP summaries; nothing is decoded)."""
        counts: dict[str, int] = {}
        for f in self.files:
            stats = f.summary.statistics
            if stats is None:
                continue
            for channel_id, n in stats.channel_message_counts.items():
                topic = f.summary.channels[channel_id].topic
                counts[topic] = counts.get(topic, 0) + n
        return counts

    def need_metric_depth(
        self,
        user: str,
        *,
        unless_topic: str | None = None,
        error: type[RliacError] = DatasetError,
    ) -> None:
        """Refuse to hand non-metric depth to code that takes it for millimetres.

        Every consumer of depth asks here (the depth segmentation, the
        ``segmentation`` method, ISL's on-the-fly segmentation, the
        exploration's ray casting), so they all refuse alike.

        Args:
            user: what needs the depth, for the message ("the depth segmentation").
            unless_topic: no error when every frame has a message on this topic
                (e.g. a stored ``/segmentation/mask`` makes depth unnecessary).
            error: the exception class to raise (the caller's layer).

        Raises:
            error: the metadata says ``depth_metric = false`` (normalised depth,
                e.g. 8-bit saliency sets) and ``unless_topic`` does not cover the frames.
        """
        if self.info.depth_metric:
            return
        if unless_topic is not None and self.message_counts().get(unless_topic, 0) >= len(self):
            return
        msg = (
            f"{self.info.files[0]}: depth is not metric (depth_metric is false in its metadata: "
            f"normalised depth, not millimetres); {user} needs metric depth"
        )
        if unless_topic is not None:
            msg += f" or {unless_topic} on every frame"
        raise error(msg)

    def topic_types(self) -> dict[str, str]:
        """Topic -> message type over all files."""
        out: dict[str, str] = {}
        for f in self.files:
            out.update(f.topic_types)
        return out

    # -- frames ---------------------------------------------------------------------

    def read(self, key: int | str, fields: Sequence[str] = ALL_FIELDS) -> Frame:
        """Frame at position ``key`` or named ``key``, decoding only ``fields``."""
        _check_fields(fields)
        if isinstance(key, int | np.integer):
            k = int(key)
            if not -len(self) <= k < len(self):
                msg = f"{self.info.files[0]}: frame index {k} out of range (0..{len(self) - 1})"
                raise DatasetError(msg)
            name = self.names[k]
        else:
            name = key
            self.index(name)
        base = self._base[self._file_of[name]]
        parts = [base.read_frame(name, fields)]
        parts += [lay.read_frame(name, fields) for lay in self._layers if name in lay.stamp_of]
        return _decode_frame(parts, self.camera)

    def iter_frames(
        self, fields: Sequence[str] = ALL_FIELDS, names: Iterable[str] | None = None
    ) -> Iterator[Frame]:
        """Frames in stamp order (only those in ``names`` if given), decoding only ``fields``.

        Reads each file front to back, holding one chunk per file at a time;
        with ``names``, only the chunks between their first and last stamp.
        """
        _check_fields(fields)
        wanted = None if names is None else set(names)
        start = end = None
        if wanted is not None:
            for name in wanted:
                self.index(name)
            stamps = [self._base[self._file_of[n]].stamp_of[n] for n in wanted]
            if not stamps:
                return
            start, end = min(stamps), max(stamps) + 1
        streams = [
            ((p.stamp_ns, i, p) for p in f.iter_frames(fields, start, end))
            for i, f in enumerate(self._base)
        ]
        layer_iters = [iter(lay.iter_frames(fields, start, end)) for lay in self._layers]
        pending: list[_FrameMessages | None] = [next(it, None) for it in layer_iters]
        for _, _, part in heapq.merge(*streams, key=lambda e: (e[0], e[1])):
            if (wanted is not None and part.name not in wanted) or part.name not in self._position:
                continue  # not asked for, or lost to a damaged chunk that was skipped
            parts = [part]
            for j, lay in enumerate(self._layers):
                if part.name not in lay.stamp_of:
                    continue
                # Layers usually follow the source order: consume in step, else seek.
                while pending[j] is not None and pending[j].stamp_ns < lay.stamp_of[part.name]:  # type: ignore[union-attr]
                    pending[j] = next(layer_iters[j], None)
                current = pending[j]
                if current is not None and current.name == part.name:
                    parts.append(current)
                    pending[j] = next(layer_iters[j], None)
                else:
                    parts.append(lay.read_frame(part.name, fields))
            yield _decode_frame(parts, self.camera)

    def check_chunks(self) -> None:
        """Read every chunk of every file once (decompress, CRC, parse); nothing is decoded.

        Chunks already skipped (``skip_damaged``) are not read again.

        Raises:
            DamagedFileError: naming the first damaged file, its first damaged
                chunk and how many more there are.
        """
        for f in self.files:
            found = damage.check_chunks(
                f._stream,
                f.summary,
                frame_topic=schema.FRAME.name,
                frame_names=list(zip(f.names, f.stamps, strict=True)),
            )
            found = [d for d in found if d.offset not in f._bad]
            if found:
                raise damage.damaged_file_error(f.path, found, origin_ns=f.origin_ns)

    def occupancy_grids(self) -> Iterator[OccupancyGrid]:
        """Every /map grid, in stamp order."""
        for f in self._base:
            for _, msgtype, _, data in f.iter_raw([schema.MAP.name]):
                yield messages.grid_from_msg(deserialize(data, msgtype))

    def occupancy_grid(self) -> OccupancyGrid | None:
        """The last /map grid, or None when the dataset has none."""
        last: OccupancyGrid | None = None
        for f in self._base:
            if schema.MAP.name not in f.topic_types:
                continue
            msgtype = f.topic_types[schema.MAP.name]
            for _, _, data in f._messages([schema.MAP.name], reverse=True):
                grid = messages.grid_from_msg(deserialize(data, msgtype))
                if last is None or grid.stamp_ns >= last.stamp_ns:
                    last = grid
                break
        return last

    def close(self) -> None:
        """Close every file."""
        for f in self.files:
            f.close()

    def __enter__(self) -> Dataset:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _fact(f: McapFile, key: str) -> str:
    if key == "camera":
        c = f.camera()
        return f"{c.width}x{c.height} fx {c.fx:g}"
    return repr(f.meta.get(key, ""))


def _check_fields(fields: Sequence[str]) -> None:
    unknown = [f for f in fields if f not in FIELD_TOPICS]
    if unknown:
        msg = f"Unknown frame fields {unknown}; expected some of {list(FIELD_TOPICS)}"
        raise DatasetError(msg)


def open_dataset(
    paths: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    *,
    skip_damaged: bool | None = None,
) -> Dataset:
    """Open one or several unified MCAP files as one :class:`Dataset`.

    Args:
        paths: a file, or files: dataset files and layer files in any order.
        skip_damaged: check every chunk now and leave out the frames that a
            damaged chunk holds messages of (:attr:`Dataset.lost_frames`, a
            warning names them); None = the process's choice
            (:func:`rliac_data.mcap.damage.set_skip_default`, ``--skip-damaged``).

    Raises:
        DamagedFileError: a file is cut short or its summary is damaged (also
            with ``skip_damaged``: ``rliac-data recover`` first), or, without
            ``skip_damaged``, a chunk read later fails its CRC or does not decompress.
    """
    if isinstance(paths, str | os.PathLike):
        paths = [paths]
    if not paths:
        msg = "Expected at least one .mcap file"
        raise DatasetError(msg)
    skip = damage.skip_default() if skip_damaged is None else skip_damaged
    files: list[McapFile] = []
    try:
        for p in paths:
            files.append(McapFile(Path(p), skip_damaged=skip))
        ds = Dataset(files)
    except BaseException:
        for f in files:
            f.close()
        raise
    if ds.lost_frames:
        _warn_lost(ds, [f for f in files if f.damaged])
    return ds


_WARNED: set[tuple[int, str, int]] = set()


def _warn_lost(ds: Dataset, damaged: Sequence[McapFile]) -> None:
    """One warning per file and process: which chunks were skipped, how many frames lost.

    A worker of a command run with ``--skip-damaged`` leaves it to the command.
    """
    if damage.skip_inherited():
        return
    for f in damaged:
        damage.note_lost(f.path, len(ds.lost_frames), len(ds.lost_frames) + len(ds))
        key = (os.getpid(), str(f.path), len(ds.lost_frames))
        if key in _WARNED:
            continue
        _WARNED.add(key)
        first = f.damaged[0].describe(f.origin_ns)
        more = f" and {len(f.damaged) - 1} more" if len(f.damaged) > 1 else ""
        warnings.warn(
            f"{f.path}: skipping damaged data: {len(ds.lost_frames)} of "
            f"{len(ds.lost_frames) + len(ds)} frames lost ({first}{more}); "
            f"results record it (content hash ...~lost{len(ds.lost_frames)})",
            RliacWarning,
            stacklevel=3,
        )


__all__ = [
    "ALL_FIELDS",
    "FIELD_TOPICS",
    "Dataset",
    "DatasetInfo",
    "FileRecord",
    "McapFile",
    "open_dataset",
]
