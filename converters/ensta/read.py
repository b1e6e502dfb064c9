"""Robot ROS bags (ROS 1 ``.bag`` files, ROS 2 bag folders) into the unified schema.

Read through rosbags' ``AnyReader``. A TOML profile (default
``ensta/profile.toml``) names the topics and frames; each frame of the
output is one rgb message plus the depth message nearest in header stamp
within the pairing tolerance (:class:`rliac_data.ros.pairing.StreamPairer`); its
pose is ``map -> camera`` from the tf buffer at the rgb stamp
(:class:`rliac_data.ros.tf.TfBuffer`), or ``/slam_out_pose`` composed with the
static chain when tf does not connect the two. The bag is read once:
frames wait in a short queue until tf has passed their stamp.

Frame names are ``<bag stem>/<bag stem>_<n>`` for the n-th rgb message of
the bag (0-based, before subsampling), so names are stable whatever
``--every`` / ``--rate`` keep. ``/map`` grids are kept once per
``map.keep_every_s`` plus the last one.

Only what the bag holds is converted: a robot bag has no ground truth, no
areas and no eval split (``--eval-split FILE`` gives one); ground truth comes
from people, through an annotation file and a ground-truth layer.
"""

from __future__ import annotations

import struct
from collections import deque
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data import schema
from rliac_data.camera import Camera
from rliac_data.converters._common import ConversionLog, scale_depth_mm
from rliac_data.converters.ensta.bag import (
    ROS1_MAGIC,
    bag_error,
    bag_paths,
    mcap_encodings,
    open_bag,
    reader_errors,
)
from rliac_data.converters.ensta.profiles import (
    BagProfile,
    is_file_value,
    load_profile,
    recognise,
)
from rliac_data.converters.options import ConversionSummary, ConvertOptions, SourceInfo
from rliac_data.errors import ConversionError, DatasetError
from rliac_data.frame import Frame
from rliac_data.geometry import from_quaternion
from rliac_data.grid import OccupancyGrid
from rliac_data.mcap import images
from rliac_data.mcap.messages import camera_from_info, grid_from_msg, pose_matrix
from rliac_data.mcap.writer import DatasetWriter
from rliac_data.progress import progress
from rliac_data.ros.pairing import Pair, StreamPairer
from rliac_data.ros.registration import DepthRegistration, registered_topic, same_intrinsics
from rliac_data.ros.tf import TfBuffer, TfLookupError, normalize_frame

NAME = "ensta"
CONVERTER_NAME = "rliac rosbag"

IMAGE_TYPE = "sensor_msgs/msg/Image"
COMPRESSED_TYPE = "sensor_msgs/msg/CompressedImage"
TF_TYPES = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")
RGB_ENCODINGS = ("rgb8", "bgr8", "rgba8", "bgra8", "mono8", "8UC1")
DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")

#: Frames waiting for tf beyond this many are decided with what tf has.
MAX_PENDING_FRAMES = 64
#: Batches of 16 messages the bag reader thread reads ahead of the decoding.
READ_AHEAD = 4


# -- opening ---------------------------------------------------------------------------


def detect(source: Path) -> str | None:
    """One line saying what recording ``source`` is, or None if it is none."""
    source = Path(source)
    if source.is_file() and source.suffix == ".bag":
        with source.open("rb") as f:
            if f.read(13) == ROS1_MAGIC:
                return f"ROS 1 bag {source.name} ({source.stat().st_size / 2**20:.1f} MiB)"
        # Claimed by name, so that converting it says what is wrong with it.
        return f"{source.name}, named as a ROS 1 bag but without the '#ROSBAG V2.0' header"
    if source.is_file() and source.suffix == ".mcap":
        encodings = mcap_encodings(source)
        if encodings is None:
            return None  # a unified dataset, or no readable MCAP
        kinds = ", ".join(sorted(set(encodings.values()))) or "no channels"
        return f"ROS 2 bag file {source.name} (MCAP storage, {kinds} messages)"
    if source.is_file() and source.suffix == ".db3":
        return f"ROS 2 bag file {source.name} (sqlite3 storage)"
    if source.is_dir():
        if (source / "metadata.yaml").is_file():
            return f"ROS 2 bag folder {source.name}"
        bags = sorted(source.glob("*.bag"))
        if bags:
            return f"{len(bags)} ROS 1 bag(s) in {source.name}"
    return None


# -- topics ---------------------------------------------------------------------------


