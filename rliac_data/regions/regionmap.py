"""The reference implementation's region files: ``region_map.dat`` and ``input_region_map.dat``.

``region_map.dat`` holds the navigation graph, one node a line::

    n = [up,down,left,right,stay],[cost_up,cost_down,cost_left,cost_right,cost_stay],[model];

where a neighbour equal to the node's own index ``n`` means "no neighbour in
that direction", costs are move times (s, or any unit the experiment uses)
and ``model`` is the index of the saliency model used in the region.
``input_region_map.dat`` maps frames to regions, one line each::

    [image_data/img000.png] = k

Both parsers accept blank lines and surrounding spaces, and report the file and
line of anything else they cannot read.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.errors import DatasetError
from rliac_data.regions.layout import DIRECTION_XY, DIRECTIONS

#: A node's neighbours and costs, in file order: the four directions, then staying.
MOVES = (*DIRECTIONS, "stay")

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_LIST = r"\[\s*([^\]]*)\]"
_NODE_LINE = re.compile(rf"^\s*(\d+)\s*=\s*{_LIST}\s*,\s*{_LIST}\s*,\s*{_LIST}\s*;?\s*$")
_INPUT_LINE = re.compile(r"^\s*\[\s*([^\]]+?)\s*\]\s*=\s*(\d+)\s*;?\s*$")


@dataclass(frozen=True)
class RegionNode:
    """One node of the reference navigation graph.

    Attributes:
        index: region index (0-based, as in the file).
        neighbours: region index up, down, left, right and stay; ``index``
            itself means no neighbour in that direction.
        costs: time to move in each direction (same order), in the unit of the
            experiment (the reference code uses seconds).
        model: index of the saliency model used in the region.
    """

    index: int
    neighbours: tuple[int, int, int, int, int]
    costs: tuple[float, float, float, float, float]
    model: int = 0

    def neighbour(self, direction: str) -> int | None:
        """The region reached going ``direction``, or None when there is none."""
        try:
            target = self.neighbours[MOVES.index(direction)]
        except ValueError:
            msg = f"Expected a direction among {', '.join(MOVES)}, but got {direction!r}"
            raise DatasetError(msg) from None
        return None if target == self.index and direction != "stay" else target

    def cost(self, direction: str) -> float:
        """The cost of moving ``direction``."""
        return self.costs[MOVES.index(direction)]


def _numbers(text: str, where: str, count: int) -> list[str]:
    items = [item.strip() for item in text.split(",") if item.strip()]
    if len(items) != count or not all(re.fullmatch(_NUMBER, item) for item in items):
        msg = f"{where}: expected {count} numbers in brackets, but got [{text}]"
        raise DatasetError(msg)
    return items


def parse_region_map(text: str, *, source: str = "region_map.dat") -> dict[int, RegionNode]:
    """Nodes of a ``region_map.dat`` text, by region index.

    Raises:
        DatasetError: a line is malformed (names ``source`` and the line),
            a region is given twice, or a neighbour is not a node of the file.
    """
    nodes: dict[int, RegionNode] = {}
    lines: dict[int, int] = {}
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        where = f"{source}, line {number}"
        match = _NODE_LINE.match(line)
        if match is None:
            msg = (
                f"{where}: expected 'n = [up,down,left,right,stay],[costs x5],[model];', "
                f"but got {line.strip()!r}"
            )
            raise DatasetError(msg)
        index = int(match.group(1))
        neighbours = tuple(int(float(v)) for v in _numbers(match.group(2), where, 5))
        costs = tuple(float(v) for v in _numbers(match.group(3), where, 5))
        model = int(float(_numbers(match.group(4), where, 1)[0]))
        if index in nodes:
            msg = f"{where}: region {index} is already defined on line {lines[index]}"
            raise DatasetError(msg)
        nodes[index] = RegionNode(index, neighbours, costs, model)  # type: ignore[arg-type]
        lines[index] = number
    for node in nodes.values():
        for target in node.neighbours:
            if target not in nodes:
                msg = (
                    f"{source}, line {lines[node.index]}: region {node.index} names neighbour "
                    f"{target}, which the file does not define"
                )
                raise DatasetError(msg)
    return dict(sorted(nodes.items()))


def _format_number(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else repr(float(value))


def format_region_map(nodes: Iterable[RegionNode]) -> str:
    """The ``region_map.dat`` text of ``nodes``, one line each in index order."""
    lines = []
    for node in sorted(nodes, key=lambda n: n.index):
        neighbours = ",".join(str(v) for v in node.neighbours)
        costs = ",".join(_format_number(v) for v in node.costs)
        lines.append(f"{node.index} = [{neighbours}],[{costs}],[{node.model}];")
    return "".join(line + "\n" for line in lines)


def read_region_map(path: Path) -> dict[int, RegionNode]:
    """Nodes of the ``region_map.dat`` file at ``path``, by region index."""
    return parse_region_map(_read_text(path), source=str(path))


def write_region_map(path: Path, nodes: Iterable[RegionNode]) -> None:
    """Write ``nodes`` as a ``region_map.dat`` file."""
    Path(path).write_text(format_region_map(nodes), encoding="ascii")


def parse_input_region_map(text: str, *, source: str = "input_region_map.dat") -> dict[str, int]:
    """Image path (as written, e.g. ``image_data/img000.png``) -> region index.

    Raises:
        DatasetError: a line is malformed or an image is listed twice.
    """
    regions: dict[str, int] = {}
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        match = _INPUT_LINE.match(line)
        if match is None:
            msg = (
                f"{source}, line {number}: expected '[image_data/imgNNN.png] = k', "
                f"but got {line.strip()!r}"
            )
            raise DatasetError(msg)
        image = match.group(1)
        if image in regions:
            msg = f"{source}, line {number}: image {image!r} is listed twice"
            raise DatasetError(msg)
        regions[image] = int(match.group(2))
    return regions


def format_input_region_map(regions: Mapping[str, int]) -> str:
    """The ``input_region_map.dat`` text of image path -> region index, in the given order."""
    return "".join(f"[{image}] = {region}\n" for image, region in regions.items())


def read_input_region_map(path: Path) -> dict[str, int]:
    """Image path -> region index of the ``input_region_map.dat`` file at ``path``."""
    return parse_input_region_map(_read_text(path), source=str(path))


def write_input_region_map(path: Path, regions: Mapping[str, int]) -> None:
    """Write image path -> region index as an ``input_region_map.dat`` file."""
    Path(path).write_text(format_input_region_map(regions), encoding="ascii")


# -- region layouts (the ``rliac.regions`` metadata JSON) ------------------------------

#: Robot speed turning move costs (s) into distances (m) and back (PAPER.md section 9).
SPEED_M_S = 0.5


def nodes_from_layout(
    layout: Mapping[str, Any], *, speed_m_s: float = SPEED_M_S
) -> list[RegionNode]:
    """The ``region_map.dat`` graph of a region layout, regions renumbered 0..N-1.

    Args:
        layout: ``frame_region``, ``region_area``, ``edges`` ([a, b, direction of
            b from a]) and ``centroids_m`` ({id: [x, y]}) as in
            :meth:`rliac_data.regions.RegionLayout.to_json` (ids may be strings).
        speed_m_s: move cost (s) = centroid distance (m) / speed.

    Returns:
        Nodes in the order of the sorted region ids (node k = k-th id).
    """
    ids = region_ids(layout)
    index = {r: k for k, r in enumerate(ids)}
    centroids = {
        int(k): np.asarray(v, dtype=float) for k, v in layout.get("centroids_m", {}).items()
    }
    neighbours = {k: [k] * 5 for k in range(len(ids))}
    costs = {k: [0.0] * 5 for k in range(len(ids))}
    for a, b, direction in layout.get("edges", ()):
        a, b = int(a), int(b)
        if a not in index or b not in index or direction not in DIRECTIONS:
            msg = (
                f"region layout: edge {a} -> {b} ({direction}) names an unknown region or direction"
            )
            raise DatasetError(msg)
        slot = MOVES.index(str(direction))
        neighbours[index[a]][slot] = index[b]
        if a in centroids and b in centroids:
            costs[index[a]][slot] = float(np.linalg.norm(centroids[a] - centroids[b])) / speed_m_s
    return [
        RegionNode(k, tuple(neighbours[k]), tuple(costs[k]), 0)  # type: ignore[arg-type]
        for k in range(len(ids))
    ]


def region_ids(layout: Mapping[str, Any]) -> list[int]:
    """Sorted region ids of a layout (from its areas, centroids, edges and frames)."""
    ids: set[int] = {int(k) for k in layout.get("region_area", {})}
    ids |= {int(k) for k in layout.get("centroids_m", {})}
    ids |= {int(v) for v in layout.get("frame_region", {}).values()}
    for a, b, _ in layout.get("edges", ()):
        ids |= {int(a), int(b)}
    return sorted(ids)


def layout_from_nodes(
    nodes: Iterable[RegionNode],
    frame_region: Mapping[str, int],
    *,
    region_area: Mapping[int, str] | None = None,
    speed_m_s: float = SPEED_M_S,
) -> dict[str, Any]:
    """A region layout (JSON-ready dict) of a ``region_map.dat`` graph.

    The reference files hold no positions: centroids are laid out from the
    graph, each neighbour placed ``cost x speed`` metres away in its direction
    (up = +y, right = +x), breadth first from the lowest region of each
    connected part, parts side by side along x; a zero cost counts as 1 m.
    Edges whose neighbour does not name it back are kept one way.
    """
    by_index = {n.index: n for n in nodes}
    centroids: dict[int, tuple[float, float]] = {}
    edges: list[list[Any]] = []
    offset_x = 0.0
    for start in sorted(by_index):
        if start in centroids:
            continue
        centroids[start] = (offset_x, 0.0)
        queue = [start]
        while queue:
            node = by_index[queue.pop(0)]
            x, y = centroids[node.index]
            for direction, (dx, dy) in DIRECTION_XY.items():
                target = node.neighbour(direction)
                if target is None or target not in by_index:
                    continue
                distance = (node.cost(direction) or 1.0 / speed_m_s) * speed_m_s
                if target not in centroids:
                    centroids[target] = (x + dx * distance, y + dy * distance)
                    queue.append(target)
        offset_x = max(c[0] for c in centroids.values()) + 5.0
    for node in sorted(by_index.values(), key=lambda n: n.index):
        for direction in DIRECTIONS:
            target = node.neighbour(direction)
            if target is not None and target in by_index:
                edges.append([node.index, target, direction])
    areas = dict(region_area or {})
    return {
        "frame_region": {str(k): int(v) for k, v in frame_region.items()},
        "region_area": {str(k): areas.get(k, f"region_{k}") for k in sorted(by_index)},
        "edges": edges,
        "centroids_m": {str(k): list(v) for k, v in sorted(centroids.items())},
    }


def _read_text(path: Path) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        msg = f"{path}: no such file"
        raise DatasetError(msg) from None
    except (OSError, UnicodeDecodeError) as err:
        msg = f"{path}: cannot read it as text ({err})"
        raise DatasetError(msg) from err


__all__ = [
    "MOVES",
    "SPEED_M_S",
    "RegionNode",
    "format_input_region_map",
    "format_region_map",
    "layout_from_nodes",
    "nodes_from_layout",
    "parse_input_region_map",
    "parse_region_map",
    "read_input_region_map",
    "read_region_map",
    "region_ids",
    "write_input_region_map",
    "write_region_map",
]
