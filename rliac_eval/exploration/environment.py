"""Exploration environments: regions, navigation graph, frames per region.

An :class:`Environment` is what the semi-simulated loop moves in: the
navigation graph (nodes are region indices 0..N-1), the training frames of
each region with their positions (m, map frame), the area of each region and
the held-out evaluation frames. It is built

- from a dataset whose MCAP carries a region layout (metadata record
  ``rliac.regions``, a :class:`rliac_data.regions.RegionLayout` written by the
  generator for every building and by the rliac-folder converter): regions,
  edges and centroids are the layout's;
- from any dataset with poses and an occupancy grid: regions are built with
  :class:`rliac_data.regions.RegionBuilder` from the visible free cells of
  every frame (depth + pose, or a footprint disc around the camera), then each
  frame is assigned to the region under its position (the nearest region cell
  if none);
- from the reference files ``region_map.dat`` / ``input_region_map.dat``
  (through :func:`rliac_data.regions.layout_from_nodes`).
"""

from __future__ import annotations

import hashlib
import json
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np

from rliac_data.errors import DatasetError, EvaluationError
from rliac_data.grid import OccupancyGrid
from rliac_data.regions import (
    SPEED_M_S,
    RegionBuilder,
    RegionLayout,
    RegionNode,
    footprint_cells,
    layout_from_nodes,
    read_input_region_map,
    read_region_map,
    regions_at,
    relabel,
    visible_free_cells,
    write_input_region_map,
    write_region_map,
)
from rliac_data.schema import REGIONS_METADATA_NAME
from rliac_eval.exploration.navigation import (
    ActionTable,
    check_degree,
    graph_from_edges,
    graph_to_json,
    navigation_graph,
    relabel_graph,
)

#: Area of a region whose frames carry none.
UNKNOWN_AREA = "unknown"


@dataclass(frozen=True, eq=False)
class Environment:
    """Where the simulated robot explores.

    Attributes:
        name: environment name (dataset or building).
        graph: navigation graph, nodes 0..N-1 with ``pos`` (m), edges with
            ``weight`` (m) and ``moves``.
        frame_names: every frame of the source, in source order.
        positions_m: Fx2 (x, y) position of each frame (m, map frame).
        frame_region: F region index of each frame, -1 when outside every region.
        region_frames: per region, indices of its training frames.
        region_area: per region, its area name (lab, corridor, ...).
        eval_frames: indices of the held-out evaluation frames.
        grid: occupancy grid for pictures, or None.
        labels: HxW region index per grid cell for pictures, or None.
        source_hash: content hash of the source dataset ("" when unknown).
    """

    name: str
    graph: nx.Graph
    frame_names: tuple[str, ...]
    positions_m: np.ndarray
    frame_region: np.ndarray
    region_frames: tuple[tuple[int, ...], ...]
    region_area: tuple[str, ...]
    eval_frames: tuple[int, ...]
    grid: OccupancyGrid | None = None
    labels: np.ndarray | None = None
    source_hash: str = ""

    def __post_init__(self) -> None:
        n = self.graph.number_of_nodes()
        if sorted(self.graph.nodes) != list(range(n)):
            msg = f"Expected graph nodes 0..{n - 1}, but got {sorted(self.graph.nodes)[:10]}"
            raise EvaluationError(msg)
        if len(self.region_frames) != n or len(self.region_area) != n:
            msg = f"Expected frames and area for {n} regions"
            raise EvaluationError(msg)
        check_degree(self.graph)

    @property
    def n_regions(self) -> int:
        """Number of regions."""
        return len(self.region_frames)

    @cached_property
    def table(self) -> ActionTable:
        """The graph as arrays (state index = region index)."""
        return ActionTable.from_graph(self.graph)

    @property
    def centroids_m(self) -> np.ndarray:
        """Nx2 region centroids (m, map frame)."""
        return np.array([self.graph.nodes[i]["pos"] for i in range(self.n_regions)])

    @property
    def areas(self) -> tuple[str, ...]:
        """Distinct area names, sorted."""
        return tuple(sorted(set(self.region_area)))

    def fingerprint(self) -> str:
        """sha256 of the layout, frames and split (for provenance and caches)."""
        h = hashlib.sha256()
        h.update(self.name.encode())
        h.update(self.source_hash.encode())
        h.update("\n".join(self.frame_names).encode())
        h.update(np.ascontiguousarray(self.positions_m, dtype=np.float64).tobytes())
        h.update(np.ascontiguousarray(self.frame_region, dtype=np.int64).tobytes())
        h.update(json.dumps(graph_to_json(self.graph), sort_keys=True).encode())
        h.update(repr((self.region_area, self.eval_frames)).encode())
        return h.hexdigest()

    def summary(self) -> dict[str, Any]:
        """Counts for logs and results."""
        per_area = Counter(self.region_area)
        return {
            "name": self.name,
            "regions": self.n_regions,
            "edges": self.graph.number_of_edges(),
            "frames": len(self.frame_names),
            "training_frames": sum(len(f) for f in self.region_frames),
            "eval_frames": len(self.eval_frames),
            "regions_per_area": dict(sorted(per_area.items())),
        }


