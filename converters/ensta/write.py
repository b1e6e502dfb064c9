"""A generated building as the ENSTA robot recorded it: a ROS 1 bag (or a ROS 2 bag).

The robot (a Pioneer with a Kinect on openni and hector_mapping) records:

====================================================  ==============================
topic                                                 type
====================================================  ==============================
``/camera/rgb/image_color``                           sensor_msgs/Image bgr8 (or rgb8)
``/camera/rgb/image_color/compressed``                sensor_msgs/CompressedImage png/jpeg
``/camera/depth_registered/image_raw``                sensor_msgs/Image 16UC1 (mm)
``/camera/depth/image``                               sensor_msgs/Image 32FC1 (m), option
``/camera/depth_registered/image_raw/compressedDepth``  CompressedImage, 12-byte header + PNG
``/camera/rgb/camera_info``                           sensor_msgs/CameraInfo, per rgb frame
``/tf``                                               map -> odom and odom -> base_link
``/tf_static`` (latched)                              base_link -> camera_link -> optical
``/map`` (latched, every 2 s)                         nav_msgs/OccupancyGrid, growing
``/slam_out_pose``                                    geometry_msgs/PoseStamped of base_link in map
====================================================  ==============================

rgb carries the frame's stamp; depth is stamped a few ms off (deterministic
from the building's seed), as two unsynchronised Kinect streams are. The
periodic ``/map`` grids reveal the cells within :data:`MAP_REVEAL_M` of the
path driven so far; the last one, at the last frame's stamp, is the whole
floor plan. ``map -> odom`` is a fixed small offset (hector's drift
correction), so ``map -> camera`` at every rgb stamp is exactly the
generator's pose.

A bag holds no ground truth, as a real recording does not. Beside it the
writer puts the generator's record, ``<bag name>.manifest.json`` (frame names
as the converter gives them, ``<bag stem>/<bag stem>_<n>`` for the n-th rgb
message, stamps, poses, digests, boxes, areas, eval split), which tests read
and no converter does, and the eval split as a list of frame names that
``rliac-data convert --eval-split`` reads.
"""

from __future__ import annotations

import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.errors import DatasetError
from rliac_data.files import atomic_path, atomic_write_text
from rliac_data.geometry import BODY_FROM_OPTICAL, invert, make_transform
from rliac_data.manifest import NativeOutput, frame_record, manifest_path, write_manifest
from rliac_data.mcap.images import encode_compressed_depth, encode_compressed_rgb, image_fields
from rliac_data.progress import progress

RGB_TOPIC = "/camera/rgb/image_color"
RGB_COMPRESSED_TOPIC = "/camera/rgb/image_color/compressed"
DEPTH_TOPIC = "/camera/depth_registered/image_raw"
DEPTH_FLOAT_TOPIC = "/camera/depth/image"
DEPTH_COMPRESSED_TOPIC = "/camera/depth_registered/image_raw/compressedDepth"
CAMERA_INFO_TOPIC = "/camera/rgb/camera_info"
TF_TOPIC = "/tf"
TF_STATIC_TOPIC = "/tf_static"
MAP_TOPIC = "/map"
SLAM_POSE_TOPIC = "/slam_out_pose"

MAP_FRAME = "map"
ODOM_FRAME = "odom"
BASE_FRAME = "base_link"
CAMERA_LINK_FRAME = "camera_link"

#: hector_mapping publishes the map every 2 s.
MAP_PERIOD_NS = 2_000_000_000
#: Cells within this distance (m) of the path so far are known on a periodic map.
MAP_REVEAL_M = 6.0
#: Largest |depth stamp - rgb stamp| (ns); the offset is at least 1 ms.
MAX_DEPTH_OFFSET_NS = 8_000_000
#: The eval split beside the bag: one frame name a line (``--eval-split`` reads it).
EVAL_SPLIT_NAME = "eval_split.txt"
#: hector's map -> odom correction: (x, y) in m and yaw in rad.
MAP_TO_ODOM = (0.12, -0.05, 0.02)

TF_TYPES = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")
_TF_MSG = "geometry_msgs/TransformStamped[] transforms\n"
_NS = 1_000_000_000


