"""Depth images as point clouds in the camera optical frame, and voxel grids.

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


def depth_to_metres(depth_mm: np.ndarray, camera: Camera) -> tuple[np.ndarray, list[str]]:
    """Depth in metres (float32, 0 = no reading) and warnings about bad values.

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
        metres = depth.astype(np.float32) * np.float32(1e-3)
        if depth.dtype.kind == "i" and bool((depth < 0).any()):
            warnings.append(WARN_NEGATIVE)
            metres[depth < 0] = 0.0
        return metres, warnings
    if depth.dtype.kind != "f":
        msg = f"Expected depth as unsigned integer or float mm, but got dtype {depth.dtype}"
        raise SegmentationError(msg)
    metres = depth.astype(np.float32) * np.float32(1e-3)
    finite = np.isfinite(metres)
    if not bool(finite.all()):
        warnings.append(WARN_NONFINITE)
        metres[~finite] = 0.0
    negative = metres < 0
    if bool(negative.any()):
        warnings.append(WARN_NEGATIVE)
        metres[negative] = 0.0
    return metres, warnings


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
    cells = np.floor(points / np.float32(leaf_m)).astype(np.int64)
    cells -= cells.min(axis=0)
    dims = cells.max(axis=0) + 1
    keys = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]
    codes, uniques = pd.factorize(keys)
    inverse = np.asarray(codes, dtype=np.int64)
    n = len(uniques)
    counts = np.bincount(inverse, minlength=n)
    sums = np.stack(
        [np.bincount(inverse, weights=points[:, i], minlength=n) for i in range(3)], axis=1
    )
    return VoxelGrid(sums / counts[:, None], counts, inverse)


__all__ = [
    "WARN_NEGATIVE",
    "WARN_NONFINITE",
    "Backprojector",
    "PixelCloud",
    "VoxelGrid",
    "depth_to_metres",
    "voxelize",
]