def _split(
    frame_region: np.ndarray, names: Sequence[str], eval_names: Sequence[str], n_regions: int
) -> tuple[tuple[tuple[int, ...], ...], tuple[int, ...]]:
    index = {name: i for i, name in enumerate(names)}
    eval_frames = tuple(sorted(index[n] for n in eval_names if n in index))
    held = set(eval_frames)
    per_region: list[list[int]] = [[] for _ in range(n_regions)]
    for i, r in enumerate(frame_region):
        if r >= 0 and i not in held:
            per_region[int(r)].append(i)
    return tuple(tuple(f) for f in per_region), eval_frames


def _areas(frame_region: np.ndarray, frame_area: Sequence[str | None], n: int) -> tuple[str, ...]:
    counts: list[Counter[str]] = [Counter() for _ in range(n)]
    for r, a in zip(frame_region, frame_area, strict=True):
        if r >= 0 and a:
            counts[int(r)][a] += 1
    return tuple(c.most_common(1)[0][0] if c else UNKNOWN_AREA for c in counts)


def environment_from_layout(
    name: str,
    *,
    layout: RegionLayout | Mapping[str, Any],
    frame_names: Sequence[str],
    positions_m: np.ndarray | None,
    eval_names: Sequence[str],
    frame_area: Sequence[str | None] | None = None,
    grid: OccupancyGrid | None = None,
    source_hash: str = "",
) -> Environment:
    """An environment from a region layout.

    Args:
        name: environment name.
        layout: a :class:`RegionLayout`, or its JSON form (``frame_region``
            {frame name: region id}, ``region_area`` {id: area}, optional,
            ``edges`` [[a, b, direction of b from a], ...], ``centroids_m``
            {id: [x, y]}; ids may be strings, as in JSON).
        frame_names: every frame of the source, in order.
        positions_m: Fx2 frame positions (m); None = the region centroid.
        eval_names: held-out frame names.
        frame_area: area of each frame, used where the layout names none.
        grid: occupancy grid for pictures.
        source_hash: content hash of the source.
    """
    if not isinstance(layout, RegionLayout):
        try:
            layout = RegionLayout.from_dict(layout, source=f"{name}: region layout")
        except DatasetError as err:
            raise EvaluationError(str(err)) from err
    region_area = layout.region_area
    g, mapping = relabel_graph(graph_from_edges(layout.centroids_m, layout.edges))
    n = g.number_of_nodes()
    frame_region = np.array(
        [mapping.get(layout.frame_region.get(f, -1), -1) for f in frame_names], dtype=np.int64
    )
    cent = np.array([g.nodes[i]["pos"] for i in range(n)]).reshape(-1, 2)
    if positions_m is None:
        pos = np.where(frame_region[:, None] >= 0, cent[np.maximum(frame_region, 0)], np.nan)
    else:
        pos = np.asarray(positions_m, dtype=np.float64).reshape(-1, 2)
    region_frames, eval_frames = _split(frame_region, frame_names, eval_names, n)
    fallback = _areas(frame_region, frame_area or [None] * len(frame_names), n)
    inv = {new: old for old, new in mapping.items()}
    areas = tuple(region_area.get(inv[i], fallback[i]) for i in range(n))
    return Environment(
        name=name,
        graph=g,
        frame_names=tuple(frame_names),
        positions_m=pos,
        frame_region=frame_region,
        region_frames=region_frames,
        region_area=areas,
        eval_frames=eval_frames,
        grid=grid,
        source_hash=source_hash,
    )