def map_to_odom() -> np.ndarray:
    """The fixed ``T_map_odom`` of the generated bags (m)."""
    x, y, yaw = MAP_TO_ODOM
    c, s = np.cos(yaw), np.sin(yaw)
    return make_transform(
        np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.array([x, y, 0.0])
    )


def depth_offsets_ns(seed: int, count: int) -> np.ndarray:
    """Depth-minus-rgb stamp offsets (ns) of ``count`` frames: 1..8 ms, either sign."""
    rng = np.random.default_rng(seed)
    magnitude = rng.integers(1_000_000, MAX_DEPTH_OFFSET_NS + 1, size=count)
    sign = np.where(rng.random(count) < 0.5, -1, 1)
    return (magnitude * sign).astype(np.int64)


class BagMessages:
    """Builds ROS 1 (Noetic) or ROS 2 (Humble) messages and serialises them.

    Args:
        ros_version: 1 (rosbag1 wire format) or 2 (CDR).
        tf_type: ``tf2_msgs/msg/TFMessage`` or the old ``tf/msg/tfMessage``.
    """

    def __init__(self, ros_version: int, tf_type: str) -> None:
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore

        self.ros_version = ros_version
        self.store = get_typestore(Stores.ROS1_NOETIC if ros_version == 1 else Stores.ROS2_HUMBLE)
        missing = {t: _TF_MSG for t in TF_TYPES if t not in self.store.fielddefs}
        for name, text in missing.items():
            self.store.register(get_types_from_msg(text, name))
        self.tf_type = tf_type
        self.t = self.store.types
        self._seq: dict[str, int] = {}

    def serialize(self, message: object, msgtype: str) -> bytes:
        if self.ros_version == 1:
            return bytes(self.store.serialize_ros1(message, msgtype))
        return bytes(self.store.serialize_cdr(message, msgtype))

    def time(self, stamp_ns: int) -> Any:
        sec, nanosec = divmod(int(stamp_ns), _NS)
        return self.t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)

    def header(self, stamp_ns: int, frame_id: str, stream: str) -> Any:
        cls = self.t["std_msgs/msg/Header"]
        if self.ros_version == 2:
            return cls(stamp=self.time(stamp_ns), frame_id=frame_id)
        seq = self._seq.get(stream, 0)
        self._seq[stream] = seq + 1
        return cls(seq=seq, stamp=self.time(stamp_ns), frame_id=frame_id)

    def image(
        self, array: np.ndarray, encoding: str, stamp: int, frame_id: str, stream: str
    ) -> Any:
        return self.t["sensor_msgs/msg/Image"](
            header=self.header(stamp, frame_id, stream), **image_fields(array, encoding)
        )

    def compressed(self, fmt: str, data: np.ndarray, stamp: int, frame_id: str, stream: str) -> Any:
        return self.t["sensor_msgs/msg/CompressedImage"](
            header=self.header(stamp, frame_id, stream), format=fmt, data=data
        )

    def camera_info(self, camera: Any, stamp: int) -> Any:
        k = camera.k
        p = np.zeros((3, 4))
        p[:, :3] = k
        roi = self.t["sensor_msgs/msg/RegionOfInterest"](
            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
        )
        arrays = {
            "d": np.asarray(camera.distortion, dtype=np.float64),
            "k": k.reshape(-1),
            "r": np.eye(3).reshape(-1),
            "p": p.reshape(-1),
        }
        if self.ros_version == 1:
            arrays = {key.upper(): value for key, value in arrays.items()}
        return self.t["sensor_msgs/msg/CameraInfo"](
            header=self.header(stamp, camera.frame_id, "camera_info"),
            height=camera.height,
            width=camera.width,
            distortion_model=camera.distortion_model,
            binning_x=0,
            binning_y=0,
            roi=roi,
            **arrays,
        )

    def _pose_parts(self, transform: np.ndarray) -> tuple[Any, Any]:
        from rliac_data.geometry import to_quaternion

        t, q = to_quaternion(transform)
        vec = self.t["geometry_msgs/msg/Vector3"](x=float(t[0]), y=float(t[1]), z=float(t[2]))
        quat = self.t["geometry_msgs/msg/Quaternion"](
            x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])
        )
        return vec, quat

    def tf(self, edges: list[tuple[str, str, np.ndarray]], stamp: int) -> Any:
        stamped = []
        for parent, child, transform in edges:
            vec, quat = self._pose_parts(transform)
            stamped.append(
                self.t["geometry_msgs/msg/TransformStamped"](
                    header=self.header(stamp, parent, "tf"),
                    child_frame_id=child,
                    transform=self.t["geometry_msgs/msg/Transform"](translation=vec, rotation=quat),
                )
            )
        return self.t[self.tf_type](transforms=stamped)

    def pose_stamped(self, transform: np.ndarray, stamp: int, frame_id: str) -> Any:
        vec, quat = self._pose_parts(transform)
        point = self.t["geometry_msgs/msg/Point"](x=vec.x, y=vec.y, z=vec.z)
        pose = self.t["geometry_msgs/msg/Pose"](position=point, orientation=quat)
        return self.t["geometry_msgs/msg/PoseStamped"](
            header=self.header(stamp, frame_id, "slam_out_pose"), pose=pose
        )

    def grid(self, data: np.ndarray, grid: Any, stamp: int) -> Any:
        point = self.t["geometry_msgs/msg/Point"](x=grid.origin_x_m, y=grid.origin_y_m, z=0.0)
        quat = self.t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
        info = self.t["nav_msgs/msg/MapMetaData"](
            map_load_time=self.time(stamp),
            resolution=float(grid.resolution_m),
            width=grid.width,
            height=grid.height,
            origin=self.t["geometry_msgs/msg/Pose"](position=point, orientation=quat),
        )
        return self.t["nav_msgs/msg/OccupancyGrid"](
            header=self.header(stamp, grid.frame_id, "map"),
            info=info,
            data=np.ascontiguousarray(data, dtype=np.int8).reshape(-1),
        )


