"""Depth-based object segmentation of one frame or a sequence (PAPER.md section 1).

Depth -> point cloud (camera optical frame, m) -> voxel grid -> RANSAC major
plane (tracked over the sequence) -> walls perpendicular to it -> Euclidean
clusters of the points above the plane -> filters -> per-pixel mask and
SegBoxes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rliac_data.camera import Camera
from rliac_data.frame import Box
from rliac_data.segmentation.cloud import (
    Backprojector,
    PixelCloud,
    depth_step_coefficient,
    depth_to_metres,
    euclidean_clusters,
    link_space,
    voxelize,
)
from rliac_data.segmentation.clusters import Candidate, candidates_from_clusters
from rliac_data.segmentation.mask import border_band, compose_mask
from rliac_data.segmentation.params import SegmentationParams
from rliac_data.segmentation.plane import Plane, PlaneTracker
from rliac_data.segmentation.supports import find_supports
from rliac_data.segmentation.walls import Wall, find_walls

#: Warning of a frame without any usable depth (fixed text, so it can be counted).
WARN_NO_DEPTH = "no valid depth within range"


@dataclass(frozen=True, eq=False)
class SegmentationResult:
    """The segmentation of one frame.

    Attributes:
        mask: HxW uint8: 255 salient, 0 not salient, 125 undetermined, 75 unavailable.
        candidates: every object candidate, kept or rejected, with its box.
        plane_camera: major plane (a, b, c, d), ``a x + b y + c z + d = 0`` in
            the camera optical frame (m), unit normal towards the camera; None
            when no plane was found.
        walls: the walls found.
        warnings: what went wrong with this frame (fixed texts, countable).
        support_planes_camera: the planes objects were clustered above, highest
            (nearest the camera) first, as ``plane_camera``: the major plane
            alone unless ``support_planes = "all"``.
    """

    mask: np.ndarray
    candidates: tuple[Candidate, ...]
    plane_camera: tuple[float, float, float, float] | None
    walls: tuple[Wall, ...] = ()
    warnings: tuple[str, ...] = ()
    support_planes_camera: tuple[tuple[float, float, float, float], ...] = ()

    @property
    def boxes(self) -> tuple[Box, ...]:
        """The SegBoxes: one box per candidate, labelled ``object`` or the rejecting filter."""
        return tuple(c.box for c in self.candidates)

    @property
    def kept(self) -> tuple[Candidate, ...]:
        """The candidates accepted as objects."""
        return tuple(c for c in self.candidates if c.kept)


def up_from_pose(pose_map_camera: np.ndarray) -> np.ndarray:
    """The map's up axis (+z) in the camera optical frame, from a 4x4 camera pose."""
    rotation = np.asarray(pose_map_camera, dtype=np.float64)[:3, :3]
    return rotation.T @ np.array([0.0, 0.0, 1.0])