def environment_from_views(
    name: str,
    *,
    grid: OccupancyGrid,
    frame_names: Sequence[str],
    positions_m: np.ndarray,
    views: Sequence[np.ndarray],
    eval_names: Sequence[str],
    frame_area: Sequence[str | None] | None = None,
    proto_size_m: float = 5.0,
    source_hash: str = "",
) -> Environment:
    """Build regions from the visible free cells of every frame, then assign frames.

    Args:
        name: environment name.
        grid: occupancy grid (m, map frame).
        frame_names: every frame, in order.
        positions_m: Fx2 camera positions (m, map frame).
        views: per frame, an HxW mask of its visible cells (see
            :func:`visible_free_cells`, :func:`footprint_cells`).
        eval_names: held-out frame names.
        frame_area: area name of each frame, or None.
        proto_size_m: proto-region edge (m).
        source_hash: content hash of the source.
    """
    builder = RegionBuilder(grid, proto_size_m)
    for view in views:
        builder.update(view)
    if not builder.region_ids:
        msg = f"{name}: no frame sees a free cell of the grid, so there is no region"
        raise EvaluationError(msg)
    g, mapping = relabel_graph(navigation_graph(builder.labels_, grid, builder.proto_cells))
    labels = relabel(builder.labels_, mapping)
    # Frames map to the region under their position, else the nearest region cell.
    cells = grid.world_to_cell(np.asarray(positions_m, dtype=np.float64).reshape(-1, 2))
    frame_region = regions_at(labels, cells)
    n = g.number_of_nodes()
    region_frames, eval_frames = _split(frame_region, frame_names, eval_names, n)
    areas = _areas(frame_region, frame_area or [None] * len(frame_names), n)
    return Environment(
        name=name,
        graph=g,
        frame_names=tuple(frame_names),
        positions_m=np.asarray(positions_m, dtype=np.float64).reshape(-1, 2),
        frame_region=frame_region,
        region_frames=region_frames,
        region_area=areas,
        eval_frames=eval_frames,
        grid=grid,
        labels=labels.astype(np.int32),
        source_hash=source_hash,
    )


def environment_from_dataset(
    path: str | Path | Sequence[str | Path],
    *,
    proto_size_m: float = 5.0,
    views: str = "depth",
    footprint_radius_m: float = 2.0,
    max_range_m: float = 3.0,
    stride_px: int = 4,
    use_layout: bool = True,
) -> Environment:
    """An environment from a unified MCAP dataset (see the module docstring).

    Args:
        path: dataset file(s).
        proto_size_m: proto-region edge (m) when regions are built.
        views: ``"depth"`` (rays of the depth image from the pose) or
            ``"footprint"`` (a disc of ``footprint_radius_m`` around the camera).
        footprint_radius_m: footprint radius (m).
        max_range_m: depth beyond this is not used (m).
        stride_px: depth pixels cast as rays, one every ``stride_px`` (px).
        use_layout: use the ``rliac.regions`` layout record when present.
    """
    from rliac_data.mcap.reader import open_dataset

    ds = open_dataset(path)
    info = ds.info
    name = info.dataset_name
    names = tuple(ds.names)
    layout_record = ds.metadata(REGIONS_METADATA_NAME) if use_layout else None
    fields: tuple[str, ...] = ("pose_map_camera", "area")
    if layout_record is None and views == "depth":
        ds.need_metric_depth("the exploration's depth rays", error=EvaluationError)
        fields = (*fields, "depth_mm")
    positions: list[tuple[float, float]] = []
    areas: list[str | None] = []
    masks: list[np.ndarray] = []
    grid = ds.occupancy_grid()
    for frame in ds.iter_frames(fields=fields):
        pose = frame.pose_map_camera
        areas.append(frame.area)
        if pose is None:
            positions.append((np.nan, np.nan))
        else:
            positions.append((float(pose[0, 3]), float(pose[1, 3])))
        if layout_record is not None:
            continue
        if pose is None or grid is None:
            msg = (
                f"{path}: frame {frame.name} lacks a pose or the dataset a grid; regions need both"
            )
            raise EvaluationError(msg)
        if views == "depth":
            masks.append(
                visible_free_cells(
                    grid,
                    frame.depth_m,
                    ds.camera,
                    pose,
                    max_range_m=max_range_m,
                    stride_px=stride_px,
                )
            )
        else:
            masks.append(footprint_cells(grid, np.array(positions[-1]), footprint_radius_m))
    pos = np.array(positions, dtype=np.float64).reshape(-1, 2)
    if layout_record is not None:
        where = f"{path}: metadata {REGIONS_METADATA_NAME}"
        try:
            layout = RegionLayout.from_json(layout_record["json"], source=where)
        except KeyError:
            msg = f"{where}: expected a 'json' key holding the layout"
            raise EvaluationError(msg) from None
        except DatasetError as err:
            raise EvaluationError(str(err)) from err
        return environment_from_layout(
            name,
            layout=layout,
            frame_names=names,
            positions_m=None if np.isnan(pos).all() else pos,
            eval_names=ds.eval_split,
            frame_area=areas,
            grid=grid,
            source_hash=info.content_hash,
        )
    assert grid is not None
    return environment_from_views(
        name,
        grid=grid,
        frame_names=names,
        positions_m=pos,
        views=masks,
        eval_names=ds.eval_split,
        frame_area=areas,
        proto_size_m=proto_size_m,
        source_hash=info.content_hash,
    )