class _BagSink:
    """One output bag (rosbag1 file or rosbag2 folder) with its connections."""

    def __init__(self, path: Path, ros_version: int, compression: str | None, storage: str) -> None:
        self.ros_version = ros_version
        self._conns: dict[str, Any] = {}
        if ros_version == 1:
            from rosbags.rosbag1 import Writer as Writer1

            self._writer: Any = Writer1(path)
            if compression:
                self._writer.set_compression(Writer1.CompressionFormat[compression.upper()])
        else:
            from rosbags.rosbag2 import StoragePlugin
            from rosbags.rosbag2 import Writer as Writer2

            plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
            self._writer = Writer2(path, version=9, storage_plugin=plugin)
        self._writer.open()

    def connection(self, topic: str, msgtype: str, store: Any, *, latched: bool) -> Any:
        conn = self._conns.get(topic)
        if conn is None:
            if self.ros_version == 1:
                conn = self._writer.add_connection(
                    topic, msgtype, typestore=store, latching=1 if latched else 0
                )
            else:
                conn = self._writer.add_connection(topic, msgtype, typestore=store)
            self._conns[topic] = conn
        return conn

    def write(self, conn: Any, stamp: int, data: bytes) -> None:
        self._writer.write(conn, stamp, data)

    def close(self) -> None:
        self._writer.close()


def _grid_reveal(grid: Any, xy_m: list[tuple[float, float]]) -> np.ndarray:
    """The grid with only the cells within MAP_REVEAL_M of the visited points known."""
    import cv2

    known = np.zeros(grid.data.shape, dtype=np.uint8)
    radius = max(1, round(MAP_REVEAL_M / grid.resolution_m))
    for rc in grid.world_to_cell(np.asarray(xy_m)).tolist():
        cv2.circle(known, (int(rc[1]), int(rc[0])), radius, 1, thickness=-1)
    return np.where(known > 0, grid.data, np.int8(-1)).astype(np.int8)


