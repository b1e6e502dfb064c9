"""Camera poses and an occupancy grid for RGB-D sequences that have none (Washington v1).

Poses come from open3d's RGB-D odometry (hybrid photometric + geometric
term). Each frame is first registered against the previous frame (frame to
frame), started both from no motion and from the last motion (the start that
brings more points onto the previous depth wins); then against the current
*keyframe*, started from the frame-to-frame pose, and that pose is kept when
both agree. The frame becomes the new keyframe once it has moved more than
``keyframe_translation_m`` or turned more than ``keyframe_rotation_deg`` from
it, or when the keyframe registration fails or disagrees (the frame-to-frame
pose is kept). Registering against a keyframe rather than the previous frame
keeps drift from adding up at every frame.

The map frame is fixed by the floor plane of the first frame: RANSAC finds the
largest roughly horizontal plane (normal within 45 degrees of the camera's
up, -y of the optical frame), the map z axis is its normal (up), the origin
the camera's foot on the plane and x the camera's viewing direction along it.
The occupancy grid (5 cm cells, ROS conventions) marks free the cells where
keyframe depth points lie on the plane (within ``floor_tolerance_m``) and
occupied those where points stand between ``obstacle_min_m`` and
``obstacle_max_m`` above it; the rest stays unknown. On a tabletop scene the
largest horizontal plane may be the table: the grid is then that of the
tabletop.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rliac_data.camera import Camera
from rliac_data.geometry import invert, make_transform
from rliac_data.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid


@dataclass(frozen=True)
class OdometryParams:
    """Parameters of :class:`PoseEstimator`.

    Attributes:
        depth_max_m: depth beyond this is ignored by odometry (m).
        depth_diff_max_m: largest depth difference of a correspondence (m).
        keyframe_translation_m: distance from the keyframe that makes a new one (m).
        keyframe_rotation_deg: rotation from the keyframe that makes a new one (deg).
        floor_tolerance_m: points this close to the floor plane are floor (m).
        obstacle_min_m, obstacle_max_m: height band of obstacle points (m).
        grid_resolution_m: occupancy cell edge (m).
        grid_stride_px: one pixel in ``stride`` x ``stride`` of the odometry
            image feeds the grid.
        odometry_width_px: wider images are scaled down to this width (px)
            for odometry and the grid (area for colour, nearest for depth);
            0 = full resolution, the default: on 640x480 frames the 320-px
            downscale doubled the error per step (``benchmarks/pose_estimation.py``).
        min_obstacle_hits: points needed to mark a cell occupied.
        max_step_m, max_step_deg: largest motion a registration may find (m, deg).
        min_inlier_ratio: share of points a registration must bring onto the
            target's depth (within ``depth_diff_max_m``).
    """

    depth_max_m: float = 4.5
    depth_diff_max_m: float = 0.07
    keyframe_translation_m: float = 0.3
    keyframe_rotation_deg: float = 15.0
    floor_tolerance_m: float = 0.05
    obstacle_min_m: float = 0.1
    obstacle_max_m: float = 2.0
    grid_resolution_m: float = 0.05
    grid_stride_px: int = 2
    odometry_width_px: int = 0
    min_obstacle_hits: int = 2
    max_step_m: float = 0.5
    max_step_deg: float = 30.0
    min_inlier_ratio: float = 0.5


_TIE_RATIO = 0.01
"""Inlier ratios closer than this are a tie between two registration starts."""


@dataclass
class _Keyframe:
    rgbd: Any
    pose_map_camera: np.ndarray
    depth_mm: np.ndarray


def _close(a: np.ndarray, b: np.ndarray, *, metres: float = 0.05, degrees: float = 3.0) -> bool:
    """Whether two poses agree within ``metres`` and ``degrees``."""
    d = invert(a) @ b
    cos = np.clip((np.trace(d[:3, :3]) - 1.0) / 2.0, -1.0, 1.0)
    return bool(np.linalg.norm(d[:3, 3]) <= metres and np.degrees(np.arccos(cos)) <= degrees)


@dataclass
class PoseEstimator:
    """Estimates the pose of each frame of one sequence, in order.

    Args:
        camera: intrinsics of the (registered) depth and colour images (px).
        params: odometry and grid parameters.
        map_offset_m: (x, y) added to every map position (m), so that several
            sequences can share one map side by side.

    Attributes:
        keyframes_: indices of the frames that became keyframes.
        lost_: indices of frames that no registration succeeded for (their pose
            is the previous frame's).
        floor_found_: whether the first frame showed a floor plane.
    """

    camera: Camera
    params: OdometryParams = field(default_factory=OdometryParams)
    map_offset_m: tuple[float, float] = (0.0, 0.0)
    keyframes_: list[int] = field(default_factory=list, init=False)
    lost_: list[int] = field(default_factory=list, init=False)
    floor_found_: bool = field(default=False, init=False)

    def __post_init__(self) -> None:
        import open3d as o3d

        limit = self.params.odometry_width_px or self.camera.width
        width = min(self.camera.width, limit)
        height = max(1, round(self.camera.height * width / self.camera.width))
        self._cam = self.camera if width == self.camera.width else self.camera.scaled(width, height)
        c = self._cam
        self._o3d = o3d
        self._intrinsic = o3d.camera.PinholeCameraIntrinsic(
            c.width, c.height, c.fx, c.fy, c.cx, c.cy
        )
        self._option = o3d.pipelines.odometry.OdometryOption(
            depth_diff_max=self.params.depth_diff_max_m, depth_max=self.params.depth_max_m
        )
        self._jacobian = o3d.pipelines.odometry.RGBDOdometryJacobianFromHybridTerm()
        self._keyframe: _Keyframe | None = None
        self._previous: _Keyframe | None = None
        self._velocity = np.eye(4)  # T_prev_cur of the last step
        self._count = 0
        self._free_cells: list[np.ndarray] = []
        self._obstacle_cells: list[np.ndarray] = []

    def update(self, rgb: np.ndarray, depth_mm: np.ndarray) -> np.ndarray:
        """Pose of the next frame: 4x4 camera optical frame in map (m).

        Args:
            rgb: HxWx3 uint8 colour image (RGB order).
            depth_mm: HxW uint16 registered depth (mm), 0 = no reading.
        """
        index = self._count
        self._count += 1
        if self._cam is not self.camera:
            import cv2

            size = self._cam.size
            rgb = cv2.resize(rgb, size, interpolation=cv2.INTER_AREA)
            depth_mm = cv2.resize(depth_mm, size, interpolation=cv2.INTER_NEAREST)
        current = _Keyframe(self._rgbd(rgb, depth_mm), np.eye(4), depth_mm)
        if self._keyframe is None or self._previous is None:
            current.pose_map_camera = self._initial_pose(depth_mm)
            self._set_keyframe(index, current)
            self._previous = current
            return current.pose_map_camera.copy()
        prev, key = self._previous, self._keyframe
        # Frame to frame from no motion; from the last motion too when that fails or
        # disagrees with the last motion (the start that brings more points onto the
        # previous depth wins, no motion on a tie). open3d keeps much of a start's
        # rotation error: starting from the last result alone fed each step's error into
        # the next one (19 deg a step after 39 frames of the benchmark), while no motion
        # alone misses steps of 40 cm.
        t_prev_cur = self._register_from(current, prev, np.eye(4), self._velocity)
        if t_prev_cur is None:
            self.lost_.append(index)
            current.pose_map_camera = prev.pose_map_camera.copy()
            self._velocity = np.eye(4)
            self._set_keyframe(index, current)
            self._previous = current
            return current.pose_map_camera.copy()
        frame_to_frame = prev.pose_map_camera @ t_prev_cur
        pose = frame_to_frame
        if key is not prev:
            t_key_cur = self._register(current, key, invert(key.pose_map_camera) @ frame_to_frame)
            if t_key_cur is not None and _close(key.pose_map_camera @ t_key_cur, frame_to_frame):
                pose = key.pose_map_camera @ t_key_cur
        current.pose_map_camera = pose
        # A new keyframe when the keyframe registration failed or disagreed, or when
        # the frame is far from the keyframe (not at every frame after a new keyframe:
        # that made every frame a keyframe and the check never ran).
        rejected = key is not prev and pose is frame_to_frame
        if rejected or self._far_from(invert(key.pose_map_camera) @ pose):
            self._set_keyframe(index, current)
        self._velocity = invert(prev.pose_map_camera) @ pose
        self._previous = current
        return pose.copy()

    def grid(self, *, stamp_ns: int = 0, margin_m: float = 0.5) -> OccupancyGrid:
        """Occupancy grid of every keyframe's depth points so far (map frame)."""
        return grid_from_cells(
            self._free_cells,
            self._obstacle_cells,
            resolution_m=self.params.grid_resolution_m,
            min_obstacle_hits=self.params.min_obstacle_hits,
            margin_m=margin_m,
            stamp_ns=stamp_ns,
        )

    def extent_x_m(self) -> tuple[float, float] | None:
        """(min, max) map x of the grid points seen so far (m), None before any."""
        cells = [c for c in self._free_cells + self._obstacle_cells if len(c)]
        if not cells:
            return None
        cols = np.concatenate(cells)[:, 1]
        res = self.params.grid_resolution_m
        return float(cols.min()) * res, float(cols.max() + 1) * res

    # -- internals ---------------------------------------------------------

    def _rgbd(self, rgb: np.ndarray, depth_mm: np.ndarray) -> Any:
        o3d = self._o3d
        color = o3d.geometry.Image(np.ascontiguousarray(rgb, dtype=np.uint8))
        depth = o3d.geometry.Image(np.ascontiguousarray(depth_mm, dtype=np.uint16))
        return o3d.geometry.RGBDImage.create_from_color_and_depth(
            color,
            depth,
            depth_scale=1000.0,
            depth_trunc=self.params.depth_max_m,
            convert_rgb_to_intensity=True,
        )

    def _register_from(
        self, source: _Keyframe, target: _Keyframe, init: np.ndarray, fallback: np.ndarray
    ) -> np.ndarray | None:
        """T_target_source started at ``init``, and at ``fallback`` when that fails or disagrees.

        The result from ``init`` stands when it passes the checks of
        :meth:`_scored` and agrees with ``fallback`` (5 cm / 3 deg); otherwise
        the registration started at ``fallback`` runs too and wins when its
        inlier ratio is higher by more than ``_TIE_RATIO``. None when both fail.
        """
        first = self._scored(source, target, init)
        if (first is not None and _close(first[0], fallback)) or np.allclose(init, fallback):
            return None if first is None else first[0]
        second = self._scored(source, target, fallback)
        if second is not None and (first is None or second[1] > first[1] + _TIE_RATIO):
            return second[0]
        return None if first is None else first[0]

    def _register(
        self, source: _Keyframe, target: _Keyframe, init: np.ndarray
    ) -> np.ndarray | None:
        """T_target_source from open3d RGB-D odometry, or None when it fails the checks."""
        found = self._scored(source, target, init)
        return None if found is None else found[0]

    def _scored(
        self, source: _Keyframe, target: _Keyframe, init: np.ndarray
    ) -> tuple[np.ndarray, float] | None:
        """(T_target_source, inlier ratio) from open3d RGB-D odometry started at ``init``.

        None when the registration fails: when open3d reports failure, when it
        moves more than ``max_step_m`` / ``max_step_deg``, or when fewer than
        ``min_inlier_ratio`` of the source's depth points land within
        ``depth_diff_max_m`` of the target's depth.
        """
        ok, trans, _info = self._o3d.pipelines.odometry.compute_rgbd_odometry(
            source.rgbd, target.rgbd, self._intrinsic, init, self._jacobian, self._option
        )
        t = np.asarray(trans, dtype=np.float64)
        if not ok or not np.all(np.isfinite(t)):
            return None
        p = self.params
        if not _close(np.eye(4), t, metres=p.max_step_m, degrees=p.max_step_deg):
            return None
        ratio = self._inlier_ratio(source.depth_mm, target.depth_mm, t)
        if ratio < p.min_inlier_ratio:
            return None
        return t, ratio

    def _inlier_ratio(self, source_mm: np.ndarray, target_mm: np.ndarray, t: np.ndarray) -> float:
        """Share of source points (every 2nd pixel) that ``t`` puts on the target's depth."""
        points = self._points(source_mm, stride=2)
        if not len(points):
            return 0.0
        moved = points @ t[:3, :3].T + t[:3, 3]
        z = moved[:, 2]
        front = z > 0.1
        uv = self._cam.project(moved[front])
        u, v = np.rint(uv[:, 0]).astype(np.int64), np.rint(uv[:, 1]).astype(np.int64)
        inside = (u >= 0) & (u < self._cam.width) & (v >= 0) & (v < self._cam.height)
        if not inside.any():
            return 0.0
        target = target_mm[v[inside], u[inside]].astype(np.float64) * 1e-3
        seen = target > 0
        close = np.abs(target[seen] - z[front][inside][seen]) <= self.params.depth_diff_max_m
        return float(close.sum()) / max(int(seen.sum()), 1)

    def _far_from(self, t_key_cur: np.ndarray) -> bool:
        moved = float(np.linalg.norm(t_key_cur[:3, 3]))
        cos = np.clip((np.trace(t_key_cur[:3, :3]) - 1.0) / 2.0, -1.0, 1.0)
        turned = float(np.degrees(np.arccos(cos)))
        return (
            moved > self.params.keyframe_translation_m or turned > self.params.keyframe_rotation_deg
        )

    def _set_keyframe(self, index: int, frame: _Keyframe) -> None:
        self._keyframe = frame
        self.keyframes_.append(index)
        self._add_to_grid(frame.depth_mm, frame.pose_map_camera)

    def _initial_pose(self, depth_mm: np.ndarray) -> np.ndarray:
        """T_map_camera of the first frame, map aligned with its floor plane."""
        points = self._points(depth_mm, stride=2)
        plane = find_floor_plane(points) if len(points) >= 100 else None
        if plane is None:
            # No floor seen: map z = camera up (-y optical), origin at the camera.
            rotation = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
            pose = make_transform(rotation, np.zeros(3))
        else:
            self.floor_found_ = True
            pose = floor_aligned_pose(plane)
        pose[0, 3] += self.map_offset_m[0]
        pose[1, 3] += self.map_offset_m[1]
        return pose

    def _points(self, depth_mm: np.ndarray, *, stride: int) -> np.ndarray:
        """Nx3 valid points (m, optical frame) of every ``stride``-th pixel."""
        sub = depth_mm[::stride, ::stride].astype(np.float64) * 1e-3
        cam = self._cam
        u = np.arange(0, cam.width, stride, dtype=np.float64)
        v = np.arange(0, cam.height, stride, dtype=np.float64)
        valid = (sub > 0) & (sub <= self.params.depth_max_m)
        vv, uu = np.nonzero(valid)
        z = sub[vv, uu]
        x = (u[uu] - cam.cx) / cam.fx * z
        y = (v[vv] - cam.cy) / cam.fy * z
        return np.stack([x, y, z], axis=1)

    def _add_to_grid(self, depth_mm: np.ndarray, pose: np.ndarray) -> None:
        points = self._points(depth_mm, stride=self.params.grid_stride_px)
        if not len(points):
            return
        in_map = points @ pose[:3, :3].T + pose[:3, 3]
        height = in_map[:, 2]
        res = self.params.grid_resolution_m
        cells = np.floor(in_map[:, [1, 0]] / res).astype(np.int64)  # (row, col)
        floor = np.abs(height) <= self.params.floor_tolerance_m
        obstacle = (height >= self.params.obstacle_min_m) & (height <= self.params.obstacle_max_m)
        self._free_cells.append(np.unique(cells[floor], axis=0))
        self._obstacle_cells.append(cells[obstacle])


def find_floor_plane(
    points: np.ndarray, *, distance_m: float = 0.03, tries: int = 3, seed: int = 0
) -> np.ndarray | None:
    """The largest roughly horizontal plane (a, b, c, d) of Nx3 optical-frame points.

    The normal (a, b, c) is unit length and points towards the camera (d > 0);
    "horizontal" means the normal is within 45 degrees of -y (camera up).
    Returns None when none of the ``tries`` largest planes is horizontal.
    """
    import open3d as o3d

    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    o3d.utility.random.seed(seed)
    for _ in range(tries):
        if len(cloud.points) < 100:
            return None
        model, inliers = cloud.segment_plane(distance_m, 3, 200)
        plane = np.asarray(model, dtype=np.float64)
        plane /= np.linalg.norm(plane[:3])
        if plane[3] < 0:
            plane = -plane
        if -plane[1] > np.cos(np.radians(45.0)) and len(inliers) >= 0.1 * len(points):
            return plane
        cloud = cloud.select_by_index(inliers, invert=True)
    return None


def floor_aligned_pose(plane: np.ndarray) -> np.ndarray:
    """T_map_camera for a camera seeing floor ``plane`` (a, b, c, d) in its optical frame.

    Map z = plane normal (up), origin = the camera's foot on the plane, map x =
    the optical axis projected on the plane.
    """
    up = plane[:3] / np.linalg.norm(plane[:3])
    forward = np.array([0.0, 0.0, 1.0]) - up * up[2]
    if np.linalg.norm(forward) < 1e-6:  # looking straight down: use image up
        forward = np.array([0.0, -1.0, 0.0]) - up * (-up[1])
    forward /= np.linalg.norm(forward)
    left = np.cross(up, forward)
    r_camera_map = np.stack([forward, left, up], axis=1)  # map axes in camera coords
    foot_camera = -plane[3] * up  # closest plane point to the camera
    t_camera_map = make_transform(r_camera_map, foot_camera)
    return invert(t_camera_map)


def grid_from_cells(
    free_cells: list[np.ndarray],
    obstacle_cells: list[np.ndarray],
    *,
    resolution_m: float,
    min_obstacle_hits: int = 2,
    margin_m: float = 0.5,
    stamp_ns: int = 0,
) -> OccupancyGrid:
    """Occupancy grid from (row, col) cells indexed from the map origin.

    Cells hit by at least ``min_obstacle_hits`` obstacle points are occupied,
    other cells with floor points are free, the rest unknown; the grid covers
    every cell plus ``margin_m`` on each side.
    """
    free = np.concatenate(free_cells) if free_cells else np.zeros((0, 2), np.int64)
    obstacle = np.concatenate(obstacle_cells) if obstacle_cells else np.zeros((0, 2), np.int64)
    both = np.concatenate([free, obstacle])
    if not len(both):
        return OccupancyGrid(np.full((1, 1), UNKNOWN, np.int8), resolution_m, stamp_ns=stamp_ns)
    margin = round(margin_m / resolution_m)
    low = both.min(axis=0) - margin
    high = both.max(axis=0) + margin + 1
    data = np.full(tuple(high - low), UNKNOWN, dtype=np.int8)
    free_rc = free - low
    data[free_rc[:, 0], free_rc[:, 1]] = FREE
    if len(obstacle):
        cells, hits = np.unique(obstacle - low, axis=0, return_counts=True)
        occupied = cells[hits >= min_obstacle_hits]
        data[occupied[:, 0], occupied[:, 1]] = OCCUPIED
    return OccupancyGrid(
        data,
        resolution_m,
        origin_x_m=float(low[1]) * resolution_m,
        origin_y_m=float(low[0]) * resolution_m,
        stamp_ns=stamp_ns,
    )


def merge_grids(grids: list[OccupancyGrid], *, stamp_ns: int = 0) -> OccupancyGrid:
    """One grid covering ``grids`` (same resolution, unrotated): occupied wins over free."""
    res = grids[0].resolution_m
    lows = [np.round([g.origin_y_m / res, g.origin_x_m / res]).astype(np.int64) for g in grids]
    low = np.min(lows, axis=0)
    high = np.max([lo + g.data.shape for lo, g in zip(lows, grids, strict=True)], axis=0)
    data = np.full(tuple(high - low), UNKNOWN, dtype=np.int8)
    for lo, g in zip(lows, grids, strict=True):
        r, c = lo - low
        view = data[r : r + g.height, c : c + g.width]
        known = g.data != UNKNOWN
        view[known] = np.maximum(view[known], g.data[known])
    return OccupancyGrid(
        data,
        res,
        origin_x_m=float(low[1]) * res,
        origin_y_m=float(low[0]) * res,
        stamp_ns=stamp_ns,
    )


def translation_drift(estimated: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """(median translation error (m), path length (m)) of Nx4x4 camera poses.

    Both trajectories are expressed relative to their first pose, so the error
    measures drift only, not the choice of map frame.
    """
    est = np.einsum("ij,njk->nik", invert(estimated[0]), estimated)
    ref = np.einsum("ij,njk->nik", invert(truth[0]), truth)
    errors = np.linalg.norm(est[:, :3, 3] - ref[:, :3, 3], axis=1)
    path = float(np.linalg.norm(np.diff(truth[:, :3, 3], axis=0), axis=1).sum())
    return float(np.median(errors)), path


def open3d_chain(
    frames: list[tuple[np.ndarray, np.ndarray]], camera: Camera, *, depth_max_m: float = 4.5
) -> np.ndarray:
    """Open3D's own hybrid RGB-D odometry chained frame to frame from no motion (Nx4x4).

    The baseline :class:`PoseEstimator` is measured against (tests and
    ``benchmarks/pose_estimation.py``): each frame registered to the previous
    one at full resolution, correspondences within 7 cm, no keyframe. Poses
    are camera to first camera (optical frame); a failed registration keeps
    the previous pose.

    Args:
        frames: (rgb HxWx3 uint8, depth HxW uint16 mm) of each frame, in order.
        camera: their intrinsics (px).
        depth_max_m: depth used up to this distance (m).
    """
    import open3d

    o3d: Any = open3d  # its stubs take no numpy arrays for Image

    intrinsic = o3d.camera.PinholeCameraIntrinsic(
        camera.width, camera.height, camera.fx, camera.fy, camera.cx, camera.cy
    )
    option = o3d.pipelines.odometry.OdometryOption(depth_diff_max=0.07, depth_max=depth_max_m)
    jacobian = o3d.pipelines.odometry.RGBDOdometryJacobianFromHybridTerm()

    def rgbd(rgb: np.ndarray, depth_mm: np.ndarray) -> Any:
        return o3d.geometry.RGBDImage.create_from_color_and_depth(
            o3d.geometry.Image(np.ascontiguousarray(rgb, dtype=np.uint8)),
            o3d.geometry.Image(np.ascontiguousarray(depth_mm, dtype=np.uint16)),
            depth_scale=1000.0,
            depth_trunc=depth_max_m,
            convert_rgb_to_intensity=True,
        )

    poses, previous = [np.eye(4)], rgbd(*frames[0])
    for rgb, depth_mm in frames[1:]:
        current = rgbd(rgb, depth_mm)
        ok, t_prev_cur, _ = o3d.pipelines.odometry.compute_rgbd_odometry(
            current, previous, intrinsic, np.eye(4), jacobian, option
        )
        # the result maps the current frame's points into the previous frame: T_prev_cur
        poses.append(poses[-1] @ (np.asarray(t_prev_cur) if ok else np.eye(4)))
        previous = current
    return np.stack(poses)


__all__ = [
    "OdometryParams",
    "PoseEstimator",
    "find_floor_plane",
    "floor_aligned_pose",
    "grid_from_cells",
    "merge_grids",
    "open3d_chain",
    "translation_drift",
]
