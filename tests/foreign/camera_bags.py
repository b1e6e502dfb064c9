"""ROS bags laid out as today's RGB-D camera drivers record them, written by rosbags alone.

Each :class:`Layout` is one driver's topics, optical frames and encodings (as
their documentation names them: realsense-ros 4.x, Azure_Kinect_ROS_Driver,
OrbbecSDK_ROS2, depthai-ros, zed-ros2-wrapper, iai_kinect2, openni);
:func:`camera_bag` writes the colour and depth images, both camera_infos and
the ``/tf_static`` mounting with rosbags' own Humble (ROS 2) or Noetic
(ROS 1) types, none of rliac's. The images are the caller's (a generated
building's renders, or a plane).
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from foreign.foreign_writers import PERIOD_NS, T0, _Ros

from rliac_data.camera import Camera


@dataclass(frozen=True)
class Layout:
    """One driver's bag layout.

    Attributes:
        rgb, rgb_info, depth, depth_info: topics (depth_info None = none recorded).
        rgb_frame, depth_frame: optical frames of the images.
        rgb_encoding: rgb8, bgr8 or bgra8.
        depth_encoding: 16UC1 (mm), 32FC1 (m) or compressedDepth (16UC1 PNG).
        ros2: a ROS 2 (Humble) bag folder, else a ROS 1 (Noetic) bag.
    """

    rgb: str
    rgb_info: str
    depth: str
    depth_info: str | None
    rgb_frame: str
    depth_frame: str
    rgb_encoding: str = "rgb8"
    depth_encoding: str = "16UC1"
    ros2: bool = True


#: The drivers' own layouts (topics from their documentation), by built-in profile name.
LAYOUTS: dict[str, Layout] = {
    "realsense": Layout(
        "/camera/camera/color/image_raw",
        "/camera/camera/color/camera_info",
        "/camera/camera/depth/image_rect_raw",
        "/camera/camera/depth/camera_info",
        "camera_color_optical_frame",
        "camera_depth_optical_frame",
    ),
    "azure-kinect": Layout(
        "/rgb/image_raw",
        "/rgb/camera_info",
        "/depth/image_raw",
        "/depth/camera_info",
        "rgb_camera_link",
        "depth_camera_link",
        rgb_encoding="bgra8",
        depth_encoding="32FC1",
    ),
    "orbbec": Layout(
        "/camera/color/image_raw",
        "/camera/color/camera_info",
        "/camera/depth/image_raw",
        "/camera/depth/camera_info",
        "camera_color_optical_frame",
        "camera_depth_optical_frame",
    ),
    "oak-d": Layout(
        "/oak/rgb/image_raw",
        "/oak/rgb/camera_info",
        "/oak/stereo/image_raw",
        "/oak/stereo/camera_info",
        "oak_rgb_camera_optical_frame",
        "oak_rgb_camera_optical_frame",  # depthai-ros aligns stereo to rgb by default
        rgb_encoding="bgr8",
    ),
    "zed": Layout(
        "/zed/zed_node/rgb/image_rect_color",
        "/zed/zed_node/rgb/camera_info",
        "/zed/zed_node/depth/depth_registered",
        "/zed/zed_node/depth/camera_info",
        "zed_left_camera_optical_frame",
        "zed_left_camera_optical_frame",
        rgb_encoding="bgra8",
        depth_encoding="32FC1",
    ),
    "kinect2": Layout(
        "/kinect2/qhd/image_color_rect",
        "/kinect2/qhd/camera_info",
        "/kinect2/qhd/image_depth_rect",
        None,  # the bridge publishes one camera_info for both
        "kinect2_rgb_optical_frame",
        "kinect2_rgb_optical_frame",
        rgb_encoding="bgr8",
        ros2=False,
    ),
    "openni": Layout(
        "/camera/rgb/image_color",
        "/camera/rgb/camera_info",
        "/camera/depth_registered/image_raw/compressedDepth",
        None,
        "camera_rgb_optical_frame",
        "camera_rgb_optical_frame",
        rgb_encoding="bgr8",
        depth_encoding="compressedDepth",
        ros2=False,
    ),
}


def _tf_quat(m: np.ndarray) -> tuple[float, float, float, float]:
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(m[:3, :3]).as_quat()
    return float(x), float(y), float(z), float(w)


def camera_bag(
    path: Path,
    layout: Layout,
    colour: Camera,
    depth: Camera,
    colour_from_depth: np.ndarray,
    rgb: list[np.ndarray],
    depth_mm: list[np.ndarray],
    *,
    tf_static: bool = True,
) -> Path:
    """Write a bag of ``layout`` at ``path`` (a folder for ROS 2, a .bag for ROS 1).

    Args:
        path: where to write.
        layout: the driver's topics, frames and encodings.
        colour, depth: the two cameras' intrinsics (px) and sizes.
        colour_from_depth: ``T_colour_depth`` (m), published on /tf_static as
            ``camera_link -> rgb frame`` (identity) and ``camera_link -> depth frame``.
        rgb: HxWx3 RGB images, one per frame.
        depth_mm: depth images (uint16 mm, 0 = none), one per frame.
        tf_static: False = no /tf_static at all.
    """
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE if layout.ros2 else Stores.ROS1_NOETIC)
    if not layout.ros2:  # Noetic's store lacks tf2_msgs; a Noetic system has it
        store.register(
            get_types_from_msg(
                "geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"
            )
        )
    ros = _Ros(store, ros2=layout.ros2)
    image_t, info_t = "sensor_msgs/msg/Image", "sensor_msgs/msg/CameraInfo"
    compressed_t, tf_t = "sensor_msgs/msg/CompressedImage", "tf2_msgs/msg/TFMessage"
    depth_t = compressed_t if layout.depth_encoding == "compressedDepth" else image_t
    topics = {layout.rgb: image_t, layout.rgb_info: info_t, layout.depth: depth_t}
    if layout.depth_info is not None:
        topics[layout.depth_info] = info_t
    if tf_static:
        topics["/tf_static"] = tf_t
    msgs: list[tuple[str, int, Any]] = []
    if tf_static:
        edges = [("camera_link", layout.rgb_frame, np.eye(4))]
        if layout.depth_frame != layout.rgb_frame:
            edges.append(("camera_link", layout.depth_frame, colour_from_depth))
        msgs.append(("/tf_static", T0, ros.tf(T0, edges)))
    for i, (image, d) in enumerate(zip(rgb, depth_mm, strict=True)):
        ns = T0 + (i + 1) * PERIOD_NS
        bgr = np.ascontiguousarray(image[:, :, ::-1])
        colour_image = {
            "rgb8": image,
            "bgr8": bgr,
            "bgra8": cv2.cvtColor(image, cv2.COLOR_RGB2BGRA),
        }[layout.rgb_encoding]
        msgs.append(
            (
                layout.rgb,
                ns + 1_000,
                ros.image(ns, layout.rgb_frame, colour_image, layout.rgb_encoding),
            )
        )
        k = (colour.fx, colour.fy, colour.cx, colour.cy)
        msgs.append(
            (layout.rgb_info, ns + 2_000, ros.camera_info(ns, layout.rgb_frame, k, colour.size))
        )
        dns = ns + 2_000_000  # depth 2 ms after colour
        if layout.depth_encoding == "compressedDepth":
            ok, png = cv2.imencode(".png", d)
            assert ok
            body = b"\x00" * 12 + png.tobytes()  # image_transport's 12-byte config header
            msg = ros.compressed(dns, layout.depth_frame, "16UC1; compressedDepth png", body)
        elif layout.depth_encoding == "32FC1":
            metres = d.astype(np.float32) / np.float32(1000.0)
            metres[d == 0] = np.nan
            msg = ros.image(dns, layout.depth_frame, metres, "32FC1")
        else:
            msg = ros.image(dns, layout.depth_frame, d, "16UC1")
        msgs.append((layout.depth, dns + 1_000, msg))
        if layout.depth_info is not None:
            kd = (depth.fx, depth.fy, depth.cx, depth.cy)
            info = ros.camera_info(dns, layout.depth_frame, kd, depth.size)
            msgs.append((layout.depth_info, dns + 2_000, info))
    if layout.ros2:
        from rosbags.rosbag2 import Writer

        shutil.rmtree(path, ignore_errors=True)
        with Writer(path, version=8) as w:
            conns = {t: w.add_connection(t, m, typestore=store) for t, m in topics.items()}
            for topic, ns, msg in sorted(msgs, key=lambda m: m[1]):
                w.write(conns[topic], ns, ros.serialize(msg, topics[topic]))
    else:
        from rosbags.rosbag1 import Writer as Writer1

        with Writer1(path) as w1:
            conns = {
                t: w1.add_connection(
                    t, m, typestore=store, latching=1 if t == "/tf_static" else None
                )
                for t, m in topics.items()
            }
            for topic, ns, msg in sorted(msgs, key=lambda m: m[1]):
                w1.write(conns[topic], ns, ros.serialize(msg, topics[topic]))
    return path


__all__ = ["LAYOUTS", "Layout", "camera_bag"]
