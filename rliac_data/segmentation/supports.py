"""Support planes: every major horizontal surface objects stand on (``support_planes = "all"``).

The paper clusters the objects above one major plane (the floor of a robot
recording, the table top of an RGB-D scene). Generated rooms put objects on
the floor around the table as well; with ``support_planes = "all"`` the
segmenter finds every horizontal surface parallel to the major plane that is
large enough to be a support and clusters the objects above each of them.

A support is finite: a table top is the union of the convex hulls of the
connected pieces of its flat inliers, in the plane's own 2-D coordinates
(two tables of one height are one plane, two hulls), so that the stool beside
the table stands on the floor, not on the table's infinite plane.
The lowest support (the floor) is unbounded, as the paper's one plane is.
Each point belongs to the highest support it stands above within the
support's hull (``Supports.assign``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rliac_data.segmentation.cloud import euclidean_clusters, voxelize
from rliac_data.segmentation.params import SegmentationParams
from rliac_data.segmentation.plane import Plane, refine_plane

#: A support's hull grows by this (m): surface normals within a few cm of a
#: table's edge mix in its side face (neighbours 8 px away on smoothed depth,
#: 4-6 cm at 2 m), so the flat inliers stop short of the edge, and objects
#: overhang it. Only points above the support's band are concerned: a stool
#: beside the table, lower than its top, still stands on the floor.
HULL_MARGIN_M = 0.1


@dataclass(frozen=True, eq=False)
class Support:
    """One support plane and, unless it is the lowest, the hulls of its surface.

    Attributes:
        plane: the plane (camera frame, normal towards the camera).
        basis: 2x3 unit vectors spanning the plane (its 2-D coordinates).
        hulls: per connected piece of the surface, the Ex3 half-planes
            ``a u + b v + c <= 0`` of its convex hull in those coordinates
            (scipy's ``ConvexHull.equations``); None = unbounded.
    """

    plane: Plane
    basis: np.ndarray
    hulls: tuple[np.ndarray, ...] | None

    def inside(self, points: np.ndarray, margin_m: float) -> np.ndarray:
        """Which Nx3 points lie over a hull (grown by ``margin_m``); all when unbounded."""
        if self.hulls is None:
            return np.ones(points.shape[0], dtype=bool)
        uv = points.astype(np.float64) @ self.basis.T
        inside = np.zeros(points.shape[0], dtype=bool)
        for hull in self.hulls:
            inside |= (uv @ hull[:, :2].T + hull[:, 2] <= margin_m).all(axis=1)
        return inside


@dataclass(frozen=True, eq=False)
class Supports:
    """The support planes of a frame, highest (nearest the camera) first."""

    supports: tuple[Support, ...]

    @property
    def planes(self) -> tuple[Plane, ...]:
        """The planes, highest first."""
        return tuple(s.plane for s in self.supports)

    def assign(
        self, points: np.ndarray, params: SegmentationParams
    ) -> tuple[np.ndarray, np.ndarray]:
        """Each point's support (index, -1 below them all) and its height above it (m).

        A point stands on the highest support whose band it is not below
        (height > ``-plane_threshold_m``) and whose hull (grown by
        ``HULL_MARGIN_M``) it lies over.
        """
        threshold = np.float32(params.plane_threshold_m)
        heights = np.stack([s.plane.heights(points) for s in self.supports])
        above = heights > -threshold
        for k, s in enumerate(self.supports):
            if s.hulls is not None:
                candidates = np.flatnonzero(above[k])
                above[k, candidates] = s.inside(points[candidates], HULL_MARGIN_M)
        support = np.argmax(above, axis=0)
        support[~above.any(axis=0)] = -1
        height = np.take_along_axis(heights, np.maximum(support, 0)[None, :], axis=0)[0]
        return support, height


def _basis(normal: np.ndarray) -> np.ndarray:
    """Two unit vectors perpendicular to ``normal`` and to each other."""
    helper = np.eye(3)[int(np.argmin(np.abs(normal)))]
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(normal, u)])


def _hulls(
    plane: Plane, flat: np.ndarray, basis: np.ndarray, params: SegmentationParams
) -> tuple[tuple[np.ndarray, ...], float]:
    """Hulls of the connected pieces of ``plane``'s flat inliers, and the largest's diagonal.

    Pieces are linked by gaps up to ``wall_link_distance_m`` (the objects on a
    table split its visible top); a piece too thin for a hull (a strip seen
    edge-on) has none.
    """
    from scipy.spatial import ConvexHull, QhullError

    inliers = flat[np.abs(plane.heights(flat)) < params.plane_threshold_m]
    if inliers.shape[0] < 3:
        return (), 0.0
    link = params.wall_link_distance_m
    # cluster cells of half the link: a few neighbours each instead of dozens
    cells = voxelize(np.asarray(inliers, dtype=np.float64), link / 2)
    labels = euclidean_clusters(cells.centroids, link)[cells.inverse]
    uv = inliers.astype(np.float64) @ basis.T
    hulls: list[np.ndarray] = []
    diagonal = 0.0
    for piece in range(int(labels.max()) + 1):
        coords = uv[labels == piece]
        if coords.shape[0] < 3:
            continue
        try:
            hulls.append(ConvexHull(coords).equations)
        except QhullError:  # collinear
            continue
        diagonal = max(diagonal, float(np.hypot(*np.ptp(coords, axis=0))))
    return tuple(hulls), diagonal


def find_supports(
    major: Plane,
    surface: tuple[np.ndarray, np.ndarray, int],
    min_points: int,
    params: SegmentationParams,
) -> Supports:
    """The support planes of a frame: ``major`` and the horizontal surfaces parallel to it.

    Surfaces are found as peaks of the histogram of heights (relative to
    ``major``) of the grid points whose surface normal is parallel to it, as
    ``major_plane = "highest"`` finds the table top. A surface is a support
    when it refits parallel to ``major`` within ``parallel_tolerance_rad``, has
    ``min_points`` inlier pixels and a connected piece of them spans a
    diagonal above ``object_max_size_m``: nothing that large is an object, so
    the top of a box, a chair seat or a desk (salient objects themselves)
    never becomes a support on its own. Every support but the lowest is
    bounded by the hulls of its pieces.

    Args:
        major: the frame's major plane (tracked).
        surface: (grid points, unit normals, pixels each point stands for).
        min_points: inlier pixels a plane needs (``min_plane_points`` scaled).
        params: the parameters.
    """
    p = params
    grid_points, normals, weight = surface
    flat = grid_points[
        np.abs(normals @ major.normal_array.astype(np.float32)) >= p.plane_cos_threshold
    ]
    planes = [major]
    if flat.shape[0] * weight >= min_points:
        heights = major.heights(flat)
        width = 2 * p.plane_threshold_m
        # below the camera (a ceiling is not a support) and off the major plane's band
        keep = (np.abs(heights) > width) & (heights < major.offset_m - width)
        levels = heights[keep]
        if levels.shape[0] * weight >= min_points:
            bins = max(1, math.ceil(float(np.ptp(levels)) / width))
            counts, edges = np.histogram(levels, bins=bins)
            parallel = math.cos(p.parallel_tolerance_rad)
            for k in np.flatnonzero(counts * weight >= min_points / 2)[::-1]:
                level = 0.5 * (edges[k] + edges[k + 1])
                plane = refine_plane(
                    Plane(major.normal, major.offset_m - float(level)), flat, p.plane_threshold_m
                )
                support = np.count_nonzero(np.abs(plane.heights(flat)) < p.plane_threshold_m)
                if (
                    support * weight >= min_points
                    and plane.cos_to(major.normal_array) >= parallel
                    and all(abs(plane.offset_m - q.offset_m) > width for q in planes)
                ):
                    planes.append(plane)
    planes.sort(key=lambda q: q.offset_m)
    lowest = max(range(len(planes)), key=lambda i: planes[i].offset_m)
    supports: list[Support] = []
    for i, plane in enumerate(planes):
        basis = _basis(plane.normal_array)
        if i == lowest:
            supports.append(Support(plane, basis, None))
            continue
        hulls, diagonal = _hulls(plane, flat, basis, p)
        if plane is not major and diagonal <= p.object_max_size_m:
            continue
        # the major plane with no flat piece in view has no hull: it holds nothing
        supports.append(Support(plane, basis, hulls))
    return Supports(tuple(supports))


__all__ = ["Support", "Supports", "find_supports"]
