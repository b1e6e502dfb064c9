"""Region layouts: which frame lies in which region, and the navigation graph.

For the artificial buildings (PAPER.md section 9) every room sequence is cut
into 5-6 sub-sequences of equal length and every corridor into 5 m
segments; for the office, regions are the parts of a regular 5 m grid of
proto-regions that walls split apart (PAPER.md section 6). Each region has
at most one neighbour per direction (up = +y, down = -y, right = +x,
left = -x in the map), hence at most four.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

DIRECTIONS = ("up", "down", "left", "right")
OPPOSITE = {"up": "down", "down": "up", "left": "right", "right": "left"}


@dataclass(frozen=True, eq=False)
class RegionLayout:
    """Regions of a building and their connections.

    Attributes:
        frame_region: frame name -> region id.
        region_area: region id -> area name (corridor, lab, desk_1, ...).
        edges: (a, b, direction of b from a); every connection is listed in
            both directions, each region has at most one neighbour per direction.
        centroids_m: region id -> (x, y) centroid of its camera positions (m, map frame).
    """

    frame_region: dict[str, int]
    region_area: dict[int, str]
    edges: tuple[tuple[int, int, str], ...]
    centroids_m: dict[int, tuple[float, float]]

    @property
    def regions(self) -> tuple[int, ...]:
        """Region ids, sorted."""
        return tuple(sorted(self.region_area))

    def neighbours(self, region: int) -> dict[str, int]:
        """Direction -> neighbouring region of ``region``."""
        return {d: b for a, b, d in self.edges if a == region}

    def to_json(self) -> str:
        """JSON text (keys sorted, stable)."""
        return json.dumps(
            {
                "frame_region": self.frame_region,
                "region_area": {str(k): v for k, v in self.region_area.items()},
                "edges": [list(e) for e in self.edges],
                "centroids_m": {str(k): list(v) for k, v in self.centroids_m.items()},
            },
            sort_keys=True,
        )

    @classmethod
    def from_json(cls, text: str) -> RegionLayout:
        """Inverse of :meth:`to_json`."""
        raw = json.loads(text)
        return cls(
            frame_region={k: int(v) for k, v in raw["frame_region"].items()},
            region_area={int(k): str(v) for k, v in raw["region_area"].items()},
            edges=tuple((int(a), int(b), str(d)) for a, b, d in raw["edges"]),
            centroids_m={int(k): (float(v[0]), float(v[1])) for k, v in raw["centroids_m"].items()},
        )


def _axis_directions(delta: np.ndarray) -> tuple[str, str]:
    """(primary, secondary) direction of a displacement (dx, dy)."""
    horiz = "right" if delta[0] >= 0 else "left"
    vert = "up" if delta[1] >= 0 else "down"
    return (horiz, vert) if abs(delta[0]) >= abs(delta[1]) else (vert, horiz)


class EdgeSet:
    """Greedy assignment of directions so each region has one neighbour per direction."""

    def __init__(self, centroids: dict[int, tuple[float, float]]) -> None:
        self.centroids = centroids
        self.used: dict[int, dict[str, int]] = {r: {} for r in centroids}

    def free(self, a: int, direction: str) -> bool:
        """Whether ``a`` has no neighbour in ``direction`` yet."""
        return direction not in self.used[a]

    def connected(self, a: int, b: int) -> bool:
        """Whether a and b are already joined."""
        return b in self.used[a].values()

    def add(self, a: int, b: int, direction: str | None = None) -> bool:
        """Join a and b (direction of b from a, or from the centroids); False if impossible."""
        if a == b or self.connected(a, b):
            return False
        if direction is None:
            delta = np.subtract(self.centroids[b], self.centroids[a])
            options: Iterable[str] = _axis_directions(delta)
        else:
            options = (direction,)
        for d in options:
            if self.free(a, d) and self.free(b, OPPOSITE[d]):
                self.used[a][d] = b
                self.used[b][OPPOSITE[d]] = a
                return True
        return False

    def components(self) -> list[set[int]]:
        """Connected components of the regions joined so far."""
        seen: set[int] = set()
        out: list[set[int]] = []
        for start in sorted(self.used):
            if start in seen:
                continue
            comp, todo = {start}, [start]
            while todo:
                for nb in self.used[todo.pop()].values():
                    if nb not in comp:
                        comp.add(nb)
                        todo.append(nb)
            seen |= comp
            out.append(comp)
        return out

    def connect_all(self) -> None:
        """Join the components, closest centroids first, any free direction as last resort."""
        while True:
            comps = self.components()
            if len(comps) <= 1:
                return
            first = comps[0]
            pairs = sorted(
                (float(np.hypot(*np.subtract(self.centroids[a], self.centroids[b]))), a, b)
                for a in first
                for b in self.used
                if b not in first
            )
            if any(self.add(a, b) for _, a, b in pairs):
                continue
            if not any(self.add(a, b, d) for _, a, b in pairs for d in DIRECTIONS):
                return  # every region of the component is full: leave it

    def edges(self) -> tuple[tuple[int, int, str], ...]:
        """Both directions of every connection, sorted."""
        return tuple(sorted((a, b, d) for a, nb in self.used.items() for d, b in nb.items()))


def centroids_of(
    frame_region: dict[str, int], xy: dict[str, np.ndarray]
) -> dict[int, tuple[float, float]]:
    """Mean camera position (m) of every region's frames."""
    acc: dict[int, list[np.ndarray]] = {}
    for name, r in frame_region.items():
        acc.setdefault(r, []).append(xy[name])
    return {r: tuple(float(v) for v in np.mean(p, axis=0)) for r, p in acc.items()}  # type: ignore[misc]