@dataclass
class _Topics:
    """The connections chosen for each role."""

    rgb: list[Any] = field(default_factory=list)
    depth: list[Any] = field(default_factory=list)
    camera_info: list[Any] = field(default_factory=list)
    depth_camera_info: list[Any] = field(default_factory=list)
    tf: list[Any] = field(default_factory=list)
    tf_static: list[Any] = field(default_factory=list)
    map: list[Any] = field(default_factory=list)
    slam_pose: list[Any] = field(default_factory=list)
    names: dict[str, str] = field(default_factory=dict)

    def all(self) -> list[Any]:
        return [
            *self.rgb,
            *self.depth,
            *self.camera_info,
            *self.tf,
            *self.tf_static,
            *self.map,
            *self.slam_pose,
        ]


def _bag_topics(reader: Any) -> str:
    counts: dict[tuple[str, str], int] = {}
    for c in reader.connections:
        counts[c.topic, c.msgtype] = counts.get((c.topic, c.msgtype), 0) + c.msgcount
    return ", ".join(f"{t} ({m}, {n} messages)" for (t, m), n in sorted(counts.items()))


def _select(reader: Any, profile: BagProfile, source: Path) -> _Topics:
    """Pick the connections of each role; rgb and depth are required."""
    by_topic: dict[str, list[Any]] = {}
    for conn in reader.connections:
        by_topic.setdefault(conn.topic, []).append(conn)
    chosen = _Topics()
    expected = {
        "rgb": (IMAGE_TYPE, COMPRESSED_TYPE),
        "depth": (IMAGE_TYPE, COMPRESSED_TYPE),
        "camera_info": ("sensor_msgs/msg/CameraInfo",),
        "tf": TF_TYPES,
        "tf_static": TF_TYPES,
        "map": ("nav_msgs/msg/OccupancyGrid",),
        "slam_pose": ("geometry_msgs/msg/PoseStamped",),
    }
    for role, types in expected.items():
        for topic in getattr(profile, role):
            conns = [c for c in by_topic.get(topic, []) if c.msgtype in types and c.msgcount]
            if conns:
                setattr(chosen, role, conns)
                chosen.names[role] = topic
                break
            if topic in by_topic and by_topic[topic][0].msgtype not in types:
                got = by_topic[topic][0].msgtype
                msg = f"{source}: topic {topic} has type {got}; expected {' or '.join(types)}"
                raise ConversionError(msg)
    for role in ("rgb", "depth"):
        if role not in chosen.names:
            looked = ", ".join(getattr(profile, role))
            unreadable = [t for t in getattr(profile, role) if t in reader.unparsed]
            why = "".join(f"; {t} cannot be read: {reader.unparsed[t]}" for t in unreadable)
            msg = (
                f"{source}: no {role} topic (looked for {looked}){why}; the bag has: "
                f"{_bag_topics(reader) or 'no topics'}. No built-in camera profile fits "
                "(`rliac-data profiles` lists them); start one with `rliac-data profiles show "
                "openni > my.toml`, name the right topics and pass --profile my.toml"
            )
            raise ConversionError(msg)
    infos = profile.depth_camera_info or (sibling_camera_info(chosen.names["depth"]),)
    for topic in infos:
        conns = [
            c
            for c in by_topic.get(topic, [])
            if c.msgtype == "sensor_msgs/msg/CameraInfo" and c.msgcount
        ]
        if conns:
            chosen.depth_camera_info = conns
            chosen.names["depth_camera_info"] = topic
            break
    roles: dict[str, list[str]] = {}
    for role, topic in chosen.names.items():
        if role != "depth_camera_info":  # may be the rgb camera_info (kinect2: one for both)
            roles.setdefault(topic, []).append(role)
    shared = {t: r for t, r in roles.items() if len(r) > 1}
    if shared:
        detail = "; ".join(f"{t} is both {' and '.join(r)}" for t, r in shared.items())
        msg = (
            f"{source}: one topic for two roles ({detail}); each role needs its own topic "
            "(rgb and depth are separate images): name them in a profile (--profile)"
        )
        raise ConversionError(msg)
    return chosen


def sibling_camera_info(image_topic: str) -> str:
    """The camera_info topic beside ``image_topic`` (image_transport's rule).

    ``/camera/depth/image_rect_raw`` and its ``/compressedDepth`` give
    ``/camera/depth/camera_info``.
    """
    topic = image_topic
    for suffix in ("/compressedDepth", "/compressed"):
        if topic.endswith(suffix):
            topic = topic[: -len(suffix)]
    head, _, _ = topic.rpartition("/")
    return f"{head}/camera_info"


