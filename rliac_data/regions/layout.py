"""Region layouts: which frame lies in which region, and how regions connect.

A :class:`RegionLayout` is the record of the ``rliac.regions`` metadata
(``{"json": layout.to_json()}``): the generator writes one for every
building, the rliac-folder converter one from the reference region files,
and the exploration benchmark builds its environment from it. Each region
has at most one neighbour per direction (``up`` = +y, ``down`` = -y,
``right`` = +x, ``left`` = -x in the map frame), hence at most four;
:class:`EdgeSet` keeps that rule while edges are added.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from rliac_data.errors import DatasetError

#: The four moves between regions, in the column order of the reference files and of
#: the exploration's action table.
DIRECTIONS = ("up", "down", "left", "right")
OPPOSITE = {"up": "down", "down": "up", "left": "right", "right": "left"}
#: Unit step of each direction (x, y) in the map frame.
DIRECTION_XY = {"up": (0.0, 1.0), "down": (0.0, -1.0), "left": (-1.0, 0.0), "right": (1.0, 0.0)}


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

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: region ids as strings (JSON keys), edges as lists."""
        return {
            "frame_region": self.frame_region,
            "region_area": {str(k): v for k, v in self.region_area.items()},
            "edges": [list(e) for e in self.edges],
            "centroids_m": {str(k): list(v) for k, v in self.centroids_m.items()},
        }

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any], *, source: str = "region layout") -> RegionLayout:
        """Inverse of :meth:`to_dict`; ids may be ints or strings, ``region_area`` may be absent.

        Raises:
            DatasetError: a key is missing or a value is not of the expected
                form (names ``source``).
        """
        try:
            return cls(
                frame_region={str(k): int(v) for k, v in raw["frame_region"].items()},
                region_area={int(k): str(v) for k, v in raw.get("region_area", {}).items()},
                edges=tuple((int(a), int(b), str(d)) for a, b, d in raw["edges"]),
                centroids_m={
                    int(k): (float(v[0]), float(v[1])) for k, v in raw["centroids_m"].items()
                },
            )
        except (KeyError, TypeError, ValueError, AttributeError) as err:
            msg = (
                f"{source}: expected frame_region, edges and centroids_m "
                f"(region_area optional), but it lacks or mangles {err}"
            )
            raise DatasetError(msg) from err

    def to_json(self) -> str:
        """JSON text (keys sorted, stable)."""
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_json(cls, text: str, *, source: str = "region layout") -> RegionLayout:
        """Inverse of :meth:`to_json`.

        Raises:
            DatasetError: the text is not JSON or not a layout (names ``source``).
        """
        try:
            raw = json.loads(text)
        except json.JSONDecodeError as err:
            msg = f"{source}: expected a JSON region layout, but {err}"
            raise DatasetError(msg) from err
        if not isinstance(raw, Mapping):
            msg = f"{source}: expected a JSON object, but got {type(raw).__name__}"
            raise DatasetError(msg)
        return cls.from_dict(raw, source=source)


def _axis_directions(delta: np.ndarray) -> tuple[str, str]:
    """(primary, secondary) direction of a displacement (dx, dy)."""
    horiz = "right" if delta[0] >= 0 else "left"
    vert = "up" if delta[1] >= 0 else "down"
    return (horiz, vert) if abs(delta[0]) >= abs(delta[1]) else (vert, horiz)


class EdgeSet:
    """Greedy assignment of directions so each region has one neighbour per direction.

    Args:
        centroids: region id -> (x, y) centroid (m, map frame); gives the
            direction of an edge added without one.
    """

    def __init__(self, centroids: Mapping[int, tuple[float, float]]) -> None:
        self.centroids = dict(centroids)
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
    frame_region: Mapping[str, int], xy: Mapping[str, np.ndarray]
) -> dict[int, tuple[float, float]]:
    """Mean camera position (m, map frame) of every region's frames."""
    acc: dict[int, list[np.ndarray]] = {}
    for name, r in frame_region.items():
        acc.setdefault(r, []).append(xy[name])
    return {r: tuple(float(v) for v in np.mean(p, axis=0)) for r, p in acc.items()}  # type: ignore[misc]


__all__ = [
    "DIRECTIONS",
    "DIRECTION_XY",
    "OPPOSITE",
    "EdgeSet",
    "RegionLayout",
    "centroids_of",
]