def _events(
    building: Any,
    msgs: BagMessages,
    *,
    stem: str,
    compressed: bool,
    jpeg: bool,
    rgb_encoding: str,
    depth_encoding: str,
    records: list[dict[str, Any]],
    quiet: bool,
) -> Iterator[tuple[int, str, str, bool, Any]]:
    """(stamp ns, topic, msgtype, latched, message) in roughly time order."""
    import cv2

    camera = building.camera
    fid = camera.frame_id
    base_to_camera = np.asarray(building.base_to_camera, dtype=np.float64)
    optical_in_link = make_transform(BODY_FROM_OPTICAL, np.zeros(3))
    link_in_base = base_to_camera @ invert(optical_in_link)
    odom_in_map = map_to_odom()
    seed = zlib.crc32(f"{building.name}:{getattr(building, 'seed', 0)}".encode())
    offsets = depth_offsets_ns(seed, int(building.frame_count))
    visited: list[tuple[float, float]] = []
    next_map_ns: int | None = None
    tf_type = msgs.tf_type
    last_stamp = 0
    views = progress(building.views(), total=building.frame_count, desc="ensta-rosbag", quiet=quiet)
    for n, view in enumerate(views):
        frame = view.frame
        t = int(frame.stamp_ns)
        last_stamp = t
        if n == 0:
            edges = [
                (BASE_FRAME, CAMERA_LINK_FRAME, link_in_base),
                (CAMERA_LINK_FRAME, fid, optical_in_link),
            ]
            yield t, TF_STATIC_TOPIC, tf_type, True, msgs.tf(edges, t)
            next_map_ns = t
        pose = np.asarray(frame.pose_map_camera, dtype=np.float64)
        base_in_map = pose @ invert(base_to_camera)
        visited.append((float(base_in_map[0, 3]), float(base_in_map[1, 3])))
        edges = [
            (MAP_FRAME, ODOM_FRAME, odom_in_map),
            (ODOM_FRAME, BASE_FRAME, invert(odom_in_map) @ base_in_map),
        ]
        yield t, TF_TOPIC, tf_type, False, msgs.tf(edges, t)
        yield (
            t,
            SLAM_POSE_TOPIC,
            "geometry_msgs/msg/PoseStamped",
            False,
            msgs.pose_stamped(base_in_map, t, MAP_FRAME),
        )
        assert next_map_ns is not None
        if t >= next_map_ns:
            data = _grid_reveal(building.grid, visited)
            yield (
                t,
                MAP_TOPIC,
                "nav_msgs/msg/OccupancyGrid",
                True,
                msgs.grid(data, building.grid, t),
            )
            next_map_ns += MAP_PERIOD_NS * max(1, (t - next_map_ns) // MAP_PERIOD_NS + 1)
        if compressed:
            fmt, data = encode_compressed_rgb(frame.rgb, "jpeg" if jpeg else "png")
            rgb_msg = msgs.compressed(fmt, data, t, fid, "rgb")
            yield t, RGB_COMPRESSED_TOPIC, "sensor_msgs/msg/CompressedImage", False, rgb_msg
        else:
            pixels = {
                "rgb8": frame.rgb,
                "bgr8": frame.rgb[:, :, ::-1],
                "mono8": cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2GRAY),
            }[rgb_encoding]
            rgb_msg = msgs.image(pixels, rgb_encoding, t, fid, "rgb")
            yield t, RGB_TOPIC, "sensor_msgs/msg/Image", False, rgb_msg
        yield t, CAMERA_INFO_TOPIC, "sensor_msgs/msg/CameraInfo", False, msgs.camera_info(camera, t)
        td = t + int(offsets[n])
        if compressed:
            fmt, data = encode_compressed_depth(frame.depth_mm)
            depth_msg = msgs.compressed(fmt, data, td, fid, "depth")
            yield td, DEPTH_COMPRESSED_TOPIC, "sensor_msgs/msg/CompressedImage", False, depth_msg
        elif depth_encoding == "32FC1":
            metres = frame.depth_mm.astype(np.float32) / np.float32(1000.0)
            metres[frame.depth_mm == 0] = np.nan
            depth_msg = msgs.image(metres, "32FC1", td, fid, "depth")
            yield td, DEPTH_FLOAT_TOPIC, "sensor_msgs/msg/Image", False, depth_msg
        else:
            depth_msg = msgs.image(frame.depth_mm, "16UC1", td, fid, "depth")
            yield td, DEPTH_TOPIC, "sensor_msgs/msg/Image", False, depth_msg
        records.append(
            frame_record(
                frame,
                name=f"{stem}/{stem}_{n}",
                sequence=str(getattr(view.sequence, "name", view.sequence)),
                index=view.index,
                rgb_stamp_ns=t,
                depth_stamp_ns=td,
            )
        )
    if records:
        full = msgs.grid(building.grid.data, building.grid, last_stamp)
        yield last_stamp, MAP_TOPIC, "nav_msgs/msg/OccupancyGrid", True, full


