"""Walls: large planes perpendicular to the major plane (camera frame, metres)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rliac_data.segmentation.cloud import euclidean_clusters, voxelize
from rliac_data.segmentation.params import SegmentationParams
from rliac_data.segmentation.plane import Plane, fit_plane, ransac_plane


@dataclass(frozen=True)
class Wall:
    """A wall: a vertical plane and the extent of its inliers within it.

    Attributes:
        plane: the wall plane, exactly perpendicular to the major plane.
        along: unit horizontal direction in the wall (camera frame).
        up: unit normal of the major plane (the wall's vertical direction).
        extent_m: (along_min, along_max, up_min, up_max) of the inliers, the
            coordinates being ``p . along`` and ``p . up`` (m).
    """

    plane: Plane
    along: tuple[float, float, float]
    up: tuple[float, float, float]
    extent_m: tuple[float, float, float, float]

    @property
    def diagonal_m(self) -> float:
        """Diagonal of the inliers' extent in the wall plane (m)."""
        a0, a1, u0, u1 = self.extent_m
        return math.hypot(a1 - a0, u1 - u0)

    def contains(self, points: np.ndarray, distance_m: float) -> np.ndarray:
        """Which Nx3 points lie within ``distance_m`` of the wall, inside its extent."""
        inside = np.abs(self.plane.heights(points)) < distance_m
        idx = np.flatnonzero(inside)
        near = points[idx]
        a = near @ np.asarray(self.along, dtype=points.dtype)
        u = near @ np.asarray(self.up, dtype=points.dtype)
        a0, a1, u0, u1 = self.extent_m
        m = distance_m
        inside[idx] = (a >= a0 - m) & (a <= a1 + m) & (u >= u0 - m) & (u <= u1 + m)
        return inside


def _as_wall(inliers: np.ndarray, up: np.ndarray, tolerance_rad: float) -> Wall | None:
    """The wall through ``inliers`` if their plane is perpendicular to ``up``."""
    fitted = fit_plane(inliers)
    if fitted is None:
        return None
    normal = fitted.normal_array
    if abs(float(normal @ up)) > math.sin(tolerance_rad):
        return None
    # Make the wall exactly vertical: drop the normal's component along up.
    normal = normal - (normal @ up) * up
    normal /= np.linalg.norm(normal)
    centre = inliers.mean(axis=0)
    plane = Plane.from_coefficients(normal[0], normal[1], normal[2], -float(normal @ centre))
    along = np.cross(up, plane.normal_array)
    a = inliers @ along
    u = inliers @ up
    extent = (float(a.min()), float(a.max()), float(u.min()), float(u.max()))
    return Wall(
        plane,
        (float(along[0]), float(along[1]), float(along[2])),
        (float(up[0]), float(up[1]), float(up[2])),
        extent,
    )


def _largest_piece(
    points: np.ndarray,
    link_m: float,
    along: np.ndarray | None = None,
    along_link_m: float | None = None,
) -> np.ndarray:
    """The largest spatially connected part of a plane's inliers.

    RANSAC inliers of an infinite plane join things that only happen to be
    coplanar (a chair back and a far strip of wall); a wall is one piece.
    Gaps along the unit horizontal direction ``along`` of the wall may be up
    to ``along_link_m`` (a doorway: the wall goes on beyond the door).
    """
    if points.shape[0] == 0:
        return points
    linked = np.asarray(points, dtype=np.float64)
    if along is not None and along_link_m is not None and along_link_m > link_m:
        # shrink the along coordinate so that a gap of along_link_m becomes link_m
        a = linked @ along
        linked = linked + np.outer(a * (link_m / along_link_m - 1.0), along)
    # cluster cells of half the link: a few neighbours each instead of dozens
    cells = voxelize(linked, link_m / 2)
    labels = euclidean_clusters(cells.centroids, link_m)[cells.inverse]
    return points[labels == np.argmax(np.bincount(labels))]


def find_walls(sample: np.ndarray, major: Plane, params: SegmentationParams) -> tuple[Wall, ...]:
    """Walls among Mx3 voxel centroids (m, camera frame) that are off the major plane.

    The largest RANSAC planes are tried in turn; one is a wall when its
    least-squares normal is within ``wall_angle_tolerance_rad`` of
    perpendicular to the major plane and the largest connected piece of its
    inliers (links up to ``wall_link_distance_m``, and up to
    ``wall_link_along_m`` along the wall's horizontal direction: doorways)
    spans a diagonal of at
    least ``wall_min_diagonal_m``. Each tried plane's inliers leave the search.
    """
    p = params
    up = major.normal_array
    walls: list[Wall] = []
    remaining = np.asarray(sample, dtype=np.float64)
    for attempt in range(p.max_wall_attempts):
        if len(walls) >= p.max_walls or remaining.shape[0] < 3:
            break
        found = ransac_plane(
            remaining, p.wall_threshold_m, p.ransac_iterations, p.seed + 101 + attempt
        )
        if found is None:
            break
        plane, idx = found
        along = np.cross(up, plane.normal_array)
        norm = float(np.linalg.norm(along))
        inliers = _largest_piece(
            remaining[idx],
            p.wall_link_distance_m,
            along / norm if norm > 1e-6 else None,
            p.wall_link_along_m,
        )
        wall = _as_wall(inliers, up, p.wall_angle_tolerance_rad)
        if wall is not None:
            # The RANSAC plane through three samples may cross the wall at a
            # slant and hold only a band of it; the wall's extent is measured
            # on the inliers of the vertical plane itself (refit once).
            near = np.flatnonzero(np.abs(wall.plane.heights(remaining)) < p.wall_threshold_m)
            refit = _as_wall(
                _largest_piece(
                    remaining[near],
                    p.wall_link_distance_m,
                    np.asarray(wall.along),
                    p.wall_link_along_m,
                ),
                up,
                p.wall_angle_tolerance_rad,
            )
            if refit is not None and refit.diagonal_m > wall.diagonal_m:
                wall, idx = refit, np.union1d(idx, near)
        if wall is not None and wall.diagonal_m >= p.wall_min_diagonal_m:
            walls.append(wall)
        remaining = np.delete(remaining, idx, axis=0)
    return tuple(walls)


__all__ = ["Wall", "find_walls"]
