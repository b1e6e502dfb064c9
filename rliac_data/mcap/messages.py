"""Build the unified schema's ROS 2 messages from rliac records, and back.

Every builder takes the header stamp in integer nanoseconds; every parser
returns rliac records (:class:`Camera`, :class:`Box`, :class:`OccupancyGrid`,
4x4 poses in metres).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from rliac_data import geometry
from rliac_data.camera import Camera
from rliac_data.errors import DatasetError
from rliac_data.frame import Box
from rliac_data.grid import OccupancyGrid
from rliac_data.mcap.images import image_fields
from rliac_data.mcap.typestore import message_class

_NS = 1_000_000_000


#: builtin_interfaces/Time holds int32 seconds: the last representable stamp (ns).
MAX_STAMP_NS = (2**31 - 1) * _NS + _NS - 1


def time_msg(stamp_ns: int) -> Any:
    """builtin_interfaces/Time of a stamp (ns), 0 <= stamp <= :data:`MAX_STAMP_NS`."""
    if not 0 <= int(stamp_ns) <= MAX_STAMP_NS:
        msg = f"Expected a stamp in [0, {MAX_STAMP_NS}] ns (int32 seconds), but got {stamp_ns}"
        raise DatasetError(msg)
    sec, nanosec = divmod(int(stamp_ns), _NS)
    return message_class("builtin_interfaces/msg/Time")(sec=sec, nanosec=nanosec)


def stamp_ns(time: Any) -> int:
    """Integer ns of a builtin_interfaces/Time."""
    return int(time.sec) * _NS + int(time.nanosec)


def header(stamp: int, frame_id: str) -> Any:
    """std_msgs/Header at ``stamp`` (ns) in ``frame_id``."""
    return message_class("std_msgs/msg/Header")(stamp=time_msg(stamp), frame_id=frame_id)


def string_msg(text: str) -> Any:
    """std_msgs/String."""
    return message_class("std_msgs/msg/String")(data=text)


def image_msg(array: np.ndarray, encoding: str, stamp: int, frame_id: str) -> Any:
    """sensor_msgs/Image of ``array`` in ``encoding`` (see :mod:`rliac_data.mcap.images`)."""
    return message_class("sensor_msgs/msg/Image")(
        header=header(stamp, frame_id), **image_fields(array, encoding)
    )


def camera_info_msg(camera: Camera, stamp: int) -> Any:
    """sensor_msgs/CameraInfo of ``camera`` (lowercase d, k, r, p)."""
    k = camera.k
    p = np.zeros((3, 4))
    p[:, :3] = k
    roi = message_class("sensor_msgs/msg/RegionOfInterest")(
        x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
    )
    return message_class("sensor_msgs/msg/CameraInfo")(
        header=header(stamp, camera.frame_id),
        height=camera.height,
        width=camera.width,
        distortion_model=camera.distortion_model,
        d=np.asarray(camera.distortion, dtype=np.float64),
        k=k.reshape(-1),
        r=np.eye(3).reshape(-1),
        p=p.reshape(-1),
        binning_x=0,
        binning_y=0,
        roi=roi,
    )


def camera_from_info(msg: Any) -> Camera:
    """:class:`Camera` of a sensor_msgs/CameraInfo (ROS 1 ``K``/``D`` or ROS 2 ``k``/``d``)."""
    k = np.asarray(getattr(msg, "k", None) if hasattr(msg, "k") else msg.K, dtype=np.float64)
    d = np.asarray(getattr(msg, "d", None) if hasattr(msg, "d") else msg.D, dtype=np.float64)
    return Camera(
        width=int(msg.width),
        height=int(msg.height),
        fx=float(k[0]),
        fy=float(k[4]),
        cx=float(k[2]),
        cy=float(k[5]),
        distortion=tuple(float(x) for x in d),
        frame_id=msg.header.frame_id or "camera_rgb_optical_frame",
        distortion_model=msg.distortion_model or "plumb_bob",
    )


def _pose_fields(transform: np.ndarray) -> tuple[Any, Any]:
    t, q = geometry.to_quaternion(transform)
    vec = message_class("geometry_msgs/msg/Vector3")
    quat = message_class("geometry_msgs/msg/Quaternion")
    return vec(x=float(t[0]), y=float(t[1]), z=float(t[2])), quat(
        x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])
    )


def transform_stamped(parent: str, child: str, transform: np.ndarray, stamp: int) -> Any:
    """geometry_msgs/TransformStamped of ``T_parent_child`` (m)."""
    translation, rotation = _pose_fields(transform)
    return message_class("geometry_msgs/msg/TransformStamped")(
        header=header(stamp, parent),
        child_frame_id=child,
        transform=message_class("geometry_msgs/msg/Transform")(
            translation=translation, rotation=rotation
        ),
    )


def tf_message(transforms: Sequence[Any]) -> Any:
    """tf2_msgs/TFMessage of TransformStamped messages."""
    return message_class("tf2_msgs/msg/TFMessage")(transforms=list(transforms))


def transform_matrix(transform: Any) -> np.ndarray:
    """4x4 of a geometry_msgs/Transform (m)."""
    t, q = transform.translation, transform.rotation
    return geometry.from_quaternion(np.array([t.x, t.y, t.z]), np.array([q.x, q.y, q.z, q.w]))


def pose_stamped(transform: np.ndarray, stamp: int, frame_id: str) -> Any:
    """geometry_msgs/PoseStamped of a 4x4 pose in ``frame_id`` (m)."""
    t, q = geometry.to_quaternion(transform)
    pose = message_class("geometry_msgs/msg/Pose")(
        position=message_class("geometry_msgs/msg/Point")(
            x=float(t[0]), y=float(t[1]), z=float(t[2])
        ),
        orientation=message_class("geometry_msgs/msg/Quaternion")(
            x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])
        ),
    )
    return message_class("geometry_msgs/msg/PoseStamped")(header=header(stamp, frame_id), pose=pose)


def pose_matrix(pose: Any) -> np.ndarray:
    """4x4 of a geometry_msgs/Pose (m)."""
    p, q = pose.position, pose.orientation
    return geometry.from_quaternion(np.array([p.x, p.y, p.z]), np.array([q.x, q.y, q.z, q.w]))


def occupancy_grid_msg(grid: OccupancyGrid, stamp: int) -> Any:
    """nav_msgs/OccupancyGrid of ``grid``."""
    origin = np.eye(4)
    origin[:2, 3] = grid.origin_x_m, grid.origin_y_m
    pose = pose_stamped(origin, stamp, grid.frame_id).pose
    info = message_class("nav_msgs/msg/MapMetaData")(
        map_load_time=time_msg(stamp),
        resolution=float(grid.resolution_m),
        width=grid.width,
        height=grid.height,
        origin=pose,
    )
    return message_class("nav_msgs/msg/OccupancyGrid")(
        header=header(stamp, grid.frame_id),
        info=info,
        data=np.ascontiguousarray(grid.data, dtype=np.int8).reshape(-1),
    )


def grid_from_msg(msg: Any) -> OccupancyGrid:
    """:class:`OccupancyGrid` of a nav_msgs/OccupancyGrid (origin rotation ignored)."""
    info = msg.info
    data = np.asarray(msg.data, dtype=np.int8).reshape(int(info.height), int(info.width))
    return OccupancyGrid(
        data=data.copy(),
        # resolution is float32 on the wire: keep the decimal value that was written
        resolution_m=float(f"{float(info.resolution):.7g}"),
        origin_x_m=float(info.origin.position.x),
        origin_y_m=float(info.origin.position.y),
        stamp_ns=stamp_ns(msg.header.stamp),
        frame_id=msg.header.frame_id or "map",
    )


def detections_msg(boxes: Iterable[Box], stamp: int, frame_id: str) -> Any:
    """vision_msgs/Detection2DArray of ``boxes`` (px; centre + size)."""
    cls = message_class
    hdr = header(stamp, frame_id)
    detections = []
    zero_pose = cls("geometry_msgs/msg/PoseWithCovariance")(
        pose=pose_stamped(np.eye(4), stamp, frame_id).pose, covariance=np.zeros(36)
    )
    for box in boxes:
        center = cls("vision_msgs/msg/Pose2D")(
            position=cls("vision_msgs/msg/Point2D")(
                x=(box.x_min + box.x_max) / 2.0, y=(box.y_min + box.y_max) / 2.0
            ),
            theta=0.0,
        )
        hypothesis = cls("vision_msgs/msg/ObjectHypothesisWithPose")(
            hypothesis=cls("vision_msgs/msg/ObjectHypothesis")(
                class_id=box.label, score=float(box.score)
            ),
            pose=zero_pose,
        )
        detections.append(
            cls("vision_msgs/msg/Detection2D")(
                header=hdr,
                results=[hypothesis],
                bbox=cls("vision_msgs/msg/BoundingBox2D")(
                    center=center, size_x=float(box.width), size_y=float(box.height)
                ),
                id=box.instance,
            )
        )
    return cls("vision_msgs/msg/Detection2DArray")(header=hdr, detections=detections)


def boxes_from_msg(msg: Any) -> tuple[Box, ...]:
    """:class:`Box` records of a vision_msgs/Detection2DArray."""
    boxes = []
    for det in msg.detections:
        c, sx, sy = det.bbox.center.position, det.bbox.size_x, det.bbox.size_y
        label, score = ("", 1.0)
        if det.results:
            label = det.results[0].hypothesis.class_id
            score = float(det.results[0].hypothesis.score)
        boxes.append(
            Box(
                x_min=c.x - sx / 2.0,
                y_min=c.y - sy / 2.0,
                x_max=c.x + sx / 2.0,
                y_max=c.y + sy / 2.0,
                label=label,
                score=score,
                instance=det.id,
            )
        )
    return tuple(boxes)


def annotations_msg(boxes: Iterable[Box], stamp: int) -> Any:
    """foxglove_msgs/ImageAnnotations drawing ``boxes`` as labelled rectangles."""
    cls = message_class
    color = cls("foxglove_msgs/msg/Color")
    point = cls("foxglove_msgs/msg/Point2")
    green, clear, black = (
        color(r=0.1, g=0.9, b=0.2, a=1.0),
        color(r=0, g=0, b=0, a=0),
        color(r=0, g=0, b=0, a=0.6),
    )
    points, texts = [], []
    for box in boxes:
        corners = [
            point(x=box.x_min, y=box.y_min),
            point(x=box.x_max, y=box.y_min),
            point(x=box.x_max, y=box.y_max),
            point(x=box.x_min, y=box.y_max),
        ]
        points.append(
            cls("foxglove_msgs/msg/PointsAnnotation")(
                timestamp=time_msg(stamp),
                type=2,  # LINE_LOOP
                points=corners,
                outline_color=green,
                outline_colors=[],
                fill_color=clear,
                thickness=2.0,
            )
        )
        texts.append(
            cls("foxglove_msgs/msg/TextAnnotation")(
                timestamp=time_msg(stamp),
                position=point(x=box.x_min, y=box.y_min),
                text=box.label,
                font_size=12.0,
                text_color=green,
                background_color=black,
            )
        )
    return cls("foxglove_msgs/msg/ImageAnnotations")(circles=[], points=points, texts=texts)


__all__ = [
    "MAX_STAMP_NS",
    "annotations_msg",
    "boxes_from_msg",
    "camera_from_info",
    "camera_info_msg",
    "detections_msg",
    "grid_from_msg",
    "header",
    "image_msg",
    "occupancy_grid_msg",
    "pose_matrix",
    "pose_stamped",
    "stamp_ns",
    "string_msg",
    "tf_message",
    "time_msg",
    "transform_matrix",
    "transform_stamped",
]