def _profile(reader: Any, options: ConvertOptions) -> tuple[BagProfile, str]:
    """The profile of the conversion and the summary's first line about it.

    ``--profile`` (a built-in name or a file) when given, else the first
    built-in whose topics the bag has, else openni (whose refusal then lists
    the bag's topics).
    """
    if options.profile is not None:
        profile = load_profile(options.profile)
        if is_file_value(str(options.profile)):
            return profile, f"profile: {options.profile} (--profile)"
        return profile, f"profile: {profile.label} (--profile {options.profile})"
    topics = [c.topic for c in reader.connections if c.msgcount]
    found = recognise(topics)
    if found is None:
        return load_profile(None), ""
    return found[1], f"recognised: {found[1].label}"


def _header_stamp_ns(raw: bytes | memoryview, is2: bool) -> int:
    """Header stamp (ns) of a message whose first field is a std_msgs/Header."""
    if is2:  # 4-byte CDR encapsulation, then int32 sec, uint32 nanosec
        sec, nsec = struct.unpack_from("<iI", raw, 4)
    else:  # uint32 seq, uint32 sec, uint32 nsec
        sec, nsec = struct.unpack_from("<II", raw, 4)
    return int(sec) * 1_000_000_000 + int(nsec)


# -- probing ---------------------------------------------------------------------------


def _first(reader: Any, conns: Sequence[Any]) -> Any | None:
    for conn, _, raw in reader.messages(connections=list(conns)):
        return reader.deserialize(raw, conn.msgtype)
    return None


def _static_buffer(reader: Any, topics: _Topics) -> TfBuffer:
    buffer = TfBuffer()
    if topics.tf_static:
        for conn, _, raw in reader.messages(connections=topics.tf_static):
            buffer.add_message(reader.deserialize(raw, conn.msgtype), static=True)
    return buffer


def _camera(reader: Any, topics: _Topics, profile: BagProfile, source: Path) -> tuple[Camera, str]:
    """The rgb camera and whether its intrinsics are ``calibrated`` or ``assumed``."""
    info = _first(reader, topics.camera_info) if topics.camera_info else None
    given = all(v > 0 for v in (profile.fx, profile.fy, profile.cx, profile.cy))
    if info is not None:
        try:
            camera = camera_from_info(info)
        except DatasetError as err:  # an uncalibrated driver's zero K, a zero size
            msg = f"{source}: {topics.names['camera_info']}: {err}; give [camera] in a profile"
            raise ConversionError(msg) from err
        given = True
    else:
        image = _first(reader, topics.rgb)
        if image is None:
            msg = f"{source}: the rgb topic {topics.names['rgb']} has no messages"
            raise ConversionError(msg)
        size = _image_size(image)
        kinect = Camera.kinect(*size)
        camera = Camera(
            width=size[0],
            height=size[1],
            fx=profile.fx or kinect.fx,
            fy=profile.fy or kinect.fy,
            cx=profile.cx or kinect.cx,
            cy=profile.cy or kinect.cy,
            frame_id=image.header.frame_id or "camera_rgb_optical_frame",
        )
    frame_id = normalize_frame(profile.camera_frame or camera.frame_id)
    camera = replace(camera, frame_id=frame_id or "camera_rgb_optical_frame")
    return camera, "calibrated" if given else "assumed"


def _image_size(msg: Any) -> tuple[int, int]:
    if hasattr(msg, "width"):
        return int(msg.width), int(msg.height)
    return images.compressed_rgb_array(msg).shape[1::-1]


#: /tf messages read to find the mounting when /tf_static lacks it (pre-tf2 bags).
MOUNT_SEARCH_MESSAGES = 200


def _base_to_camera(
    reader: Any, topics: _Topics, profile: BagProfile, camera_frame: str
) -> np.ndarray | None:
    """``T_base_camera`` (m) (:func:`_fixed_transform`)."""
    return _fixed_transform(reader, topics, normalize_frame(profile.base_frame), camera_frame)


def _fixed_transform(reader: Any, topics: _Topics, target: str, source: str) -> np.ndarray | None:
    """``T_target_source`` (m) of a fixed mounting: from /tf_static, else the first /tf messages.

    Bags recorded before tf2 publish the fixed mounting on /tf
    (static_transform_publisher at 10 Hz); the first sample of it is used.
    None when neither connects the two frames.
    """
    buffer = _static_buffer(reader, topics)
    if target in buffer.frames and buffer.can_transform(target, source):
        return buffer.lookup(target, source, 0)
    if topics.tf:
        messages = reader.messages(connections=topics.tf)
        for _, (conn, _, raw) in zip(range(MOUNT_SEARCH_MESSAGES), messages, strict=False):
            buffer.add_message(reader.deserialize(raw, conn.msgtype))
            latest = buffer.chain_latest_ns(target, source)
            if target in buffer.frames and latest is not None:
                try:
                    return buffer.lookup(target, source, latest)
                except TfLookupError:  # an edge of the chain starts later: read on
                    continue
    return None


