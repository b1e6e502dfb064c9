"""Depth images as point clouds in the camera optical frame, voxel grids and Euclidean clusters.

Points are float32 metres in the camera optical frame (x right, y down, z
forward); every point keeps the flat index of its pixel, so that results can
be written back to the image per pixel (not per voxel).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rliac_data.camera import Camera
from rliac_data.errors import SegmentationError

#: Warnings about the depth values themselves (fixed text, so they can be counted).
WARN_NONFINITE = "non-finite depth values ignored"
WARN_NEGATIVE = "negative depth values ignored"
_CELL_OFFSET = 1 << 20


def depth_to_metres(depth_mm: np.ndarray, camera: Camera) -> tuple[np.ndarray, list[str]]:
    """Depth in metres (float32, 0 = no reading) and warnings about bad values.

    Each value is the float32 nearest to ``mm / 1000``, so a reading of exactly
    the range limit (3000 mm) compares equal to it (3.0 m).

    Args:
        depth_mm: HxW depth along the optical axis (mm): uint16 (0 = no reading)
            or float, where NaN, infinite and negative values count as no reading.
        camera: the intrinsics; its size must match the image.

    Raises:
        SegmentationError: the array is not a 2-D numeric image of the camera's size.
    """
    depth = np.asarray(depth_mm)
    if depth.ndim != 2:
        msg = f"Expected a 2-D depth image (HxW, mm), but got shape {depth.shape}"
        raise SegmentationError(msg)
    h, w = depth.shape
    if (w, h) != camera.size:
        msg = f"Expected depth of the camera's size {camera.width}x{camera.height}, but got {w}x{h}"
        raise SegmentationError(msg)
    warnings: list[str] = []
    if depth.dtype.kind in "ui":
        # Divide in float64, then round once to float32: 3000 mm is exactly 3.0 m
        # (float32(3000) * float32(1e-3) is 3.0000002, past a 3 m range).
        metres = (depth / 1000.0).astype(np.float32)
        if depth.dtype.kind == "i" and bool((depth < 0).any()):
            warnings.append(WARN_NEGATIVE)
            metres[depth < 0] = 0.0
        return metres, warnings
    if depth.dtype.kind != "f":
        msg = f"Expected depth as unsigned integer or float mm, but got dtype {depth.dtype}"
        raise SegmentationError(msg)
    finite = np.isfinite(depth)
    if not bool(finite.all()):
        warnings.append(WARN_NONFINITE)
    negative = finite & (depth < 0)
    if bool(negative.any()):
        warnings.append(WARN_NEGATIVE)
    # clip before the float32 cast: values past its range are far beyond any range anyway
    clean = np.where(finite & ~negative, np.minimum(depth, 1e9), 0.0)
    return (clean / 1000.0).astype(np.float32), warnings


def depth_step_coefficient(depth_mm: np.ndarray, valid: np.ndarray) -> float:
    """``k`` of the sensor's depth steps ``k z^2`` (1/m), read from the depth levels of a frame.

    A structured-light sensor quantises disparity, so its readings at depth z
    come in steps of ``k z^2`` (a Kinect 1: f = 580 px, B = 7.5 cm, 1/8 px,
    k = 1 / (580 * 0.075 * 8) = 0.0029 / m, 3.5 cm at 3.5 m). ``k`` is the
    median over the levels beyond 1 m of (gap to the next level) / z^2: ranges
    no surface covers are few and leave it alone. 0 for float depth or fewer
    than 10 levels beyond 1 m (no steps to measure).

    Args:
        depth_mm: HxW depth (mm), the segmenter's input.
        valid: HxW bool, the pixels within range.
    """
    depth = np.asarray(depth_mm)
    if depth.dtype.kind not in "ui":
        return 0.0
    readings = depth[valid]
    levels = np.flatnonzero(np.bincount(readings[readings >= 1000].astype(np.int64)))
    if levels.shape[0] < 11:
        return 0.0
    z = levels[:-1] / 1000.0
    return float(np.median(np.diff(levels) / 1000.0 / (z * z)))


def compress_depth_steps(z_m: np.ndarray, k: float, step_m: float) -> np.ndarray:
    """Depths (m) remapped so that no sensor step ``k z^2`` is longer than ``step_m``.

    Depths up to ``z0 = sqrt(step_m / k)`` (where a step reaches ``step_m``)
    are unchanged; beyond, ``z0 + (step_m / k) (1 / z0 - 1 / z)``: the depth
    derivative is ``step_m / (k z^2)``, one step becomes ``step_m``. A
    monotone map, so surfaces keep their order along each ray.
    """
    z = np.asarray(z_m, dtype=np.float64)
    if k <= 0:
        return z
    z0 = float(np.sqrt(step_m / k))
    scale = step_m / k
    return np.where(z <= z0, z, z0 + scale * (1.0 / z0 - 1.0 / np.maximum(z, z0)))


def link_space(points: np.ndarray, focal_px: float, step_k: float, distance_m: float) -> np.ndarray:
    """Nx3 points (m, camera frame) where neighbouring samples are at most ``distance_m / 2`` apart.

    Euclidean clustering links points closer than ``distance_m``; a surface
    falls apart into pieces where the samples the sensor gives are further
    apart than that: neighbouring pixels, ``z / focal_px`` apart across the
    ray (3 cm at 3.9 m for a 160 px wide image, 0.7 cm at 640 px), and
    neighbouring depth steps, ``step_k z^2`` along it (a Kinect's, 3.5 cm at
    3.5 m). Where either exceeds ``distance_m / 2``, x and y are scaled by
    ``(distance_m / 2) focal_px / z`` (half the distance a pixel) and depth by
    :func:`compress_depth_steps` (half the distance a step); elsewhere the
    points are unchanged.
    """
    half = distance_m / 2
    out = np.array(points, dtype=np.float64)
    z = np.maximum(out[:, 2], 1e-6)
    lateral = np.minimum(1.0, half * focal_px / z)
    out[:, 0] *= lateral
    out[:, 1] *= lateral
    out[:, 2] = compress_depth_steps(out[:, 2], step_k, half)
    return out


@dataclass(frozen=True, eq=False)
class PixelCloud:
    """The valid pixels of one depth image as points.

    Attributes:
        pixels: flat pixel indices (row * width + col) of the points.
        points: Nx3 float32 points in the camera optical frame (m).
    """

    pixels: np.ndarray
    points: np.ndarray

    def __len__(self) -> int:
        return int(self.pixels.shape[0])

    def subset(self, keep: np.ndarray) -> PixelCloud:
        """The points selected by a boolean mask or index array."""
        return PixelCloud(self.pixels[keep], self.points[keep])


class Backprojector:
    """Turns depth pixels into camera-frame points with the rays cached."""

    def __init__(self, camera: Camera) -> None:
        self.camera = camera
        self._ray_x = ((np.arange(camera.width) - camera.cx) / camera.fx).astype(np.float32)
        self._ray_y = ((np.arange(camera.height) - camera.cy) / camera.fy).astype(np.float32)

    def cloud(self, depth_m: np.ndarray, valid: np.ndarray, stride: int = 1) -> PixelCloud:
        """Points of the ``valid`` pixels of ``depth_m`` (m), every ``stride``-th row/col."""
        w = self.camera.width
        if stride == 1:
            points = np.empty((*depth_m.shape, 3), dtype=np.float32)
            points[..., 0] = depth_m * self._ray_x[None, :]
            points[..., 1] = depth_m * self._ray_y[:, None]
            points[..., 2] = depth_m
            return PixelCloud(np.flatnonzero(valid), points[valid])
        if stride > 1:
            sub = np.zeros_like(valid)
            sub[::stride, ::stride] = valid[::stride, ::stride]
            valid = sub
        pixels = np.flatnonzero(valid)
        z = depth_m.reshape(-1)[pixels]
        rows, cols = np.divmod(pixels, w)
        points = np.empty((pixels.shape[0], 3), dtype=np.float32)
        points[:, 0] = z * self._ray_x[cols]
        points[:, 1] = z * self._ray_y[rows]
        points[:, 2] = z
        return PixelCloud(pixels, points)

    def surface_normals(
        self, depth_m: np.ndarray, valid: np.ndarray, stride: int, baseline_px: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Points and unit surface normals on a grid of every ``stride``-th pixel.

        Normals are cross products of the vectors to the neighbours
        ``baseline_px`` away, on depth smoothed by a normalised box filter (5x5
        at 640 px; Kinect noise would otherwise tilt them); sign arbitrary.
        Positions are those of the measured depth. Grid pixels
        with an invalid neighbour or a depth jump are left out.

        Returns:
            (Mx3 points, Mx3 unit normals), float32, camera frame (m).
        """
        import cv2

        k = max(3, 2 * round(5 * depth_m.shape[1] / 1280) + 1)  # 5x5 at 640 px
        weight = cv2.blur(valid.astype(np.float32), (k, k))
        smooth = cv2.blur(np.where(valid, depth_m, 0).astype(np.float32), (k, k))
        smooth = np.where(valid & (weight > 0.5), smooth / np.maximum(weight, 1e-6), 0.0)
        h, w = depth_m.shape
        b = max(1, int(baseline_px))
        step = max(1, stride)
        if h <= 2 * b or w <= 2 * b:
            empty = np.zeros((0, 3), dtype=np.float32)
            return empty, empty
        ray_x = self._ray_x[None, :]
        ray_y = self._ray_y[:, None]

        def at(dr: int, dc: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            rs = slice(b + dr, h - b + dr, step)
            cs = slice(b + dc, w - b + dc, step)
            z = smooth[rs, cs]
            return z * ray_x[:, cs], z * ray_y[rs, :], z

        cz = at(0, 0)[2]
        right, left, down, up = at(0, b), at(0, -b), at(b, 0), at(-b, 0)
        dx = [r - le for r, le in zip(right, left, strict=True)]
        dy = [d - u for d, u in zip(down, up, strict=True)]
        nx = dx[1] * dy[2] - dx[2] * dy[1]
        ny = dx[2] * dy[0] - dx[0] * dy[2]
        nz = dx[0] * dy[1] - dx[1] * dy[0]
        length = np.sqrt(nx * nx + ny * ny + nz * nz)
        # no jump: neighbour vectors at most ~4x the spacing of a frontal surface
        limit = (8 * b / np.float32(self.camera.fx) * cz) ** 2
        centre_valid = valid[b : h - b : step, b : w - b : step]
        ok = centre_valid & (cz > 0) & (length > 0)
        ok &= dx[0] ** 2 + dx[1] ** 2 + dx[2] ** 2 < limit
        ok &= dy[0] ** 2 + dy[1] ** 2 + dy[2] ** 2 < limit
        for _, _, z in (right, left, down, up):
            ok &= z > 0
        inv = 1.0 / length[ok]
        # positions from the measured depth: smoothing bends them at edges
        raw = depth_m[b : h - b : step, b : w - b : step][ok]
        rs, cs = np.nonzero(ok)
        px = self._ray_x[b + cs * step] * raw
        py = self._ray_y[b + rs * step] * raw
        points = np.stack([px, py, raw], axis=1)
        normals = np.stack([nx[ok] * inv, ny[ok] * inv, nz[ok] * inv], axis=1)
        return points.astype(np.float32), normals.astype(np.float32)


@dataclass(frozen=True, eq=False)
class VoxelGrid:
    """Points grouped by cubic voxels.

    Attributes:
        centroids: Vx3 float64 mean of the points of each occupied voxel (m).
        counts: V points per voxel.
        inverse: for each input point, the index of its voxel.
    """

    centroids: np.ndarray
    counts: np.ndarray
    inverse: np.ndarray

    def __len__(self) -> int:
        return int(self.counts.shape[0])


def voxelize(points: np.ndarray, leaf_m: float) -> VoxelGrid:
    """Group Nx3 points (m) into voxels of side ``leaf_m``, keeping the point -> voxel map.

    Open3D's ``voxel_down_sample_and_trace`` returns the map as Python lists;
    a packed integer key per point, hashed by ``pandas.factorize`` (about five
    times faster than ``np.unique``), gives it as an array. Voxels are numbered
    in order of first appearance.
    """
    import pandas as pd

    if points.shape[0] == 0:
        return VoxelGrid(np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
    scale = np.float32(1.0 / leaf_m)
    keys = np.zeros(points.shape[0], dtype=np.int64)
    for axis in range(3):
        # 21 bits a cell index (offset to be non-negative): +-1e6 cells, km at any leaf.
        cell = np.floor(points[:, axis] * scale).astype(np.int64) + _CELL_OFFSET
        keys |= cell << (21 * (2 - axis))
    codes, uniques = pd.factorize(keys)
    inverse = np.asarray(codes, dtype=np.int64)
    n = len(uniques)
    counts = np.bincount(inverse, minlength=n)
    sums = np.stack(
        [np.bincount(inverse, weights=points[:, i], minlength=n) for i in range(3)], axis=1
    )
    return VoxelGrid(sums / counts[:, None], counts, inverse)


def euclidean_clusters(points: np.ndarray, distance_m: float) -> np.ndarray:
    """Cluster labels (0..K-1) of Nx3 points linked by chains of gaps <= ``distance_m``.

    This is DBSCAN with one point per core (Open3D's ``cluster_dbscan``), i.e.
    PCL's Euclidean cluster extraction; clusters are numbered in order of
    their first point.
    """
    import open3d as o3d

    if points.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, np.float64)))
    labels = np.asarray(cloud.cluster_dbscan(eps=distance_m, min_points=1), dtype=np.int64)
    # number clusters by their first point, so that the order never depends on threads
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    rank = np.empty(first.shape[0], dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(first.shape[0])
    return rank[inverse.reshape(-1)]


__all__ = [
    "WARN_NEGATIVE",
    "WARN_NONFINITE",
    "Backprojector",
    "PixelCloud",
    "VoxelGrid",
    "compress_depth_steps",
    "depth_step_coefficient",
    "depth_to_metres",
    "euclidean_clusters",
    "link_space",
    "voxelize",
]