def write(
    building: Any,
    out: Path,
    *,
    force: bool = False,
    quiet: bool = False,
    compressed: bool = False,
    jpeg: bool = False,
    compression: str | None = None,
    ros2: bool = False,
    storage: str = "sqlite3",
    rgb_encoding: str = "bgr8",
    depth_encoding: str = "16UC1",
    tf_type: str = "tf2_msgs/msg/TFMessage",
    **_: Any,
) -> NativeOutput:
    """Write ``building`` as the ENSTA robot's bag at ``out``, with its manifest.

    Args:
        building: a generated building (``rliac_data.synth.generate``).
        out: the ``.bag`` file (ROS 1); a folder (any other name), which then
            holds ``<sequence>.bag`` (``ensta.bag`` for the office) and
            ``eval_split.txt``; or the bag folder with ``ros2=True``.
        force: replace an existing bag and its manifest.
        quiet: no progress bar.
        compressed: rgb as CompressedImage (png, or jpeg with ``jpeg``) and
            depth as compressedDepth, on the ``.../compressed`` topics.
        jpeg: with ``compressed``, encode rgb as jpeg (lossy) instead of png.
        compression: ROS 1 chunk compression, ``bz2`` or ``lz4`` (None or ``none``: none).
        ros2: write a rosbag2 folder (rosbags.rosbag2.Writer) instead.
        storage: rosbag2 storage plugin, ``sqlite3`` or ``mcap``.
        rgb_encoding: raw rgb wire encoding, ``bgr8`` (openni), ``rgb8`` or ``mono8``.
        depth_encoding: ``16UC1`` (mm, on the depth_registered topic) or
            ``32FC1`` (m, NaN = no reading, on ``/camera/depth/image``).
        tf_type: ``tf2_msgs/msg/TFMessage`` or the old ``tf/msg/tfMessage``.

    Returns:
        The bag path, the ``<bag stem>/<bag stem>_<n>`` name of each frame and the eval split.
    """
    out = Path(out)
    compression = None if compression in (None, "", "none") else compression
    if compression not in (None, "bz2", "lz4"):
        msg = f"Expected compression bz2, lz4 or none, but got {compression!r}"
        raise DatasetError(msg)
    if ros2 and compression:
        msg = "Chunk compression (bz2, lz4) exists only in ROS 1 bags"
        raise DatasetError(msg)
    if rgb_encoding not in ("bgr8", "rgb8", "mono8") or depth_encoding not in ("16UC1", "32FC1"):
        msg = f"Unsupported encodings rgb {rgb_encoding!r} / depth {depth_encoding!r}"
        raise DatasetError(msg)
    if tf_type not in TF_TYPES:
        msg = f"Expected tf_type to be one of {TF_TYPES}, but got {tf_type!r}"
        raise DatasetError(msg)
    split_file = out / EVAL_SPLIT_NAME if ros2 else out.with_name(f"{out.stem}_{EVAL_SPLIT_NAME}")
    if not ros2 and out.suffix != ".bag":
        # A folder, as the release is laid out: <folder>/<sequence>.bag beside its labels.
        if out.exists() and not out.is_dir():
            msg = f"{out}: expected a .bag file name or a folder, but it is a file"
            raise DatasetError(msg)
        out.mkdir(parents=True, exist_ok=True)
        split_file = out / EVAL_SPLIT_NAME
        out = out / f"{bag_stem(building)}.bag"
    if out.exists() and not force:
        msg = f"{out} exists already; pass force=True (--force) to overwrite it"
        raise DatasetError(msg)
    if not ros2 and manifest_path(out).exists() and not force:
        msg = f"{manifest_path(out)} exists already; pass force=True (--force) to overwrite it"
        raise DatasetError(msg)
    out.parent.mkdir(parents=True, exist_ok=True)
    stem = out.stem if not ros2 else out.name
    msgs = BagMessages(2 if ros2 else 1, tf_type)
    records: list[dict[str, Any]] = []
    with atomic_path(out, clean=True) as tmp:  # a bag file (ROS 1) or folder (ROS 2)
        sink = _BagSink(tmp, 2 if ros2 else 1, compression, storage)
        try:
            pending: list[tuple[int, int, str, str, bool, Any]] = []
            events = _events(
                building,
                msgs,
                stem=stem,
                compressed=compressed,
                jpeg=jpeg,
                rgb_encoding=rgb_encoding,
                depth_encoding=depth_encoding,
                records=records,
                quiet=quiet,
            )
            for order, (stamp, topic, msgtype, latched, message) in enumerate(events):
                pending.append((stamp, order, topic, msgtype, latched, message))
                if len(pending) > 32:
                    # Events of one frame span < 2 x MAX_DEPTH_OFFSET_NS: older ones are final.
                    pending.sort(key=lambda e: (e[0], e[1]))
                    horizon = stamp - 4 * MAX_DEPTH_OFFSET_NS
                    while pending and pending[0][0] < horizon:
                        _write_event(sink, msgs, pending.pop(0))
            pending.sort(key=lambda e: (e[0], e[1]))
            for event in pending:
                _write_event(sink, msgs, event)
        finally:
            sink.close()
        if ros2:
            _name_storage_after_folder(tmp, out.name)
    written = write_manifest(
        out,
        building,
        format_name="ensta-rosbag",
        frames=records,
        force=True,
        bag={
            "ros_version": 2 if ros2 else 1,
            "storage": storage if ros2 else "rosbag1",
            "compression": compression,
            "compressed_images": compressed,
            "rgb_codec": ("jpeg" if jpeg else "png") if compressed else rgb_encoding,
            "depth_encoding": "compressedDepth" if compressed else depth_encoding,
            "tf_type": tf_type,
            "map_to_odom": map_to_odom().tolist(),
        },
    )
    atomic_write_text(split_file, "".join(f"{name}\n" for name in written.eval_split))
    return written