def grid_regions(
    free: np.ndarray,
    cell_of_frame: dict[str, tuple[int, int]],
    cells_per_region: int,
) -> tuple[dict[str, int], list[tuple[int, int, str, int]]]:
    """Regions of an occupancy raster cut by a regular grid of proto-regions.

    Args:
        free: HxW bool free cells (row = y, col = x).
        cell_of_frame: frame name -> (row, col) of its camera position.
        cells_per_region: proto-region edge (cells).

    Returns:
        (frame -> region id, candidate edges (a, b, direction of b from a,
        shared border in cells)), region ids numbered in first-frame order.
    """
    from scipy.ndimage import label

    h, w = free.shape
    comp = np.zeros((h, w), dtype=np.int64)
    n_total = 0
    for r0 in range(0, h, cells_per_region):
        for c0 in range(0, w, cells_per_region):
            block = free[r0 : r0 + cells_per_region, c0 : c0 + cells_per_region]
            lab, n = label(block)
            comp[r0 : r0 + cells_per_region, c0 : c0 + cells_per_region] = np.where(
                lab > 0, lab + n_total, 0
            )
            n_total += n
    # Frames standing on a wall cell (should not happen) take the nearest free cell.
    from scipy.ndimage import distance_transform_edt

    _, (ri, ci) = distance_transform_edt(comp == 0, return_indices=True)
    ids: dict[int, int] = {}
    frame_region: dict[str, int] = {}
    for name, (r, c) in cell_of_frame.items():
        r, c = int(np.clip(r, 0, h - 1)), int(np.clip(c, 0, w - 1))
        k = int(comp[ri[r, c], ci[r, c]])
        frame_region[name] = ids.setdefault(k, len(ids))
    pairs: dict[tuple[int, int, str], int] = {}
    for axis, direction in ((1, "right"), (0, "up")):
        for b0 in range(cells_per_region, (w if axis == 1 else h), cells_per_region):
            if axis == 1:
                left, right = comp[:, b0 - 1], comp[:, b0]
            else:
                left, right = comp[b0 - 1, :], comp[b0, :]
            both = (left > 0) & (right > 0)
            for a, b in zip(left[both], right[both], strict=True):
                if int(a) in ids and int(b) in ids:
                    key = (ids[int(a)], ids[int(b)], direction)
                    pairs[key] = pairs.get(key, 0) + 1
    candidates = [(a, b, d, n) for (a, b, d), n in pairs.items()]
    candidates.sort(key=lambda e: (-e[3], e[0], e[1]))
    return frame_region, candidates


__all__ = ["DIRECTIONS", "OPPOSITE", "EdgeSet", "RegionLayout", "centroids_of", "grid_regions"]
