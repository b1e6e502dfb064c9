"""Recordings and image sets written by other libraries than ours, shaped as real tools write them.

Nothing here uses rliac's writers or its type store: ROS bags come from
rosbags' own writers with rosbags' own message classes (``Stores.ROS1_NOETIC``,
``Stores.ROS2_JAZZY``), MCAP files from the mcap library's plain
``mcap.writer.Writer``, image sets from OpenCV and Pillow. Each writer returns
what it wrote (arrays, intrinsics), which the tests compare the conversion
with.

- :func:`rosbag_record`: ``rosbag record`` on a Kinect robot (openni topics,
  bgr8 + 16UC1, camera_info, /tf odometry, latched /tf_static, /rosout, /map
  grids, one of them with resolution 0 as a crashed mapper publishes it),
  chunks plain, bz2 or lz4 (``rosbag record --bz2 / --lz4``), callerids set.
- :func:`rosbag_of_building`: the same kind of bag holding a generated
  building's frames, poses and map (only the arrays are the generator's).
- :func:`ros2_bag_record`: ``ros2 bag record --all --services`` (Jazzy,
  rosbag2 version 9) in sqlite3 or MCAP storage: the same topics in CDR and
  a service event topic whose definition is the ``.srv`` text rosbag2 stores.
- :func:`js_tool_bag`: a ROS 1 bag shaped like those JavaScript tools built
  on rosbag.js write: CompressedImage jpeg + compressedDepth png, unstamped
  headers (stamp 0: the log time is all there is), no camera_info, no callerid.
- :func:`foxglove_mcap`: an MCAP file as Foxglove writes it (``foxglove.RawImage``
  in JSON with a JSON schema), not a ROS recording.
- :func:`foreign_ros2_mcap`: an MCAP file of ROS 2 messages written by the
  mcap library's plain writer, with a schema our type store does not hold
  (``test_msgs/msg/BasicTypes``).
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

T0 = 1_700_000_000 * 10**9
PERIOD_NS = 100_000_000  # 10 Hz
W, H = 40, 30
FX, FY, CX, CY = 570.3 * W / 640, 570.3 * H / 480, 19.4, 14.6  # not the Kinect defaults

SRV_EVENT_TYPE = "example_interfaces/srv/AddTwoInts_Event"
SRV_TEXT = "int64 a\nint64 b\n---\nint64 sum\n"


@dataclass
class Recorded:
    """What a recording holds, for the tests to compare with."""

    path: Path
    rgb: list[np.ndarray] = field(default_factory=list)  # HxWx3 RGB
    depth_mm: list[np.ndarray] = field(default_factory=list)
    stamps_ns: list[int] = field(default_factory=list)
    poses: list[np.ndarray] = field(default_factory=list)  # T_map_camera
    extra: dict[str, Any] = field(default_factory=dict)


def _images(n: int, seed: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    rng = np.random.default_rng(seed)
    rgb = [rng.integers(0, 256, (H, W, 3), dtype=np.uint8) for _ in range(n)]
    depth = [rng.integers(400, 4500, (H, W)).astype(np.uint16) for _ in range(n)]
    for d in depth:
        d[0, :5] = 0  # holes
    return rgb, depth


def _mount() -> np.ndarray:
    """T_base_link_camera: 0.3 m up, optical axes (z forward, x right, y down)."""
    t = np.eye(4)
    t[:3, :3] = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    t[:3, 3] = (0.1, 0.0, 0.3)
    return t


def _base_pose(i: int) -> np.ndarray:
    a = 0.05 * i
    t = np.eye(4)
    t[:3, :3] = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    t[:3, 3] = (0.2 * i, 0.05 * i, 0.0)
    return t


def _quat(m: np.ndarray) -> tuple[float, float, float, float]:
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(m[:3, :3]).as_quat()
    return float(x), float(y), float(z), float(w)


class _Ros:
    """Message builders over one of rosbags' own type stores."""

    def __init__(self, store: Any, *, ros2: bool) -> None:
        self.store, self.ros2, self.t = store, ros2, store.types

    def time(self, ns: int) -> Any:
        sec, nsec = divmod(ns, 10**9)
        return self.t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)

    def header(self, ns: int, frame: str, seq: int = 0) -> Any:
        if self.ros2:
            return self.t["std_msgs/msg/Header"](stamp=self.time(ns), frame_id=frame)
        return self.t["std_msgs/msg/Header"](seq=seq, stamp=self.time(ns), frame_id=frame)

    def image(self, ns: int, frame: str, array: np.ndarray, encoding: str) -> Any:
        data = np.ascontiguousarray(array).view(np.uint8).reshape(-1)
        step = array.shape[1] * array.itemsize * (array.shape[2] if array.ndim == 3 else 1)
        return self.t["sensor_msgs/msg/Image"](
            header=self.header(ns, frame),
            height=array.shape[0],
            width=array.shape[1],
            encoding=encoding,
            is_bigendian=0,
            step=step,
            data=data,
        )

    def compressed(self, ns: int, frame: str, fmt: str, data: bytes) -> Any:
        return self.t["sensor_msgs/msg/CompressedImage"](
            header=self.header(ns, frame), format=fmt, data=np.frombuffer(data, np.uint8)
        )

    def camera_info(
        self,
        ns: int,
        frame: str,
        intrinsics: tuple[float, float, float, float] = (FX, FY, CX, CY),
        size: tuple[int, int] = (W, H),
    ) -> Any:
        fx, fy, cx, cy = intrinsics
        k = np.array([fx, 0, cx, 0, fy, cy, 0, 0, 1], dtype=np.float64)
        p = np.array([fx, 0, cx, 0, 0, fy, cy, 0, 0, 0, 1, 0], dtype=np.float64)
        roi = self.t["sensor_msgs/msg/RegionOfInterest"](
            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
        )
        fields = {"d": np.zeros(5), "k": k, "r": np.eye(3).reshape(-1), "p": p}
        if not self.ros2:
            fields = {key.upper(): v for key, v in fields.items()}
        return self.t["sensor_msgs/msg/CameraInfo"](
            header=self.header(ns, frame),
            height=size[1],
            width=size[0],
            distortion_model="plumb_bob",
            binning_x=0,
            binning_y=0,
            roi=roi,
            **fields,
        )

    def tf(self, ns: int, edges: list[tuple[str, str, np.ndarray]]) -> Any:
        t = self.t
        out = []
        for parent, child, m in edges:
            x, y, z, w = _quat(m)
            out.append(
                t["geometry_msgs/msg/TransformStamped"](
                    header=self.header(ns, parent),
                    child_frame_id=child,
                    transform=t["geometry_msgs/msg/Transform"](
                        translation=t["geometry_msgs/msg/Vector3"](
                            x=float(m[0, 3]), y=float(m[1, 3]), z=float(m[2, 3])
                        ),
                        rotation=t["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w),
                    ),
                )
            )
        return t["tf2_msgs/msg/TFMessage"](transforms=out)

    def grid(
        self,
        ns: int,
        resolution: float,
        cells: np.ndarray,
        origin_xy: tuple[float, float] = (-1, -1),
    ) -> Any:
        t = self.t
        origin = t["geometry_msgs/msg/Pose"](
            position=t["geometry_msgs/msg/Point"](x=origin_xy[0], y=origin_xy[1], z=0.0),
            orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        )
        info = t["nav_msgs/msg/MapMetaData"](
            map_load_time=self.time(ns),
            resolution=resolution,
            width=cells.shape[1],
            height=cells.shape[0],
            origin=origin,
        )
        return t["nav_msgs/msg/OccupancyGrid"](
            header=self.header(ns, "map"), info=info, data=cells.reshape(-1).astype(np.int8)
        )

    def log(self, ns: int, text: str) -> Any:
        if self.ros2:  # rcl_interfaces/msg/Log on ROS 2's /rosout
            return self.t[LOG_TYPE[True]](
                stamp=self.time(ns),
                level=20,
                name="camera",
                msg=text,
                file="camera.cpp",
                function="publish",
                line=42,
            )
        return self.t[LOG_TYPE[False]](
            header=self.header(ns, ""),
            level=2,
            name="/openni_node",
            msg=text,
            file="openni.cpp",
            function="publish",
            line=42,
            topics=["/camera/rgb/image_color"],
        )

    def serialize(self, msg: Any, msgtype: str) -> bytes:
        if self.ros2:
            return bytes(self.store.serialize_cdr(msg, msgtype))
        return bytes(self.store.serialize_ros1(msg, msgtype))


OPTICAL = "camera_rgb_optical_frame"


def _robot_messages(
    ros: _Ros, rec: Recorded, n: int, *, bad_map: bool = True
) -> list[tuple[str, int, Any]]:
    """(topic, log time, message) of a robot recording, in recording order."""
    rgb, depth = _images(n, seed=7)
    odom = np.eye(4)
    odom[:3, 3] = (0.5, -0.2, 0.0)  # map -> odom: the SLAM correction
    msgs: list[tuple[str, int, Any]] = [
        ("/tf_static", T0, ros.tf(T0, [("base_link", OPTICAL, _mount())])),
    ]
    for i in range(n):
        ns = T0 + (i + 1) * PERIOD_NS
        pose = _base_pose(i)
        msgs.append(("/tf", ns, ros.tf(ns, [("map", "odom", odom), ("odom", "base_link", pose)])))
        bgr = np.ascontiguousarray(rgb[i][:, :, ::-1])
        msgs.append(("/camera/rgb/image_color", ns + 1_000, ros.image(ns, OPTICAL, bgr, "bgr8")))
        msgs.append(("/camera/rgb/camera_info", ns + 2_000, ros.camera_info(ns, OPTICAL)))
        depth_ns = ns + 3_000_000  # depth 3 ms after rgb, as openni's two streams drift
        msgs.append(
            (
                "/camera/depth_registered/image_raw",
                depth_ns + 1_000,
                ros.image(depth_ns, OPTICAL, depth[i], "16UC1"),
            )
        )
        if i % 3 == 0:
            msgs.append(("/rosout", ns + 5_000, ros.log(ns, f"frame {i}")))
        rec.rgb.append(rgb[i])
        rec.depth_mm.append(depth[i])
        rec.stamps_ns.append(ns)
        rec.poses.append(odom @ pose @ _mount())
    last = T0 + n * PERIOD_NS + 50_000_000
    cells = np.zeros((8, 10), dtype=np.int8)
    cells[2:4, 3:6] = 100
    if bad_map:
        msgs.append(("/map", last - 10_000_000, ros.grid(last - 10_000_000, 0.0, cells)))
    msgs.append(("/map", last, ros.grid(last, 0.05, cells)))
    rec.extra["grid_cells"] = cells
    rec.extra["bad_map_stamp"] = last - 10_000_000 if bad_map else None
    return msgs


LOG_TYPE = {False: "rosgraph_msgs/msg/Log", True: "rcl_interfaces/msg/Log"}

_TYPES = {
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/camera/rgb/image_color": "sensor_msgs/msg/Image",
    "/camera/rgb/camera_info": "sensor_msgs/msg/CameraInfo",
    "/camera/depth_registered/image_raw": "sensor_msgs/msg/Image",
    "/rosout": LOG_TYPE[False],
    "/map": "nav_msgs/msg/OccupancyGrid",
}
_TYPES2 = {**_TYPES, "/rosout": LOG_TYPE[True]}


def rosbag_record(path: Path, *, frames: int = 6, compression: str | None = None) -> Recorded:
    """A ROS 1 bag as ``rosbag record`` writes it on a Kinect robot (see the module docstring)."""
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    # Noetic's store lacks tf2_msgs; a Noetic system has it (its one-line definition).
    store.register(
        get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage")
    )
    ros = _Ros(store, ros2=False)
    rec = Recorded(path)
    msgs = _robot_messages(ros, rec, frames)
    writer = Writer(path)
    if compression is not None:
        writer.set_compression(getattr(Writer.CompressionFormat, compression.upper()))
    callers = {"/tf_static": "/robot_state_publisher", "/tf": "/hector_mapping"}
    with writer as w:
        conns = {
            topic: w.add_connection(
                topic,
                msgtype,
                typestore=store,
                callerid=callers.get(topic, "/camera/camera_nodelet_manager"),
                latching=1 if topic in ("/tf_static", "/map") else None,
            )
            for topic, msgtype in _TYPES.items()
        }
        for topic, ns, msg in sorted(msgs, key=lambda m: m[1]):
            w.write(conns[topic], ns, ros.serialize(msg, _TYPES[topic]))
    return rec


def rosbag_of_building(path: Path, building: Any) -> Recorded:
    """A ROS 1 bag of a generated building's frames, written by rosbags alone.

    Only the arrays come from the generator (RGB, depth in mm, camera poses,
    the intrinsics, the occupancy grid); the bag is what ``rosbag record`` on
    a hector_mapping robot holds, built with rosbags' own Noetic types: bgr8
    and 16UC1 images, camera_info, /tf map -> base_link at every frame, the
    latched /tf_static mount and one /map at the end. No side file, no
    region layout, no ground truth.
    """
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from rliac_data.geometry import invert

    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(
        get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage")
    )
    ros, rec, cam = _Ros(store, ros2=False), Recorded(path), building.camera
    msgs: list[tuple[str, int, Any]] = [
        ("/tf_static", T0, ros.tf(T0, [("base_link", OPTICAL, _mount())])),
    ]
    for i, view in enumerate(building.views()):
        f, ns = view.frame, T0 + (i + 1) * PERIOD_NS
        base = f.pose_map_camera @ invert(_mount())
        msgs.append(("/tf", ns, ros.tf(ns, [("map", "base_link", base)])))
        bgr = np.ascontiguousarray(f.rgb[:, :, ::-1])
        msgs.append(("/camera/rgb/image_color", ns + 1_000, ros.image(ns, OPTICAL, bgr, "bgr8")))
        info = ros.camera_info(ns, OPTICAL, (cam.fx, cam.fy, cam.cx, cam.cy), cam.size)
        msgs.append(("/camera/rgb/camera_info", ns + 2_000, info))
        msgs.append(
            (
                "/camera/depth_registered/image_raw",
                ns + 3_000,
                ros.image(ns, OPTICAL, f.depth_mm, "16UC1"),
            )
        )
        rec.rgb.append(f.rgb)
        rec.depth_mm.append(f.depth_mm)
        rec.stamps_ns.append(ns)
        rec.poses.append(f.pose_map_camera)
    g, last = building.grid, T0 + (len(rec.stamps_ns) + 1) * PERIOD_NS
    msgs.append(
        ("/map", last, ros.grid(last, g.resolution_m, g.data, (g.origin_x_m, g.origin_y_m)))
    )
    topics = {k: v for k, v in _TYPES.items() if k != "/rosout"}
    with Writer(path) as w:
        conns = {
            topic: w.add_connection(
                topic,
                msgtype,
                typestore=store,
                latching=1 if topic in ("/tf_static", "/map") else None,
            )
            for topic, msgtype in topics.items()
        }
        for topic, ns, msg in sorted(msgs, key=lambda m: m[1]):
            w.write(conns[topic], ns, ros.serialize(msg, topics[topic]))
    return rec


def ros2_bag_record(
    path: Path, *, storage: str = "sqlite3", frames: int = 6, services: bool = True
) -> Recorded:
    """A ROS 2 bag folder as ``ros2 bag record --all --services`` (Jazzy) writes it."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    ros = _Ros(store, ros2=True)
    rec = Recorded(path)
    msgs = _robot_messages(ros, rec, frames)
    shutil.rmtree(path, ignore_errors=True)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as w:
        conns = {t: w.add_connection(t, m, typestore=store) for t, m in _TYPES2.items()}
        service = None
        if services:
            # rosbag2 stores the .srv text under the _Event type: not a .msg definition.
            service = w.add_connection(
                "/add_two_ints/_service_event",
                SRV_EVENT_TYPE,
                msgdef=SRV_TEXT,
                rihs01="RIHS01_" + "ab" * 32,
            )
        for k, (topic, ns, msg) in enumerate(sorted(msgs, key=lambda m: m[1])):
            w.write(conns[topic], ns, ros.serialize(msg, _TYPES2[topic]))
            if service is not None and k % 10 == 5:
                w.write(service, ns + 1, b"\x00\x01\x00\x00" + bytes(48))
    rec.extra["storage"] = storage
    return rec


def js_tool_bag(path: Path, *, frames: int = 5) -> Recorded:
    """A ROS 1 bag as JavaScript tools on rosbag.js write it (see the module docstring)."""
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    ros = _Ros(store, ros2=False)
    rec = Recorded(path)
    rgb, depth = _images(frames, seed=11)
    writer = Writer(path)
    writer.set_compression(Writer.CompressionFormat.BZ2)
    with writer as w:
        c_rgb = w.add_connection(
            "/camera/rgb/image_color/compressed", "sensor_msgs/msg/CompressedImage", typestore=store
        )
        c_depth = w.add_connection(
            "/camera/depth_registered/image_raw/compressedDepth",
            "sensor_msgs/msg/CompressedImage",
            typestore=store,
        )
        for i in range(frames):
            ns = T0 + i * PERIOD_NS
            ok, jpeg = cv2.imencode(".jpg", rgb[i][:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, 90])
            assert ok
            ok, png = cv2.imencode(".png", depth[i])
            assert ok
            # image_transport's compressedDepth: a 12-byte config header, then the PNG
            depth_bytes = b"\x00" * 12 + png.tobytes()
            w.write(c_rgb, ns, ros.serialize(ros.compressed(0, "", "jpeg", jpeg.tobytes()),
                                              "sensor_msgs/msg/CompressedImage"))  # fmt: skip
            msg = ros.compressed(0, "", "16UC1; compressedDepth png", depth_bytes)
            w.write(c_depth, ns + 2_000_000, ros.serialize(msg, "sensor_msgs/msg/CompressedImage"))
            rec.rgb.append(cv2.imdecode(jpeg, cv2.IMREAD_COLOR)[:, :, ::-1])  # what a decoder sees
            rec.depth_mm.append(depth[i])
            rec.stamps_ns.append(ns)
    return rec


def foxglove_mcap(path: Path, *, frames: int = 3) -> Path:
    """An MCAP file as Foxglove writes it: ``foxglove.RawImage`` in JSON, a JSON schema."""
    from mcap.writer import Writer

    schema = {
        "title": "foxglove.RawImage",
        "type": "object",
        "properties": {
            "timestamp": {"type": "object"},
            "frame_id": {"type": "string"},
            "width": {"type": "integer"},
            "height": {"type": "integer"},
            "encoding": {"type": "string"},
            "step": {"type": "integer"},
            "data": {"type": "string", "contentEncoding": "base64"},
        },
    }
    rgb, _ = _images(frames, seed=3)
    with path.open("wb") as f:
        w = Writer(f)
        w.start(profile="", library="foxglove-studio")
        sid = w.register_schema(
            name="foxglove.RawImage", encoding="jsonschema", data=json.dumps(schema).encode()
        )
        cid = w.register_channel(topic="/camera", message_encoding="json", schema_id=sid)
        import base64

        for i, image in enumerate(rgb):
            ns = T0 + i * PERIOD_NS
            body = {
                "timestamp": {"sec": ns // 10**9, "nsec": ns % 10**9},
                "frame_id": "camera",
                "width": W,
                "height": H,
                "encoding": "rgb8",
                "step": 3 * W,
                "data": base64.b64encode(image.tobytes()).decode(),
            }
            w.add_message(cid, log_time=ns, data=json.dumps(body).encode(), publish_time=ns)
        w.finish()
    return path


BASIC_TYPES = "bool bool_value\nint32 int32_value\nfloat64 float64_value\nstring string_value\n"


def foreign_ros2_mcap(path: Path, *, messages: int = 4) -> Path:
    """An MCAP file of ROS 2 messages of a type our store lacks, by the mcap library's writer."""
    from mcap.writer import CompressionType, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(BASIC_TYPES, "test_msgs/msg/BasicTypes"))
    cls = store.types["test_msgs/msg/BasicTypes"]
    with path.open("wb") as f:
        w = Writer(f, compression=CompressionType.LZ4)
        w.start(profile="ros2", library="mcap python")
        sid = w.register_schema(
            name="test_msgs/msg/BasicTypes", encoding="ros2msg", data=BASIC_TYPES.encode()
        )
        cid = w.register_channel(topic="/basic", message_encoding="cdr", schema_id=sid)
        for i in range(messages):
            msg = cls(
                bool_value=bool(i % 2), int32_value=i, float64_value=i / 3, string_value=f"m{i}"
            )
            data = bytes(store.serialize_cdr(msg, "test_msgs/msg/BasicTypes"))
            w.add_message(cid, log_time=T0 + i, data=data, publish_time=T0 + i)
        w.finish()
    return path


__all__ = [
    "CX",
    "CY",
    "FX",
    "FY",
    "H",
    "Recorded",
    "W",
    "foreign_ros2_mcap",
    "foxglove_mcap",
    "js_tool_bag",
    "ros2_bag_record",
    "rosbag_record",
]