@dataclass(frozen=True, eq=False)
class _DepthPlan:
    """What happens to the depth images: registered here, or kept as recorded.

    Attributes:
        registration: the reprojection into the rgb camera, None = depth kept.
        metadata: the ``rliac.depth`` metadata record.
        note: the summary line.
    """

    registration: DepthRegistration | None
    metadata: dict[str, str]
    note: str


def _depth_plan(
    reader: Any,
    topics: _Topics,
    profile: BagProfile,
    colour: Camera,
    source: Path,
    *,
    register: bool,
) -> _DepthPlan:
    """Whether and how depth is registered to the rgb camera ``colour``.

    Depth passes as recorded when ``register`` is False (``--no-register``),
    when its topic says a driver registered it (``depth_registered``,
    ``aligned_depth_to_color``, ``depth_to_rgb``), or when it is in the rgb
    optical frame with the rgb intrinsics (or no intrinsics of its own).
    Otherwise it is reprojected with the depth camera_info (or the
    profile's ``[camera] depth_*``) and ``T_colour_depth`` from tf (or the
    profile's ``[camera] depth_to_colour``).

    Raises:
        ConversionError: depth needs registering and its intrinsics or the
            transform are missing (names the profile key that supplies them).
    """
    topic = topics.names["depth"]
    meta = {"depth_topic": topic, "colour_frame": colour.frame_id}
    if not register:
        note = f"depth NOT registered (--no-register): {topic} kept pixel for pixel as recorded"
        return _DepthPlan(None, {**meta, "registration": "none"}, note)
    if registered_topic(topic):
        note = f"depth registered to rgb by the driver ({topic}), kept as recorded"
        return _DepthPlan(None, {**meta, "registration": "source"}, note)
    info = _first(reader, topics.depth_camera_info) if topics.depth_camera_info else None
    first = _first(reader, topics.depth)
    if first is None:
        msg = f"{source}: the depth topic {topic} has no messages"
        raise ConversionError(msg)
    frame = normalize_frame(
        profile.depth_frame
        or (str(info.header.frame_id) if info is not None else "")
        or str(first.header.frame_id)
    )
    depth_cam: Camera | None = None
    if info is not None:
        try:
            depth_cam = replace(camera_from_info(info), frame_id=frame)
        except DatasetError as err:
            name = topics.names["depth_camera_info"]
            msg = f"{source}: {name}: {err}; give [camera] depth_fx, depth_fy, depth_cx, depth_cy in a profile"
            raise ConversionError(msg) from err
    elif all(
        v > 0 for v in (profile.depth_fx, profile.depth_fy, profile.depth_cx, profile.depth_cy)
    ):
        w, h = _image_size(first)
        depth_cam = Camera(
            width=w,
            height=h,
            fx=profile.depth_fx,
            fy=profile.depth_fy,
            cx=profile.depth_cx,
            cy=profile.depth_cy,
            frame_id=frame,
        )
    same_frame = frame in ("", colour.frame_id)
    if same_frame and (depth_cam is None or same_intrinsics(depth_cam, colour)):
        why = "the rgb optical frame" + (" and intrinsics" if depth_cam is not None else "")
        note = f"depth already registered to rgb ({topic} has {why}), kept as recorded"
        return _DepthPlan(None, {**meta, "registration": "source"}, note)
    where = f"depth on {topic} ({frame}) is not registered to rgb ({colour.frame_id})"
    if depth_cam is None:
        looked = ", ".join(profile.depth_camera_info or (sibling_camera_info(topic),))
        msg = (
            f"{source}: {where} and its intrinsics are missing: no depth camera_info (looked "
            f"for {looked}); name it in a profile ([topics] depth_camera_info) or give [camera] "
            "depth_fx, depth_fy, depth_cx, depth_cy, or pass --no-register to keep depth as recorded"
        )
        raise ConversionError(msg)
    if profile.depth_to_colour:
        given = profile.depth_to_colour
        if len(given) != 7:
            msg = (
                f"Profile [camera] depth_to_colour: expected [x, y, z, qx, qy, qz, qw] (7 "
                f"numbers), but got {len(given)}"
            )
            raise ConversionError(msg)
        colour_from_depth = from_quaternion(np.array(given[:3]), np.array(given[3:]))
        origin = "profile [camera] depth_to_colour"
    elif same_frame:
        colour_from_depth, origin = np.eye(4), "one optical frame"
    else:
        found = _fixed_transform(reader, topics, colour.frame_id, frame)
        if found is None:
            msg = (
                f"{source}: {where} and the transform between them is missing: no tf from "
                f"{frame} to {colour.frame_id} in /tf_static or /tf; give [camera] "
                "depth_to_colour = [x, y, z, qx, qy, qz, qw] (m, T_colour_depth) in a profile, "
                "or pass --no-register to keep depth as recorded"
            )
            raise ConversionError(msg)
        colour_from_depth, origin = found, "tf"
    registration = DepthRegistration(depth_cam, colour, colour_from_depth)
    note = (
        f"depth registered to rgb: {frame} -> {colour.frame_id} ({origin}, baseline "
        f"{100 * registration.baseline_m:.1f} cm; depth {depth_cam.width}x{depth_cam.height} "
        f"fx {depth_cam.fx:.1f} px -> rgb {colour.width}x{colour.height} fx {colour.fx:.1f} px)"
    )
    record = {**meta, "registration": "rliac", "transform": origin, **registration.describe()}
    return _DepthPlan(registration, record, note)


