"""Atomic writer of unified-schema MCAP files (datasets and derived layers).

A path target is written to a temporary sibling and renamed onto the target
only when the writer closes without error, so an exception or Ctrl-C never
leaves a truncated file at the target path. The writer validates its options
when made and acquires its file when opened (``with`` or :meth:`open`), as
rosbags' writers do; like mcap's, it also writes into any binary stream
(``io.BytesIO``, an open file), which it leaves open for its owner.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import IO, Any

import numpy as np

from rliac_data import geometry, schema
from rliac_data.camera import Camera
from rliac_data.errors import DatasetError
from rliac_data.files import remove_path, replace_path, temp_path
from rliac_data.frame import Box, Frame
from rliac_data.grid import OccupancyGrid
from rliac_data.mcap import messages
from rliac_data.mcap.chunked import ChunkedWriter, check_chunking
from rliac_data.mcap.typestore import schema_text, serialize, type_hash
from rliac_data.version import __version__

_DURATION_INFINITE = "    sec: 2147483647\n    nsec: 4294967295\n"


def qos_profiles(*, latched: bool) -> str:
    """``offered_qos_profiles`` in the integer form that ROS 2 Humble parses.

    Latched topics are transient_local with depth 1; others reliable,
    volatile, keep_last 10.
    """
    depth, durability = (1, 1) if latched else (10, 2)
    return (
        f"- history: 1\n  depth: {depth}\n  reliability: 1\n  durability: {durability}\n"
        f"  deadline:\n{_DURATION_INFINITE}  lifespan:\n{_DURATION_INFINITE}"
        f"  liveliness: 1\n  liveliness_lease_duration:\n{_DURATION_INFINITE}"
        "  avoid_ros_namespace_conventions: false\n"
    )


class DatasetWriter:
    """Writes one bare ``.mcap`` file of the unified schema.

    Args:
        path: target file, which must end in ``.mcap``; or a binary stream
            (``io.BytesIO``, a file opened ``wb``), empty: the file's offsets
            count from its start. The overwrite refusal and the atomic rename
            apply to paths only; a stream is flushed, not closed.
        dataset_name: name of the dataset.
        camera: intrinsics of the rgb camera (depth is registered to it).
        source_format: format the data came from (``synthetic``, ``ensta-rosbag``, ...).
        converter: program writing the file; converter_version: its version.
        poses: ``measured``, ``estimated`` or ``none``.
        depth_metric: False when depth is normalised rather than millimetres.
        base_to_camera: 4x4 ``T_base_link_camera`` (m); None = identity.
        segmentation_profile: segmentation profile that suits the data, or None.
        intrinsics: ``calibrated`` (the source's) or ``assumed`` (defaults).
        force: overwrite an existing file.
        kind: ``dataset`` or ``layer`` (use :meth:`layer`).
        source_content_hash: for layers, the content hash of their dataset.
        layer_name: for layers, what they hold (``segmentation``, ``ground-truth``, ...).
        compression: chunk compression, ``zstd`` (level 1), ``lz4`` or ``none``.
        chunk_size: bytes of messages per chunk (default :data:`rliac_data.schema.CHUNK_SIZE_BYTES`).

    Chunks are compressed, checksummed and hashed on a worker thread
    (:class:`rliac_data.mcap.chunked.ChunkedWriter`) while frames keep coming.

    The file is acquired by :meth:`open` (which ``with`` calls); writing
    without it opens the file on the first record.

    Example:
        >>> with DatasetWriter("out.mcap", dataset_name="demo", camera=cam) as w:
        ...     w.write_frame(frame)
    """

    def __init__(
        self,
        path: str | os.PathLike[str] | IO[bytes],
        *,
        dataset_name: str,
        camera: Camera,
        source_format: str = "synthetic",
        converter: str = "rliac",
        converter_version: str = __version__,
        poses: str = "measured",
        depth_metric: bool = True,
        base_to_camera: np.ndarray | None = None,
        segmentation_profile: str | None = None,
        intrinsics: str = "calibrated",
        force: bool = False,
        kind: str = "dataset",
        source_content_hash: str = "",
        layer_name: str = "",
        compression: str = "zstd",
        chunk_size: int = schema.CHUNK_SIZE_BYTES,
    ) -> None:
        if isinstance(path, str | os.PathLike):
            self._target: Path | None = Path(path)
            self._given: IO[bytes] | None = None
            self.path = self._target
        else:
            self._target, self._given = None, path
            self.path = Path(str(getattr(path, "name", "<stream>")))
        if self._target is not None and self._target.suffix != ".mcap":
            msg = f"{self.path}: expected a file name ending in .mcap"
            raise DatasetError(msg)
        if poses not in ("measured", "estimated", "none"):
            msg = f"Expected poses to be measured, estimated or none, but got {poses!r}"
            raise DatasetError(msg)
        if intrinsics not in ("calibrated", "assumed"):
            msg = f"Expected intrinsics to be calibrated or assumed, but got {intrinsics!r}"
            raise DatasetError(msg)
        if self._target is not None and self._target.exists() and not force:
            msg = f"{self.path}: exists; pass force=True (--force) to overwrite it"
            raise DatasetError(msg)
        check_chunking(compression, chunk_size)
        self._compression, self._chunk_size = compression, chunk_size
        self.camera = camera
        self._meta: dict[str, str] = {
            "schema_version": schema.SCHEMA_VERSION,
            "kind": kind,
            "dataset_name": dataset_name,
            "source_format": source_format,
            "converter": converter,
            "converter_version": converter_version,
            "depth_unit": schema.DEPTH_UNIT,
            "depth_metric": "true" if depth_metric else "false",
            "poses": poses,
            "camera": json.dumps(camera.to_dict()),
            "intrinsics": intrinsics,
            "segmentation_profile": segmentation_profile or "",
            "source_content_hash": source_content_hash,
            "layer_name": layer_name,
        }
        self._base_to_camera = np.eye(4) if base_to_camera is None else np.asarray(base_to_camera)
        self._static: list[tuple[str, str, np.ndarray]] = []
        self._pending_maps: list[OccupancyGrid] = []
        self._extra: list[tuple[str, dict[str, str]]] = []
        self._eval_split: list[str] = []
        self._areas: list[str] = []
        self._index: list[tuple[str, int]] = []
        self._names: set[str] = set()
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._last_stamp: int | None = None
        self._started_frames = False
        self._tmp: Path | None = None
        self._stream: IO[bytes] | None = None
        self._chunked: ChunkedWriter | None = None
        self._closed = False

    def open(self) -> DatasetWriter:
        """Acquire the file: a temporary sibling of a path target, or the given stream.

        A missing output folder is created, as for every output of the toolkit.
        Opening an open writer does nothing.

        Raises:
            DatasetError: the folder or the temporary file cannot be made, or the writer is closed.
        """
        if self._chunked is not None:
            return self
        if self._closed:
            msg = f"{self.path}: the writer is closed"
            raise DatasetError(msg)
        if self._target is None:
            assert self._given is not None
            if self._given.tell() != 0:
                msg = f"{self.path}: expected an empty stream at position 0 (MCAP offsets count from it)"
                raise DatasetError(msg)
            self._stream = self._given
        else:
            try:
                self._target.parent.mkdir(parents=True, exist_ok=True)
                self._tmp = temp_path(self._target, clean=True)
                self._stream = open(self._tmp, "wb")  # noqa: SIM115
            except OSError as err:
                msg = f"{self.path}: cannot write in {self._target.parent} ({err.strerror or err})"
                raise DatasetError(msg) from err
        self._chunked = ChunkedWriter(
            self._stream,
            compression=self._compression,
            chunk_size=self._chunk_size,
            content_hash=True,
        )
        self._chunked.start(profile=schema.PROFILE, library=f"rliac {__version__}")
        return self

    @property
    def _writer(self) -> ChunkedWriter:
        """The open chunk writer (the file is acquired on first use)."""
        if self._chunked is None:
            self.open()
        assert self._chunked is not None
        return self._chunked

    @classmethod
    def layer(
        cls,
        path: str | os.PathLike[str] | IO[bytes],
        *,
        source: Any,
        layer_name: str,
        force: bool = False,
    ) -> DatasetWriter:
        """A writer of derived topics for the frames of dataset ``source``.

        Args:
            path: target file (``.mcap``) or binary stream.
            source: the :class:`rliac_data.mcap.reader.Dataset` the layer derives from.
            layer_name: what the layer holds, e.g. ``segmentation`` or ``saliency-isl``.
            force: overwrite an existing file.
        """
        info = source.info
        return cls(
            path,
            dataset_name=f"{info.dataset_name}:{layer_name}",
            camera=source.camera,
            source_format=info.source_format,
            converter=f"rliac {layer_name}",
            poses="none",
            depth_metric=info.depth_metric,
            intrinsics=info.intrinsics,
            force=force,
            kind="layer",
            source_content_hash=info.content_hash,
            layer_name=layer_name,
        )

    # -- records ----------------------------------------------------------------

    def _channel(self, topic: schema.Topic) -> int:
        channel = self._channels.get(topic.name)
        if channel is None:
            schema_id = self._schemas.get(topic.msgtype)
            if schema_id is None:
                schema_id = self._writer.register_schema(
                    name=topic.msgtype,
                    encoding=schema.SCHEMA_ENCODING,
                    data=schema_text(topic.msgtype).encode(),
                )
                self._schemas[topic.msgtype] = schema_id
            channel = self._writer.register_channel(
                topic=topic.name,
                message_encoding=schema.MESSAGE_ENCODING,
                schema_id=schema_id,
                metadata={
                    "topic_type_hash": type_hash(topic.msgtype),
                    "offered_qos_profiles": qos_profiles(latched=topic.latched),
                },
            )
            self._channels[topic.name] = channel
        return channel

    def _write(self, topic: schema.Topic, message: object, stamp: int) -> None:
        self._check_open()
        if self._last_stamp is not None and stamp < self._last_stamp:
            msg = (
                f"{self.path}: stamps must not decrease: {topic.name} at {stamp} ns "
                f"after {self._last_stamp} ns"
            )
            raise DatasetError(msg)
        self._last_stamp = stamp
        data = serialize(message, topic.msgtype)
        self._writer.add_message(
            self._channel(topic), log_time=stamp, data=data, publish_time=stamp
        )

    def _check_open(self) -> None:
        if self._closed:
            msg = f"{self.path}: the writer is closed"
            raise DatasetError(msg)

    # -- public API -------------------------------------------------------------

    def write_static_tf(self, parent: str, child: str, transform: np.ndarray) -> None:
        """Add ``T_parent_child`` (m) to the one merged /tf_static message.

        Must be called before the first frame.
        """
        if self._started_frames:
            msg = f"{self.path}: static transforms must be given before the first frame"
            raise DatasetError(msg)
        self._static.append((parent, child, np.asarray(transform, dtype=np.float64)))

    def write_map(self, grid: OccupancyGrid) -> None:
        """Write an occupancy grid on /map at ``grid.stamp_ns`` (0: the first frame's stamp)."""
        if grid.stamp_ns == 0 and not self._started_frames:
            self._pending_maps.append(grid)
            return
        stamp = grid.stamp_ns or (self._last_stamp or 0)
        self._write(schema.MAP, messages.occupancy_grid_msg(grid, stamp), stamp)

    def set_eval_split(self, names: Iterable[str]) -> None:
        """Frame names held out for evaluation."""
        self._eval_split = list(dict.fromkeys(names))

    def set_areas(self, areas: Iterable[str]) -> None:
        """Names of the areas of the building (in addition to those seen on frames)."""
        for area in areas:
            if area not in self._areas:
                self._areas.append(area)

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """An extra metadata record (string values), e.g. ``rliac.regions``."""
        if name in (schema.METADATA_NAME, schema.INDEX_METADATA_NAME):
            msg = f"Metadata record {name!r} is written by the writer itself"
            raise DatasetError(msg)
        self._extra.append((name, {str(k): str(v) for k, v in data.items()}))

    def _start_frames(self, stamp: int) -> None:
        self._started_frames = True
        if self._meta["kind"] == "layer":
            return
        transforms = [messages.transform_stamped(p, c, t, stamp) for p, c, t in self._static]
        if not any(c == self.camera.frame_id for _, c, _ in self._static):
            transforms.append(
                messages.transform_stamped(
                    schema.BASE_FRAME, self.camera.frame_id, self._base_to_camera, stamp
                )
            )
        self._write(schema.TF_STATIC, messages.tf_message(transforms), stamp)
        for grid in self._pending_maps:
            self._write(schema.MAP, messages.occupancy_grid_msg(grid, stamp), stamp)
        self._pending_maps.clear()

    def _register_frame(self, name: str, stamp: int) -> None:
        if not name:
            msg = f"{self.path}: a frame needs a name"
            raise DatasetError(msg)
        if name in self._names:
            msg = f"{self.path}: frame name {name!r} written twice"
            raise DatasetError(msg)
        if not self._started_frames:
            self._start_frames(stamp)
        self._names.add(name)
        self._index.append((name, stamp))
        self._write(schema.FRAME, messages.string_msg(name), stamp)

    def write_frame(self, frame: Frame) -> None:
        """Write every message of ``frame`` at its stamp (frames in stamp order)."""
        stamp, cam = int(frame.stamp_ns), self.camera
        if frame.rgb is None or frame.depth_mm is None:
            missing = " and ".join(f for f in ("rgb", "depth_mm") if getattr(frame, f) is None)
            msg = (
                f"{self.path}: frame {frame.name}: expected rgb and depth, but it has no {missing}"
            )
            raise DatasetError(msg)
        if frame.rgb.shape[:2] != (cam.height, cam.width) or frame.depth_mm.shape != (
            cam.height,
            cam.width,
        ):
            msg = (
                f"{self.path}: frame {frame.name}: expected rgb and depth of "
                f"{cam.width}x{cam.height}, but got rgb {frame.rgb.shape} and depth "
                f"{frame.depth_mm.shape}"
            )
            raise DatasetError(msg)
        self._register_frame(frame.name, stamp)
        fid = cam.frame_id
        self._write(
            schema.RGB, messages.image_msg(frame.rgb, schema.RGB_ENCODING, stamp, fid), stamp
        )
        self._write(
            schema.DEPTH,
            messages.image_msg(frame.depth_mm, schema.DEPTH_ENCODING, stamp, fid),
            stamp,
        )
        self._write(schema.CAMERA_INFO, messages.camera_info_msg(cam, stamp), stamp)
        if frame.pose_map_camera is not None:
            pose = np.asarray(frame.pose_map_camera, dtype=np.float64)
            map_base = pose @ geometry.invert(self._base_to_camera)
            tf = messages.transform_stamped(schema.MAP_FRAME, schema.BASE_FRAME, map_base, stamp)
            self._write(schema.TF, messages.tf_message([tf]), stamp)
            self._write(schema.POSE, messages.pose_stamped(pose, stamp, schema.MAP_FRAME), stamp)
        if frame.area is not None:
            self._write(schema.AREA, messages.string_msg(frame.area), stamp)
            self.set_areas([frame.area])
        self._write_truth(stamp, frame.gt_saliency, frame.gt_boxes)
        self._write_derived(stamp, frame.segmentation, frame.seg_boxes, frame.saliency)

    def write_layer(
        self,
        name: str,
        stamp_ns: int,
        *,
        segmentation: np.ndarray | None = None,
        seg_boxes: Sequence[Box] | None = None,
        saliency: Mapping[str, np.ndarray] | None = None,
        gt_saliency: np.ndarray | None = None,
        gt_boxes: Sequence[Box] | None = None,
        area: str | None = None,
        boxes: Mapping[str, Sequence[Box]] | None = None,
    ) -> None:
        """Write derived topics of source frame ``name`` (at the source's stamp, ns).

        Args:
            name: the source frame's name.
            stamp_ns: the source frame's stamp (ns).
            segmentation: HxW uint8 depth segmentation (0/75/125/255).
            seg_boxes: SegBoxes.
            saliency: method -> HxW uint8 map.
            gt_saliency: HxW uint8 ground truth (255 / 0 / 128 ignore).
            gt_boxes: ground-truth boxes (``()`` = annotated, no object).
            area: area label of the frame.
            boxes: more box topics (``/proposals/eb``, ...) -> their boxes, best
                first; each is written as vision_msgs/Detection2DArray with its
                Foxglove ImageAnnotations mirror on ``<topic>/annotations``.

        Raises:
            DatasetError: a box topic that is not a valid ROS name or that the
                schema fixes (ground truth and SegBoxes have their own arguments).
        """
        stamp = int(stamp_ns)
        extra = [(_boxes_topic(self.path, topic), tuple(b)) for topic, b in (boxes or {}).items()]
        self._register_frame(name, stamp)
        if area is not None:
            self._write(schema.AREA, messages.string_msg(area), stamp)
            self.set_areas([area])
        self._write_truth(stamp, gt_saliency, gt_boxes)
        self._write_derived(stamp, segmentation, seg_boxes, saliency or {})
        for topic, topic_boxes in sorted(extra, key=lambda e: e[0].name):
            self._write_boxes(topic, schema.annotations_topic(topic), topic_boxes, stamp)

    def _write_truth(
        self, stamp: int, gt_saliency: np.ndarray | None, gt_boxes: Sequence[Box] | None
    ) -> None:
        if gt_saliency is not None:
            self._check_size("ground-truth mask", gt_saliency)
            gt = messages.image_msg(gt_saliency, schema.MASK_ENCODING, stamp, self.camera.frame_id)
            self._write(schema.GT_SALIENCY, gt, stamp)
        if gt_boxes is not None:
            self._write_boxes(schema.GT_BOXES, schema.GT_BOXES_ANNOTATIONS, gt_boxes, stamp)

    def _check_size(self, what: str, image: np.ndarray) -> None:
        cam = self.camera
        if image.shape[:2] != (cam.height, cam.width):
            msg = (
                f"{self.path}: expected a {what} of {cam.width}x{cam.height}, "
                f"but got {image.shape[1]}x{image.shape[0]}"
            )
            raise DatasetError(msg)

    def _write_derived(
        self,
        stamp: int,
        segmentation: np.ndarray | None,
        seg_boxes: Sequence[Box] | None,
        saliency: Mapping[str, np.ndarray],
    ) -> None:
        fid = self.camera.frame_id
        if segmentation is not None:
            mask = messages.image_msg(segmentation, schema.MASK_ENCODING, stamp, fid)
            self._write(schema.SEG_MASK, mask, stamp)
        if seg_boxes or segmentation is not None:
            boxes = tuple(seg_boxes or ())
            self._write_boxes(schema.SEG_BOXES, schema.SEG_BOXES_ANNOTATIONS, boxes, stamp)
        for method, smap in sorted(saliency.items()):
            if smap.dtype != np.uint8:
                msg = (
                    f"{self.path}: saliency map of {method} must be uint8 0..255, not {smap.dtype}"
                )
                raise DatasetError(msg)
            topic = schema.saliency_topic(method)
            self._write(topic, messages.image_msg(smap, schema.MASK_ENCODING, stamp, fid), stamp)

    def _write_boxes(
        self, topic: schema.Topic, mirror: schema.Topic, boxes: Sequence[Box], stamp: int
    ) -> None:
        fid = self.camera.frame_id
        self._write(topic, messages.detections_msg(boxes, stamp, fid), stamp)
        self._write(mirror, messages.annotations_msg(boxes, stamp), stamp)

    @property
    def frame_count(self) -> int:
        """Frames written so far."""
        return len(self._index)

    # -- closing ------------------------------------------------------------------

    def close(self) -> None:
        """Finish the file and move it onto the target path (safe to call twice)."""
        if self._closed:
            return
        if not self._started_frames and (self._static or self._pending_maps):
            self._start_frames(0)
        meta = dict(self._meta)
        meta["frame_count"] = str(len(self._index))
        meta["eval_split"] = json.dumps(self._eval_split)
        meta["areas"] = json.dumps(self._areas)
        self._writer.flush()  # every chunk hashed
        meta["content_hash"] = self._writer.content_hash
        self._writer.add_metadata(schema.METADATA_NAME, meta)
        self._writer.add_metadata(
            schema.INDEX_METADATA_NAME, {"frames": json.dumps(self._index, separators=(",", ":"))}
        )
        for name, data in self._extra:
            self._writer.add_metadata(name, data)
        self._writer.finish()
        self._closed = True
        if self._tmp is not None and self._target is not None:
            assert self._stream is not None
            self._stream.close()
            replace_path(self._tmp, self._target)
        else:
            assert self._stream is not None
            self._stream.flush()  # the owner's stream: flushed, left open
        self._stream = None

    def abort(self) -> None:
        """Drop the temporary file; the target path is left as it was.

        A given stream is left open, holding what was written so far.
        """
        if self._closed:
            return
        self._closed = True
        if self._chunked is not None:
            self._chunked.abort()
        if self._tmp is not None:
            if self._stream is not None:
                self._stream.close()
            remove_path(self._tmp)
        self._stream = None

    def __enter__(self) -> DatasetWriter:
        return self.open()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            try:
                self.close()
            except BaseException:
                self.abort()
                raise
        else:
            self.abort()


_ROS_NAME = re.compile(r"(/[A-Za-z][A-Za-z0-9_]*)+")


def _boxes_topic(path: Path, name: str) -> schema.Topic:
    """The Detection2DArray topic ``name`` of :meth:`DatasetWriter.write_layer`'s ``boxes``."""
    fixed = {t.name for t in schema.TOPICS}
    if not _ROS_NAME.fullmatch(name) or "__" in name or name.endswith(schema.ANNOTATIONS_SUFFIX):
        msg = f"{path}: {name!r} is not a boxes topic name (/token/... of letters, digits, _)"
        raise DatasetError(msg)
    if name in fixed:
        msg = f"{path}: {name} is a fixed topic of the schema; write it through its own argument"
        raise DatasetError(msg)
    return schema.Topic(name, schema.BOXES_MSGTYPE, "boxes")


__all__ = ["DatasetWriter", "qos_profiles"]
