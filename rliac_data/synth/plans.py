"""Floor plans: axis-aligned rooms and corridors joined by doorways.

Coordinates are map-frame metres, snapped to the 5 cm grid so that the
occupancy grid and the rendered walls agree exactly. Walls are the 10 cm
band around the free space (rooms, corridors, doorways); they are rendered
as the boxes of a rectangle decomposition of that band.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rliac_data.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid

RESOLUTION_M = 0.05
WALL_CELLS = 2
_MARGIN_CELLS = 6


def snap(value: float) -> float:
    """``value`` (m) rounded to the 5 cm grid."""
    return round(value / RESOLUTION_M) * RESOLUTION_M


@dataclass(frozen=True)
class Rect:
    """Axis-aligned rectangle [x0, x1] x [y0, y1] (m, map frame)."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def center(self) -> tuple[float, float]:
        """Centre (m)."""
        return (self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2

    @property
    def width(self) -> float:
        """Extent along x (m)."""
        return self.x1 - self.x0

    @property
    def depth(self) -> float:
        """Extent along y (m)."""
        return self.y1 - self.y0

    def inset(self, margin: float) -> Rect:
        """The rectangle shrunk by ``margin`` (m) on every side."""
        return Rect(self.x0 + margin, self.y0 + margin, self.x1 - margin, self.y1 - margin)

    def contains(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Which Nx2 points (m) lie inside, ``margin`` (m) away from the edges."""
        xy = np.atleast_2d(xy)
        return (
            (xy[:, 0] >= self.x0 + margin)
            & (xy[:, 0] <= self.x1 - margin)
            & (xy[:, 1] >= self.y0 + margin)
            & (xy[:, 1] <= self.y1 - margin)
        )


@dataclass(frozen=True)
class Room:
    """A room or corridor of the plan.

    Attributes:
        name: unique name (also the sequence name for recorded rooms).
        area: area label (lab, office, corridor, hall, or the room name).
        rect: free floor (m).
        kind: "corridor", "robot" (visited by the robot) or "table" (hand-held scene).
    """

    name: str
    area: str
    rect: Rect
    kind: str


@dataclass(frozen=True)
class Door:
    """A doorway from ``room`` into the corridor ``corridor`` (m)."""

    room: int
    corridor: int
    rect: Rect
    inside_xy: tuple[float, float]
    outside_xy: tuple[float, float]


@dataclass
class FloorPlan:
    """Rooms, doorways and their rasters at 5 cm."""

    rooms: list[Room]
    doors: list[Door] = field(default_factory=list)
    height_m: float = 2.6

    def add_door(self, room: int, corridor: int, center: float, width: float = 1.0) -> Door:
        """Open a doorway of ``width`` (m) centred at ``center`` on the shared wall.

        ``center`` is the coordinate along the wall (x for a wall along x).
        The room and the corridor must face each other across one wall.
        """
        r, c = self.rooms[room].rect, self.rooms[corridor].rect
        lo, hi = snap(center - width / 2), snap(center + width / 2)
        mid = (lo + hi) / 2
        if abs(r.y0 - c.y1) < 0.3:  # room north of corridor
            rect, inside, outside = Rect(lo, c.y1, hi, r.y0), (mid, r.y0 + 0.6), (mid, c.y1 - 0.6)
        elif abs(c.y0 - r.y1) < 0.3:  # room south of corridor
            rect, inside, outside = Rect(lo, r.y1, hi, c.y0), (mid, r.y1 - 0.6), (mid, c.y0 + 0.6)
        elif abs(r.x0 - c.x1) < 0.3:  # room east of corridor
            rect, inside, outside = Rect(c.x1, lo, r.x0, hi), (r.x0 + 0.6, mid), (c.x1 - 0.6, mid)
        elif abs(c.x0 - r.x1) < 0.3:  # room west of corridor
            rect, inside, outside = Rect(r.x1, lo, c.x0, hi), (r.x1 - 0.6, mid), (c.x0 + 0.6, mid)
        else:
            msg = f"Rooms {self.rooms[room].name} and {self.rooms[corridor].name} share no wall"
            raise ValueError(msg)
        door = Door(room, corridor, rect, inside, outside)
        self.doors.append(door)
        self.__dict__.pop("_raster", None)
        self.__dict__.pop("_nearest", None)
        return door

    # -- rasters -------------------------------------------------------------

    @property
    def bounds(self) -> Rect:
        """Bounding rectangle of the free space plus walls and a margin (m)."""
        m = (WALL_CELLS + _MARGIN_CELLS) * RESOLUTION_M
        xs0 = min(r.rect.x0 for r in self.rooms) - m
        ys0 = min(r.rect.y0 for r in self.rooms) - m
        xs1 = max(r.rect.x1 for r in self.rooms) + m
        ys1 = max(r.rect.y1 for r in self.rooms) + m
        return Rect(snap(xs0), snap(ys0), snap(xs1), snap(ys1))

    def _cells(self, rect: Rect) -> tuple[slice, slice]:
        b = self.bounds
        c0 = round((rect.x0 - b.x0) / RESOLUTION_M)
        c1 = round((rect.x1 - b.x0) / RESOLUTION_M)
        r0 = round((rect.y0 - b.y0) / RESOLUTION_M)
        r1 = round((rect.y1 - b.y0) / RESOLUTION_M)
        return slice(r0, r1), slice(c0, c1)

    def rasters(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(free bool HxW, wall bool HxW, room index int32 HxW with -1 off the floor)."""
        cached = self.__dict__.get("_raster")
        if cached is not None:
            return cached  # type: ignore[no-any-return,unused-ignore]
        from scipy.ndimage import binary_dilation

        b = self.bounds
        h = round((b.y1 - b.y0) / RESOLUTION_M)
        w = round((b.x1 - b.x0) / RESOLUTION_M)
        room = np.full((h, w), -1, dtype=np.int32)
        for i, r in enumerate(self.rooms):
            room[self._cells(r.rect)] = i
        for d in self.doors:
            room[self._cells(d.rect)] = d.room
        free = room >= 0
        wall = binary_dilation(free, np.ones((2 * WALL_CELLS + 1,) * 2, bool)) & ~free
        self.__dict__["_raster"] = (free, wall, room)
        return free, wall, room

    def wall_rects(self) -> list[Rect]:
        """The wall band as a list of disjoint rectangles (m)."""
        _, wall, _ = self.rasters()
        b = self.bounds
        rects: list[Rect] = []
        active: dict[tuple[int, int], int] = {}
        for row in range(wall.shape[0] + 1):
            runs: set[tuple[int, int]] = set()
            if row < wall.shape[0]:
                line = np.concatenate([[False], wall[row], [False]]).astype(np.int8)
                edges = np.flatnonzero(np.diff(line))
                runs = {(int(edges[k]), int(edges[k + 1])) for k in range(0, len(edges), 2)}
            for run in list(active):
                if run not in runs:
                    r0 = active.pop(run)
                    rects.append(
                        Rect(
                            b.x0 + run[0] * RESOLUTION_M,
                            b.y0 + r0 * RESOLUTION_M,
                            b.x0 + run[1] * RESOLUTION_M,
                            b.y0 + row * RESOLUTION_M,
                        )
                    )
            for run in runs:
                active.setdefault(run, row)
        return rects

    def grid(self, obstacles: list[Rect] | None = None) -> OccupancyGrid:
        """Occupancy grid: walls and obstacle footprints occupied, floor free."""
        free, wall, _ = self.rasters()
        data = np.full(free.shape, UNKNOWN, dtype=np.int8)
        data[free] = FREE
        data[wall] = OCCUPIED
        for rect in obstacles or []:
            data[self._cells(rect)] = OCCUPIED
        b = self.bounds
        return OccupancyGrid(data=data, resolution_m=RESOLUTION_M, origin_x_m=b.x0, origin_y_m=b.y0)

    def is_wall(self, xy: np.ndarray) -> np.ndarray:
        """Whether Nx2 points (m) lie in the wall band (False off the plan's bounds)."""
        _, wall, _ = self.rasters()
        b = self.bounds
        xy = np.atleast_2d(xy)
        col = np.floor((xy[:, 0] - b.x0) / RESOLUTION_M).astype(int)
        row = np.floor((xy[:, 1] - b.y0) / RESOLUTION_M).astype(int)
        inside = (col >= 0) & (col < wall.shape[1]) & (row >= 0) & (row < wall.shape[0])
        out = np.zeros(xy.shape[0], dtype=bool)
        out[inside] = wall[row[inside], col[inside]]
        return out

    def wall_behind(self, rect: Rect, side: int, lo_m: float, hi_m: float) -> bool:
        """Whether side ``side`` of ``rect`` (0 west, 1 east, 2 south, 3 north) is wall
        from ``lo_m`` to ``hi_m`` along it, not an opening onto another room or corridor.

        Where two corridors meet, the side of one that opens onto the other has
        no wall: a socket or a poster placed there would hang in the air.
        """
        along = np.linspace(lo_m, hi_m, max(2, math.ceil((hi_m - lo_m) / RESOLUTION_M) + 1))
        out = RESOLUTION_M / 2  # the first raster cell beyond the inner face
        across = {0: rect.x0 - out, 1: rect.x1 + out, 2: rect.y0 - out, 3: rect.y1 + out}[side]
        fixed = np.full_like(along, across)
        xy = np.stack([fixed, along] if side < 2 else [along, fixed], axis=1)
        return bool(self.is_wall(xy).all())

    def room_at(self, xy: np.ndarray) -> np.ndarray:
        """Room index of Nx2 points (m); the nearest room for points off the floor."""
        from scipy.ndimage import distance_transform_edt

        free, _, room = self.rasters()
        nearest = self.__dict__.get("_nearest")
        if nearest is None:
            _, (ri, ci) = distance_transform_edt(~free, return_indices=True)
            nearest = room[ri, ci]
            self.__dict__["_nearest"] = nearest
        b = self.bounds
        xy = np.atleast_2d(xy)
        col = np.clip(((xy[:, 0] - b.x0) / RESOLUTION_M).astype(int), 0, free.shape[1] - 1)
        row = np.clip(((xy[:, 1] - b.y0) / RESOLUTION_M).astype(int), 0, free.shape[0] - 1)
        return np.asarray(nearest[row, col], dtype=np.int32)


__all__ = ["RESOLUTION_M", "Door", "FloorPlan", "Rect", "Room", "snap"]