def environment_from_region_files(
    name: str,
    *,
    region_map: Path,
    input_region_map: Path,
    eval_names: Sequence[str] = (),
    frame_area: Mapping[str, str] | None = None,
    region_area: Mapping[int, str] | None = None,
) -> Environment:
    """An environment from the reference ``region_map.dat`` and ``input_region_map.dat``.

    The reference files give move costs, not positions: centroids are laid out
    from the graph by :func:`rliac_data.regions.layout_from_nodes` (each
    neighbour ``cost x`` :data:`~rliac_data.regions.SPEED_M_S` away in its
    direction, a zero cost as 1 m), as the rliac-folder converter does; frames
    sit at their region centroid. Areas are ``region_area``'s, else the most
    common of ``frame_area`` among a region's frames, else ``unknown``.
    """
    nodes = read_region_map(region_map)
    inputs = read_input_region_map(input_region_map)
    layout = layout_from_nodes(nodes.values(), inputs)
    # layout_from_nodes names every region; here areas come from the caller or the frames.
    layout["region_area"] = {str(k): v for k, v in (region_area or {}).items()}
    names = tuple(inputs)
    return environment_from_layout(
        name,
        layout=layout,
        frame_names=names,
        positions_m=None,
        eval_names=eval_names,
        frame_area=[(frame_area or {}).get(f) for f in names],
    )


def write_region_files(env: Environment, region_map: Path, input_region_map: Path) -> None:
    """Write the environment as reference ``region_map.dat`` / ``input_region_map.dat``.

    Costs are move times (s) at :data:`~rliac_data.regions.SPEED_M_S`; "stay" costs 0;
    the model index is 0.
    """
    table = env.table
    nodes = []
    for i in range(env.n_regions):
        neighbours = [int(table.next_state[i, a]) if table.valid[i, a] else i for a in range(4)]
        costs = [
            float(table.cost_m[i, a]) / SPEED_M_S if table.valid[i, a] else 0.0 for a in range(4)
        ]
        nodes.append(RegionNode(i, (*neighbours, i), (*costs, 0.0), 0))  # type: ignore[arg-type]
    write_region_map(region_map, nodes)
    frames = {
        env.frame_names[f]: int(env.frame_region[f])
        for f in range(len(env.frame_names))
        if env.frame_region[f] >= 0
    }
    write_input_region_map(input_region_map, frames)


__all__ = [
    "UNKNOWN_AREA",
    "Environment",
    "environment_from_dataset",
    "environment_from_layout",
    "environment_from_region_files",
    "environment_from_views",
    "write_region_files",
]