def probe(source: Path, options: ConvertOptions) -> SourceInfo:
    """Camera, mounting and names of bag ``source`` (reads camera_info and /tf_static)."""
    source = Path(source)
    reader = open_bag(source)
    try:
        profile, _ = _profile(reader, options)
        topics = _select(reader, profile, source)
        camera, intrinsics = _camera(reader, topics, profile, source)
        base_to_camera = _base_to_camera(reader, topics, profile, camera.frame_id)
        has_poses = bool(topics.tf or topics.slam_pose)
        count = sum(c.msgcount for c in topics.rgb)
        kind = "ROS 2 bag" if reader.is2 else "ROS 1 bag"
    except reader_errors() as err:
        raise bag_error(source, err, ros2=reader.is2) from err
    finally:
        reader.close()
    return SourceInfo(
        dataset_name=profile.name or _stem(source),
        camera=camera,
        source_format=profile.source_format,
        converter=CONVERTER_NAME,
        poses="measured" if has_poses else "none",
        base_to_camera=base_to_camera,
        intrinsics=intrinsics,
        description=(
            f"{kind} with {count} rgb frames on {topics.names['rgb']}, depth on "
            f"{topics.names['depth']}, {camera.width}x{camera.height}"
        ),
    )


def _stem(source: Path) -> str:
    source = Path(source)
    return source.stem if source.is_file() else source.name


# -- conversion ------------------------------------------------------------------------


@dataclass
class _Candidate:
    """An rgb message with its depth partner, waiting to become a frame."""

    index: int
    pair: Pair[tuple[Any, bytes], tuple[Any, bytes]]