def _name_storage_after_folder(folder: Path, name: str) -> None:
    """Rename a rosbag2 folder's storage file to ``<name>.<ext>`` (as ``ros2 bag record``).

    rosbags names it after the (temporary) folder; metadata.yaml lists it by
    its relative name, so both change together.
    """
    meta = folder / "metadata.yaml"
    text = meta.read_text(encoding="utf-8")
    for storage in sorted(folder.glob(f"{folder.name}.*")):
        target = folder / f"{name}{storage.suffix}"
        storage.rename(target)
        text = text.replace(f"- {storage.name}\n", f"- {target.name}\n")
    meta.write_text(text, encoding="utf-8")


def bag_stem(building: Any) -> str:
    """File stem of a building's bag: its one sequence's name (``ensta``), else its name.

    With one sequence the bag's frame names (``ensta/ensta_<n>``) equal the
    generator's.
    """
    sequences: tuple[Any, ...] = tuple(getattr(building, "sequences", ()))
    if len(sequences) == 1:
        return str(getattr(sequences[0], "name", building.name))
    return str(building.name)


def _write_event(sink: _BagSink, msgs: BagMessages, event: tuple[Any, ...]) -> None:
    stamp, _, topic, msgtype, latched, message = event
    conn = sink.connection(topic, msgtype, msgs.store, latched=latched)
    sink.write(conn, stamp, msgs.serialize(message, msgtype))


__all__ = [
    "CAMERA_INFO_TOPIC",
    "DEPTH_COMPRESSED_TOPIC",
    "DEPTH_TOPIC",
    "EVAL_SPLIT_NAME",
    "MAP_TOPIC",
    "RGB_COMPRESSED_TOPIC",
    "RGB_TOPIC",
    "SLAM_POSE_TOPIC",
    "TF_STATIC_TOPIC",
    "TF_TOPIC",
    "BagMessages",
    "bag_stem",
    "depth_offsets_ns",
    "map_to_odom",
    "write",
]
