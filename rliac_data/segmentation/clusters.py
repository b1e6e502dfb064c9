"""Object candidates: the Euclidean clusters of the points above the major plane, filtered.

Clustering (``cloud.euclidean_clusters``) runs on voxel centroids; every pixel
then takes the cluster of its voxel, so candidates and their boxes are exact
to the pixel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rliac_data.frame import Box
from rliac_data.segmentation.params import SegmentationParams
from rliac_data.segmentation.plane import Plane
from rliac_data.segmentation.walls import Wall

#: Label of a kept candidate (its box label in SegBoxes).
LABEL_OBJECT = "object"
#: Names of the filters, in the order they are applied; a rejected
#: candidate's box is labelled with the first filter that rejected it.
REJECT_BORDER = "border"
REJECT_TOO_SMALL = "too_small"
REJECT_TOO_LARGE = "too_large"
REJECT_TOO_CLOSE = "too_close_to_plane"
REJECT_TOO_FAR = "too_far_from_plane"
REJECT_NEAR_WALL = "near_wall"
FILTERS = (
    REJECT_BORDER,
    REJECT_TOO_SMALL,
    REJECT_TOO_LARGE,
    REJECT_TOO_CLOSE,
    REJECT_TOO_FAR,
    REJECT_NEAR_WALL,
)


@dataclass(frozen=True)
class Candidate:
    """One object candidate (a cluster), kept or rejected.

    Attributes:
        box: pixel bounding box of the cluster's pixels; label ``object`` when
            kept, else the name of the rejecting filter; score 1 kept, 0 rejected.
        centroid_camera_m: mean of the cluster's voxel centroids (m, camera frame).
        size_m: diagonal of the cluster's axis-aligned 3-D bounding box (m,
            camera frame), the object size the filters use.
        extent_m: side lengths of that box along x, y, z (m).
        height_range_m: lowest and highest point above the major plane (m).
        pixels: number of pixels of the cluster.
        kept: whether the candidate passed every filter (its pixels are salient).
        rejected_by: name of the first filter that rejected it, or None.
    """

    box: Box
    centroid_camera_m: tuple[float, float, float]
    size_m: float
    extent_m: tuple[float, float, float]
    height_range_m: tuple[float, float]
    pixels: int
    kept: bool
    rejected_by: str | None


def _first_rejection(
    *,
    box: tuple[int, int, int, int],
    size_m: float,
    height_range: tuple[float, float],
    in_other_band: bool,
    at_far_limit: bool,
    centroid: np.ndarray,
    walls: tuple[Wall, ...],
    image_size: tuple[int, int],
    params: SegmentationParams,
) -> str | None:
    p = params
    x0, y0, x1, y1 = box
    width, height = image_size
    b = p.border_px
    if x0 < b or y0 < b or x1 > width - b or y1 > height - b:
        return REJECT_BORDER
    if at_far_limit:
        return REJECT_BORDER
    if size_m < p.object_min_size_m:
        return REJECT_TOO_SMALL
    if size_m > p.object_max_size_m:
        return REJECT_TOO_LARGE
    if height_range[1] < p.plane_threshold_m or in_other_band:
        return REJECT_TOO_CLOSE
    if height_range[0] > p.object_max_plane_distance_m:
        return REJECT_TOO_FAR
    c = centroid[None, :]
    if any(abs(float(w.plane.heights(c)[0])) < p.wall_distance_m for w in walls):
        return REJECT_NEAR_WALL
    return None


def candidates_from_clusters(
    *,
    pixels: np.ndarray,
    points: np.ndarray,
    heights: np.ndarray,
    point_cluster: np.ndarray,
    voxel_centroids: np.ndarray,
    voxel_cluster: np.ndarray,
    walls: tuple[Wall, ...],
    image_size: tuple[int, int],
    params: SegmentationParams,
    far_limit: np.ndarray | None = None,
    other_planes: tuple[Plane, ...] = (),
) -> tuple[tuple[Candidate, ...], np.ndarray]:
    """Candidates of the clusters, and for each point its candidate index (-1 = none).

    Args:
        pixels: N flat pixel indices of the points of the clusters.
        points: Nx3 points (m, camera frame).
        heights: N heights above the major plane (m).
        point_cluster: N cluster label (>= 0) of each point.
        voxel_centroids: Vx3 voxel centroids (m).
        voxel_cluster: V cluster label of each voxel, -1 for voxels of no cluster.
        walls: the walls of the frame.
        image_size: (width, height) in px.
        params: the segmentation parameters.
        far_limit: N bool, points at the far limit of the range (see
            ``Segmenter``); a candidate holding one is cut by the far end of the
            field of view (``border``). None: the points within
            ``border_range_m`` of ``max_range_m``.
        other_planes: the frame's other support planes (``support_planes =
            "all"``): a candidate that lies within the inlier band of one of
            them is a piece of that surface beyond its hull (the part of a
            second table top too small to be a support), ``too_close_to_plane``.
    """
    n_clusters = int(voxel_cluster.max()) + 1 if voxel_cluster.shape[0] else 0
    point_candidate = np.full(pixels.shape[0], -1, dtype=np.int64)
    if n_clusters == 0 or pixels.shape[0] == 0:
        return (), point_candidate
    in_cluster = voxel_cluster >= 0
    labels = voxel_cluster[in_cluster]
    voxels_per_cluster = np.bincount(labels, minlength=n_clusters)
    centroid_sums = np.stack(
        [np.bincount(labels, voxel_centroids[in_cluster, i], n_clusters) for i in range(3)], axis=1
    )
    cluster_of_point = point_cluster
    order = np.argsort(cluster_of_point, kind="stable")
    sorted_cluster = cluster_of_point[order]
    starts = np.flatnonzero(np.r_[True, sorted_cluster[1:] != sorted_cluster[:-1]])
    present = sorted_cluster[starts]
    width = image_size[0]
    rows, cols = np.divmod(pixels[order], width)
    pts = points[order]
    hs = heights[order]
    if far_limit is None:
        far_limit = points[:, 2] >= np.float32(params.max_range_m - params.border_range_m)
    far = far_limit[order]

    def reduce(values: np.ndarray, ufunc: np.ufunc) -> np.ndarray:
        return ufunc.reduceat(values, starts)

    row_min, row_max = reduce(rows, np.minimum), reduce(rows, np.maximum)
    col_min, col_max = reduce(cols, np.minimum), reduce(cols, np.maximum)
    # column by column: reduceat over axis 0 of an Nx3 array is several times slower
    p_min = np.stack([reduce(np.ascontiguousarray(pts[:, i]), np.minimum) for i in range(3)], 1)
    p_max = np.stack([reduce(np.ascontiguousarray(pts[:, i]), np.maximum) for i in range(3)], 1)
    h_min, h_max = reduce(hs, np.minimum), reduce(hs, np.maximum)
    at_far = reduce(far, np.logical_or)
    in_band = np.zeros(starts.shape[0], dtype=bool)
    band = np.float32(params.plane_threshold_m)
    for other in other_planes:
        h_other = other.heights(pts)
        in_band |= (reduce(h_other, np.minimum) > -band) & (reduce(h_other, np.maximum) < band)
    n_pixels = np.diff(np.r_[starts, sorted_cluster.shape[0]])

    candidates: list[Candidate] = []
    cluster_to_candidate = np.full(n_clusters, -1, dtype=np.int64)
    for i, cluster in enumerate(present):
        if voxels_per_cluster[cluster] < params.min_cluster_voxels:
            continue
        extent = (p_max[i] - p_min[i]).astype(np.float64)
        size = float(math.sqrt(float(extent @ extent)))
        centroid = centroid_sums[cluster] / voxels_per_cluster[cluster]
        box_px = (int(col_min[i]), int(row_min[i]), int(col_max[i]) + 1, int(row_max[i]) + 1)
        height_range = (float(h_min[i]), float(h_max[i]))
        rejected = _first_rejection(
            box=box_px,
            size_m=size,
            height_range=height_range,
            in_other_band=bool(in_band[i]),
            at_far_limit=bool(at_far[i]),
            centroid=centroid,
            walls=walls,
            image_size=image_size,
            params=params,
        )
        kept = rejected is None
        box = Box(
            float(box_px[0]),
            float(box_px[1]),
            float(box_px[2]),
            float(box_px[3]),
            label=LABEL_OBJECT if kept else str(rejected),
            score=1.0 if kept else 0.0,
        )
        cluster_to_candidate[cluster] = len(candidates)
        candidates.append(
            Candidate(
                box=box,
                centroid_camera_m=(float(centroid[0]), float(centroid[1]), float(centroid[2])),
                size_m=size,
                extent_m=(float(extent[0]), float(extent[1]), float(extent[2])),
                height_range_m=height_range,
                pixels=int(n_pixels[i]),
                kept=kept,
                rejected_by=rejected,
            )
        )
    point_candidate = cluster_to_candidate[cluster_of_point]
    return tuple(candidates), point_candidate


__all__ = [
    "FILTERS",
    "LABEL_OBJECT",
    "REJECT_BORDER",
    "REJECT_NEAR_WALL",
    "REJECT_TOO_CLOSE",
    "REJECT_TOO_FAR",
    "REJECT_TOO_LARGE",
    "REJECT_TOO_SMALL",
    "Candidate",
    "candidates_from_clusters",
]