class _BagStream:
    """Reads the bag once: tf, poses and maps into buffers; rgb/depth pairs out."""

    def __init__(
        self, reader: Any, topics: _Topics, profile: BagProfile, *, strict: bool = False
    ) -> None:
        self.reader, self.topics, self.profile = reader, topics, profile
        self.strict = strict
        self.bad_maps: list[str] = []  # grids that are no grid (topic, stamp, why)
        extrapolation = round(profile.tf_extrapolation_ms * 1e6)
        self.tf = TfBuffer(max_extrapolation_ns=extrapolation)
        self.fallback = TfBuffer(max_extrapolation_ns=extrapolation)
        self.pairer: StreamPairer[tuple[Any, bytes], tuple[Any, bytes]] = StreamPairer(
            profile.tolerance_ns
        )
        self.maps: deque[OccupancyGrid] = deque()  # kept, not yet written
        self.last_kept_ns: int | None = None
        self.maps_seen = 0
        self.last_map: OccupancyGrid | None = None
        self.rgb_count = 0
        self.roles = {id(c): role for role in topics.names for c in getattr(topics, role)}

    def _pose_horizon(self, camera_frame: str) -> int | None:
        """Stamp (ns) up to which a camera pose can be looked up now, None = not yet."""
        map_frame = self.profile.map_frame
        stamps = [
            s
            for s in (
                self.tf.chain_latest_ns(map_frame, camera_frame),
                self.fallback.chain_latest_ns(map_frame, camera_frame),
            )
            if s is not None
        ]
        return max(stamps) if stamps else None

    def _keep_map(self, grid: OccupancyGrid) -> None:
        self.maps_seen += 1
        self.last_map = grid
        period = round(self.profile.map_keep_every_s * 1e9)
        if period <= 0:
            return
        if self.last_kept_ns is None or grid.stamp_ns - self.last_kept_ns >= period:
            self.maps.append(grid)
            self.last_kept_ns = grid.stamp_ns

    def candidates(self, camera_frame: str) -> Iterator[_Candidate]:
        """Pairs in rgb order, each once tf covers its stamp (or the bag ended).

        A frame waits while the tf chain map -> ``camera_frame`` has no sample
        at or after its stamp; at most MAX_PENDING_FRAMES wait.
        """
        reader, is2 = self.reader, bool(self.reader.is2)
        pending: deque[_Candidate] = deque()
        indices: deque[int] = deque()
        base = normalize_frame(self.profile.base_frame)
        map_frame = normalize_frame(self.profile.map_frame)
        horizon: int | None = None  # changes only when a tf or slam pose comes in
        for conn, log_ns, raw in reader.messages(self.topics.all(), read_ahead=READ_AHEAD):
            role = self.roles[id(conn)]
            decided: list[Pair[tuple[Any, bytes], tuple[Any, bytes]]] = []
            if role == "rgb":
                indices.append(self.rgb_count)
                self.rgb_count += 1
                stamp = _header_stamp_ns(raw, is2) or log_ns  # unstamped: time of recording
                decided = self.pairer.add_left(stamp, (conn, raw))
            elif role == "depth":
                stamp = _header_stamp_ns(raw, is2) or log_ns
                decided = self.pairer.add_right(stamp, (conn, raw))
            elif role in ("tf", "tf_static"):
                msg = reader.deserialize(raw, conn.msgtype)
                self.tf.add_message(msg, static=role == "tf_static")
                if role == "tf_static":
                    self.fallback.add_message(msg, static=True)
            elif role == "slam_pose":
                msg = reader.deserialize(raw, conn.msgtype)
                stamp = _header_stamp_ns(raw, is2) or log_ns
                parent = normalize_frame(msg.header.frame_id) or map_frame
                self.fallback.add_transform(parent, base, stamp, pose_matrix(msg.pose))
            elif role == "map":
                try:
                    grid = grid_from_msg(reader.deserialize(raw, conn.msgtype))
                except DatasetError as err:
                    stamp = _header_stamp_ns(raw, is2) or log_ns
                    self.bad_maps.append(f"{conn.topic} at {stamp} ns: {err}")
                    if self.strict:
                        msg = f"{conn.topic} at {stamp} ns: {err}; without --strict bad grids are skipped"
                        raise ConversionError(msg) from err
                    continue
                self._keep_map(grid)
            for pair in decided:
                pending.append(_Candidate(indices.popleft(), pair))
            if role in ("tf", "tf_static", "slam_pose"):
                horizon = self._pose_horizon(camera_frame)
            while pending and (
                len(pending) > MAX_PENDING_FRAMES
                or (horizon is not None and pending[0].pair.left_ns <= horizon)
            ):
                yield pending.popleft()
        for pair in self.pairer.finish():
            pending.append(_Candidate(indices.popleft(), pair))
        yield from pending

    def pose(self, camera_frame: str, stamp_ns: int) -> np.ndarray:
        """``T_map_camera`` at ``stamp_ns``: tf chain first, then slam pose + static chain."""
        map_frame = self.profile.map_frame
        if self.tf.can_transform(map_frame, camera_frame):
            try:
                return self.tf.lookup(map_frame, camera_frame, stamp_ns)
            except TfLookupError:
                if not self.fallback.can_transform(map_frame, camera_frame):
                    raise
        return self.fallback.lookup(map_frame, camera_frame, stamp_ns)


def _decode_rgb(msg: Any, msgtype: str, topic: str, name: str) -> np.ndarray:
    if msgtype == COMPRESSED_TYPE:
        fmt = str(msg.format).lower()
        if not any(c in fmt for c in ("jpeg", "jpg", "png")):
            error = f"frame {name}: unknown CompressedImage format {msg.format!r} on {topic}; expected jpeg or png"
            raise ConversionError(error)
        return images.compressed_rgb_array(msg)
    if msg.encoding not in RGB_ENCODINGS:
        error = (
            f"frame {name}: unknown rgb encoding {msg.encoding!r} on {topic}; expected one of "
            f"{', '.join(RGB_ENCODINGS)}"
        )
        raise ConversionError(error)
    return images.rgb_array(msg)