class Segmenter:
    """Segments the frames of one sequence in order, tracking the major plane.

    Args:
        camera: intrinsics of the (registered) depth image.
        params: parameters; default the ``floor`` profile.

    Example:
        >>> seg = Segmenter(Camera.kinect(), SegmentationParams.profile("floor"))
        >>> result = seg(depth_mm)            # doctest: +SKIP
        >>> result.mask, result.candidates    # doctest: +SKIP
    """

    def __init__(self, camera: Camera, params: SegmentationParams | None = None) -> None:
        self.camera = camera
        self.params = params if params is not None else SegmentationParams.profile("floor")
        self._rays = Backprojector(camera)
        self._tracker = PlaneTracker(self.params)
        self._band = border_band(camera.height, camera.width, self.params.border_px)
        self._min_plane_points = self.params.plane_points_for(camera.width * camera.height)
        stride = self.params.sample_stride_px
        if stride == 0:
            focal = min(camera.fx, camera.fy)
            stride = math.floor(self.params.voxel_leaf_m * focal / self.params.max_range_m)
        self._stride = max(1, stride)
        # about 1/80 of the width (8 px at 640): normals over ~3 cm at 2 m
        self._baseline_px = max(1, round(camera.width / 80))
        # surface normals on a grid of at least every 4th pixel at 640 px
        self._grid_stride = max(self._stride, round(camera.width / 160))

    @property
    def plane_(self) -> Plane | None:
        """The tracked major plane (camera frame), or None."""
        return self._tracker.plane_

    def reset(self) -> None:
        """Forget the tracked plane, e.g. at the start of another sequence."""
        self._tracker.reset()

    def resume(self, plane: Plane | None) -> None:
        """Track ``plane`` (camera frame) from the next frame on; None = detect afresh."""
        self._tracker.plane_ = plane

    def __call__(
        self, depth_mm: np.ndarray, *, up_camera: np.ndarray | None = None
    ) -> SegmentationResult:
        """Segment one frame.

        Args:
            depth_mm: HxW depth (mm); uint16 with 0 = no reading, or float where
                NaN / infinite / negative values are no reading.
            up_camera: expected up direction in the camera frame for this frame
                (e.g. :func:`up_from_pose`); default ``params.up_camera``.
        """
        p = self.params
        depth_m, warnings = depth_to_metres(depth_mm, self.camera)
        valid = (depth_m > 0) & (depth_m <= np.float32(p.max_range_m))
        if not bool(valid.any()):
            warnings.append(WARN_NO_DEPTH)
            return self._empty(valid, warnings)
        cloud = self._rays.cloud(depth_m, valid)
        sample = voxelize(self._rays.cloud(depth_m, valid, self._stride).points, p.voxel_leaf_m)
        ransac_points = self._ransac_subset(sample.centroids)
        up = np.asarray(p.up_camera if up_camera is None else up_camera, dtype=np.float64)
        surface = (
            *self._rays.surface_normals(depth_m, valid, self._grid_stride, self._baseline_px),
            self._grid_stride**2,
        )
        plane, plane_warnings = self._tracker.update(
            ransac_points, cloud.points, self._min_plane_points, up, surface
        )
        warnings += plane_warnings
        if plane is None:
            return self._empty(valid, warnings)

        threshold = np.float32(p.plane_threshold_m)
        if p.support_planes == "all":
            supports = find_supports(plane, surface, self._min_plane_points, p)
            planes = supports.planes
            support, heights = supports.assign(cloud.points, p)
            on_plane = (support >= 0) & (np.abs(heights) < threshold)
        else:
            # the paper: everything not below the one major plane's band stands on it
            planes = (plane,)
            heights = plane.heights(cloud.points)
            support = np.where(heights > -threshold, 0, -1)
            on_plane = np.abs(heights) < threshold
        off_plane = np.abs(plane.heights(ransac_points)) >= p.plane_threshold_m
        walls = find_walls(ransac_points[off_plane], plane, p)
        on_wall = np.zeros(len(cloud), dtype=bool)
        for wall in walls:
            on_wall |= wall.contains(cloud.points, p.wall_threshold_m)

        far_limit = self._far_limit(depth_m, valid).reshape(-1)[cloud.pixels]
        step_k = depth_step_coefficient(depth_mm, valid)
        candidates: list[Candidate] = []
        salient: list[np.ndarray] = []
        for k, support_plane in enumerate(planes):
            others = planes[:k] + planes[k + 1 :]
            found, pixels = self._candidates(
                cloud,
                (support == k) & ~on_wall,
                heights,
                support_plane,
                others,
                walls,
                far_limit,
                step_k,
            )
            candidates += found
            salient.append(pixels)
        mask = compose_mask(
            valid, self._band, cloud.pixels[on_plane | on_wall], np.concatenate(salient)
        )
        return SegmentationResult(
            mask=mask,
            candidates=tuple(candidates),
            plane_camera=plane.coefficients,
            walls=walls,
            warnings=tuple(warnings),
            support_planes_camera=tuple(q.coefficients for q in planes),
        )

    def _candidates(
        self,
        cloud: PixelCloud,
        zone: np.ndarray,
        heights: np.ndarray,
        plane: Plane,
        other_planes: tuple[Plane, ...],
        walls: tuple[Wall, ...],
        far_limit: np.ndarray,
        step_k: float,
    ) -> tuple[tuple[Candidate, ...], np.ndarray]:
        """The candidates standing on ``plane`` and the flat pixel indices of the kept ones.

        ``zone`` holds the points standing on ``plane`` (not below its band, not
        on a wall), ``heights`` every point's height above its support.
        """
        p = self.params
        # Voxels of the zone; seeds are the voxels whose centroid rises above
        # object_min_plane_distance_m, so that per-pixel noise of the plane
        # never seeds a candidate while the base of an object (its voxels
        # mixing plane and object pixels) still joins it.
        voxels = voxelize(cloud.points[zone], p.voxel_leaf_m)
        seed = plane.heights(voxels.centroids) > p.object_min_plane_distance_m
        voxel_cluster = np.full(len(voxels), -1, dtype=np.int64)
        linked = link_space(
            voxels.centroids[seed],
            min(self.camera.fx, self.camera.fy),
            step_k,
            p.cluster_distance_m,
        )
        voxel_cluster[seed] = euclidean_clusters(linked, p.cluster_distance_m)
        point_cluster = voxel_cluster[voxels.inverse]
        member = point_cluster >= 0
        zone_idx = np.flatnonzero(zone)[member]
        candidates, point_candidate = candidates_from_clusters(
            pixels=cloud.pixels[zone_idx],
            points=cloud.points[zone_idx],
            heights=heights[zone_idx],
            point_cluster=point_cluster[member],
            voxel_centroids=voxels.centroids,
            voxel_cluster=voxel_cluster,
            walls=walls,
            image_size=self.camera.size,
            params=p,
            far_limit=far_limit[zone_idx],
            other_planes=other_planes,
        )
        # One False past the end: points of no candidate (index -1) are not salient.
        kept = np.array([c.kept for c in candidates] + [False], dtype=bool)
        return candidates, cloud.pixels[zone_idx][kept[point_candidate]]

    def _far_limit(self, depth_m: np.ndarray, valid: np.ndarray) -> np.ndarray:
        """HxW bool: valid pixels at the far limit of the range, where a surface is cut by it.

        A pixel is at the far limit when its depth is within ``border_range_m``
        of ``max_range_m``, or when one of its 8 neighbours reads beyond
        ``max_range_m`` and less than ``cluster_distance_m`` deeper than it (the
        surface goes on past the range). The first test alone depends on the
        sensor's depth steps (a Kinect's are 2.6 cm apart at 3 m).
        """
        import cv2

        p = self.params
        far = valid & (depth_m >= np.float32(p.max_range_m - p.border_range_m))
        beyond = depth_m > np.float32(p.max_range_m)
        if bool(beyond.any()):
            deeper = np.where(beyond, depth_m, np.float32(np.inf)).astype(np.float32)
            nearest = cv2.erode(deeper, np.ones((3, 3), np.uint8))
            far |= valid & (nearest - depth_m < np.float32(p.cluster_distance_m))
        return far

    def _ransac_subset(self, centroids: np.ndarray) -> np.ndarray:
        """At most ``ransac_max_points`` voxel centroids, a seeded uniform subset."""
        n, cap = centroids.shape[0], self.params.ransac_max_points
        if n <= cap:
            return centroids
        rng = np.random.default_rng(self.params.seed)
        return centroids[np.sort(rng.choice(n, size=cap, replace=False))]

    def _empty(self, valid: np.ndarray, warnings: list[str]) -> SegmentationResult:
        empty = np.zeros(0, dtype=np.int64)
        mask = compose_mask(valid, self._band, empty, empty)
        return SegmentationResult(mask, (), None, (), tuple(warnings), ())


def segment(
    depth_mm: np.ndarray,
    camera: Camera,
    params: SegmentationParams | None = None,
    *,
    up_camera: np.ndarray | None = None,
) -> SegmentationResult:
    """Segment one frame on its own (no plane tracking); see :class:`Segmenter`."""
    return Segmenter(camera, params)(depth_mm, up_camera=up_camera)


__all__ = ["WARN_NO_DEPTH", "SegmentationResult", "Segmenter", "segment", "up_from_pose"]
