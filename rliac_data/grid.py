"""Occupancy grids with ROS conventions (nav_msgs/OccupancyGrid).

Cells are row-major starting at the grid origin: ``data[row, col]`` covers
map coordinates ``origin + ((col + 0.5) * resolution, (row + 0.5) * resolution)``
(metres, map frame, grid not rotated). Values: -1 unknown, 0 free, 100
occupied (intermediate values are occupancy probabilities in percent).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rliac_data.errors import DatasetError

UNKNOWN = -1
FREE = 0
OCCUPIED = 100


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """A 2-D occupancy grid in the map frame.

    Attributes:
        data: HxW int8 (-1 unknown, 0 free, 100 occupied), row 0 at origin y.
        resolution_m: cell edge (m).
        origin_x_m, origin_y_m: map coordinates of the corner of cell (0, 0) (m).
        stamp_ns: time of the grid (ns), 0 when static.
        frame_id: tf frame of the grid, ``map``.
    """

    data: np.ndarray
    resolution_m: float
    origin_x_m: float = 0.0
    origin_y_m: float = 0.0
    stamp_ns: int = 0
    frame_id: str = "map"

    def __post_init__(self) -> None:
        if self.data.ndim != 2 or self.data.dtype != np.int8:
            msg = f"Expected an HxW int8 grid, but got {self.data.dtype} of shape {self.data.shape}"
            raise DatasetError(msg)
        if self.resolution_m <= 0:
            msg = f"Expected a positive resolution, but got {self.resolution_m} m"
            raise DatasetError(msg)

    @property
    def height(self) -> int:
        """Rows (cells)."""
        return int(self.data.shape[0])

    @property
    def width(self) -> int:
        """Columns (cells)."""
        return int(self.data.shape[1])

    def world_to_cell(self, xy_m: np.ndarray) -> np.ndarray:
        """Nx2 (row, col) integer cells of Nx2 map points (m); may fall outside."""
        xy = np.atleast_2d(np.asarray(xy_m, dtype=np.float64))
        col = np.floor((xy[:, 0] - self.origin_x_m) / self.resolution_m).astype(np.int64)
        row = np.floor((xy[:, 1] - self.origin_y_m) / self.resolution_m).astype(np.int64)
        return np.stack([row, col], axis=1)

    def cell_to_world(self, rc: np.ndarray) -> np.ndarray:
        """Nx2 map points (m) at the centres of Nx2 (row, col) cells."""
        rc = np.atleast_2d(np.asarray(rc, dtype=np.float64))
        x = self.origin_x_m + (rc[:, 1] + 0.5) * self.resolution_m
        y = self.origin_y_m + (rc[:, 0] + 0.5) * self.resolution_m
        return np.stack([x, y], axis=1)

    def contains(self, rc: np.ndarray) -> np.ndarray:
        """Boolean mask of the Nx2 (row, col) cells that lie inside the grid."""
        rc = np.atleast_2d(rc)
        return (
            (rc[:, 0] >= 0) & (rc[:, 0] < self.height) & (rc[:, 1] >= 0) & (rc[:, 1] < self.width)
        )


__all__ = ["FREE", "OCCUPIED", "UNKNOWN", "OccupancyGrid"]