def _decode_depth(msg: Any, msgtype: str, topic: str, name: str, profile: BagProfile) -> np.ndarray:
    if msgtype == COMPRESSED_TYPE:
        fmt = str(msg.format)
        if "compressedDepth" not in fmt or not fmt.strip().startswith(("16UC1", "mono16")):
            error = f"frame {name}: unknown depth format {fmt!r} on {topic}; expected '16UC1; compressedDepth'"
            raise ConversionError(error)
        depth = images.compressed_depth_mm_array(msg)
    else:
        if msg.encoding not in DEPTH_ENCODINGS:
            error = (
                f"frame {name}: unknown depth encoding {msg.encoding!r} on {topic}; expected one "
                f"of {', '.join(DEPTH_ENCODINGS)}"
            )
            raise ConversionError(error)
        depth = images.depth_mm_array(msg, scale_m=profile.float_scale_m)
        if msg.encoding == "32FC1":
            return depth
    return scale_depth_mm(depth, profile.uint16_scale_mm)


class _Converter:
    """State of one bag conversion."""

    def __init__(self, source: Path, writer: DatasetWriter, options: ConvertOptions) -> None:
        self.source, self.writer, self.options = source, writer, options
        self.profile = load_profile(None)  # set from the bag's topics in _run
        self.recognised = ""
        self.depth_plan: _DepthPlan | None = None
        self.stem = _stem(source)
        self.log = ConversionLog(source, NAME, options)
        self.maps_written = 0
        self.last_written_map: OccupancyGrid | None = None
        self.end_stamp = 0  # newest stamp given to the writer (ns)
        self.unparsed: dict[str, str] = {}  # topics of the bag that cannot be decoded
        self.reindexed: list[str] = []  # bags read without their index (cut short)

    def _write_map(self, grid: OccupancyGrid) -> None:
        # The writer needs stamps in order: a grid older than the last frame moves up.
        stamp = max(grid.stamp_ns, self.end_stamp)
        self.writer.write_map(replace(grid, stamp_ns=stamp) if stamp != grid.stamp_ns else grid)
        self.end_stamp = stamp
        self.maps_written += 1
        self.last_written_map = grid

    def _write_maps_until(self, maps: deque[OccupancyGrid], stamp_ns: int) -> None:
        while maps and maps[0].stamp_ns <= stamp_ns:
            self._write_map(maps.popleft())

    def run(self) -> ConversionSummary:
        reader = open_bag(self.source)
        try:
            return self._run(reader)
        except OSError as err:
            if err.errno is not None:  # the system's (disk full, permissions), not the bag's
                where = err.filename or self.source
                msg = f"{where}: {err.strerror or err} while converting {self.source}"
                raise ConversionError(msg) from err
            raise bag_error(self.source, err, ros2=reader.is2) from err
        except reader_errors() as err:
            raise bag_error(self.source, err, ros2=reader.is2) from err
        finally:
            reader.close()

    def _run(self, reader: Any) -> ConversionSummary:
        self.profile, self.recognised = _profile(reader, self.options)
        profile, writer, options, log = self.profile, self.writer, self.options, self.log
        topics = _select(reader, profile, self.source)
        self.depth_plan = _depth_plan(
            reader, topics, profile, writer.camera, self.source, register=options.register_depth
        )
        writer.add_metadata(schema.DEPTH_METADATA_NAME, self.depth_plan.metadata)
        self.unparsed = dict(reader.unparsed)
        self.reindexed = list(reader.reindexed)
        stream = _BagStream(reader, topics, profile, strict=options.strict)
        camera = writer.camera
        has_poses = bool(topics.tf or topics.slam_pose)
        last_stamp: int | None = None
        tol_ms = f"{profile.tolerance_ms:g} ms"
        total = sum(c.msgcount for c in topics.rgb)
        for cand in progress(
            stream.candidates(camera.frame_id), total=total, desc="convert", quiet=options.quiet
        ):
            name = f"{self.stem}/{self.stem}_{cand.index}"
            pair = cand.pair
            stamp = pair.left_ns
            if pair.right is None:
                log.skip(name, f"no depth within {tol_ms}", f"rgb at {stamp} ns")
                continue
            if last_stamp is not None and stamp < last_stamp:
                log.skip(name, "rgb stamp out of order", f"{stamp} ns after {last_stamp} ns")
                continue
            if not log.keep(stamp):
                continue
            pose = None
            if has_poses:
                try:
                    pose = stream.pose(camera.frame_id, stamp)
                except TfLookupError as err:
                    log.skip(name, "no pose at the rgb stamp", str(err))
                    continue
            frame = self._decode(name, stamp, pair, reader, topics, pose)
            if frame is None:
                continue
            self._write_maps_until(stream.maps, stamp)
            writer.write_frame(frame)
            log.wrote(name)
            last_stamp = self.end_stamp = stamp
        return self._finish(stream)

    def _decode(
        self,
        name: str,
        stamp: int,
        pair: Pair[tuple[Any, bytes], tuple[Any, bytes]],
        reader: Any,
        topics: _Topics,
        pose: np.ndarray | None,
    ) -> Frame | None:
        (rgb_conn, rgb_raw), right = pair.left, pair.right
        assert right is not None
        depth_conn, depth_raw = right
        try:
            rgb_msg = reader.deserialize(rgb_raw, rgb_conn.msgtype)
            rgb = _decode_rgb(rgb_msg, rgb_conn.msgtype, rgb_conn.topic, name)
        except DatasetError as err:
            self.log.skip(name, "unreadable rgb", str(err))
            return None
        except reader_errors() as err:
            self.log.skip(name, "unreadable rgb", f"{type(err).__name__}: {err}")
            return None
        try:
            depth_msg = reader.deserialize(depth_raw, depth_conn.msgtype)
            depth = _decode_depth(
                depth_msg, depth_conn.msgtype, depth_conn.topic, name, self.profile
            )
            if self.depth_plan is not None and self.depth_plan.registration is not None:
                depth = self.depth_plan.registration(depth)
        except DatasetError as err:
            self.log.skip(name, "unreadable depth", str(err))
            return None
        except reader_errors() as err:
            self.log.skip(name, "unreadable depth", f"{type(err).__name__}: {err}")
            return None
        camera = self.writer.camera
        if rgb.shape[:2] != depth.shape or rgb.shape[:2] != (camera.height, camera.width):
            msg = (
                f"{self.source}: frame {name}: rgb is {rgb.shape[1]}x{rgb.shape[0]} "
                f"({rgb_conn.topic}), depth is {depth.shape[1]}x{depth.shape[0]} "
                f"({depth_conn.topic}), camera_info says {camera.width}x{camera.height}; "
                + (
                    "depth kept as recorded (--no-register) must be registered to rgb already"
                    if not self.options.register_depth
                    else "depth must be registered to rgb: give its camera_info "
                    "([topics] depth_camera_info) and optical frame ([frames] depth) in a profile"
                )
            )
            raise ConversionError(msg)
        return Frame(name=name, stamp_ns=stamp, rgb=rgb, depth_mm=depth, pose_map_camera=pose)

    def _finish(self, stream: _BagStream) -> ConversionSummary:
        while stream.maps:
            self._write_map(stream.maps.popleft())
        last = stream.last_map
        if last is not None and last is not self.last_written_map:
            self._write_map(last)  # the last grid is always kept
        notes: list[str] = [self.depth_plan.note] if self.depth_plan is not None else []
        unmatched_depth = stream.pairer.unmatched_right
        if unmatched_depth:
            notes.append(f"depth messages without an rgb partner: {unmatched_depth}")
        notes.append(f"/map grids: {stream.maps_seen} in the bag, {self.maps_written} kept")
        if stream.bad_maps:
            notes.append(
                f"warning: {len(stream.bad_maps)} grids skipped as unreadable "
                f"(first: {stream.bad_maps[0]})"
            )
        notes += [f"warning: {line}" for line in self.reindexed]
        for topic, why in sorted(self.unparsed.items()):
            notes.append(f"warning: topic {topic} left out: {why}")
        summary = self.log.finish(self.writer, notes=notes)
        return replace(summary, recognised=self.recognised)


def convert(source: Path, writer: DatasetWriter, options: ConvertOptions) -> ConversionSummary:
    """Convert bag ``source`` into ``writer``.

    Args:
        source: a ``.bag`` file, a folder of split ``.bag`` files or a ROS 2 bag folder.
        writer: the open writer, made from :func:`probe`'s :class:`SourceInfo`
            (its camera must match the bag's).
        options: the user's options.

    Raises:
        ConversionError: missing topic, unknown encoding, rgb/depth size
            mismatch, corrupt or unindexed bag, or (with ``options.strict``)
            an unreadable frame.
    """
    return _Converter(Path(source), writer, options).run()


__all__ = [
    "CONVERTER_NAME",
    "NAME",
    "BagProfile",
    "bag_paths",
    "convert",
    "detect",
    "load_profile",
    "open_bag",
    "probe",
]
