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
from dataclasses import dataclass, replace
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
    free_cells,
    layout_from_nodes,
    read_input_region_map,
    read_region_map,
    regions_at,
    relabel,
    visible_free_cells,
    write_input_region_map,
    write_region_map,
)
from rliac_data.schema import GT_SALIENCY, REGIONS_METADATA_NAME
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
#: What the overall error is measured against: the held-out frames' ground truth, or
#: (a recording without any) their depth segmentation.
REFERENCES = ("ground-truth", "segmentation")
#: Share of the frames held out when the dataset names none (the generator's share).
HOLDOUT_SHARE = 0.1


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
        unvisited: HxW mask of the cells of regions seen but never stood in
            (left out of the graph), or None.
        source_hash: content hash of the source dataset ("" when unknown).
        reference: what the held-out frames are scored against:
            ``ground-truth`` or ``segmentation`` (their depth segmentation,
            for a recording without ground truth).
        image_size: (width, height) of the frames (px), or None when unknown.
        ground_truth: where the ground truth comes from (``DatasetInfo.ground_truth``:
            ``dataset``, ``layer`` or "" for none).
        ground_truth_hash: content hash of the file(s) holding it ("" when none).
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
    unvisited: np.ndarray | None = None
    source_hash: str = ""
    reference: str = "ground-truth"
    image_size: tuple[int, int] | None = None
    ground_truth: str = ""
    ground_truth_hash: str = ""

    def __post_init__(self) -> None:
        if self.reference not in REFERENCES:
            msg = f"Expected a reference in {REFERENCES}, but got {self.reference!r}"
            raise EvaluationError(msg)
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

    @cached_property
    def fingerprint(self) -> str:
        """sha256 of the source, frames, resolution, regions, split and reference.

        What a finished run and a pixel cache are checked against before reuse: the run key,
        computed once per environment (it is frozen) and read by every stage after.
        """
        h = hashlib.sha256()
        h.update(self.name.encode())
        h.update(self.source_hash.encode())
        h.update("\n".join(self.frame_names).encode())
        h.update(np.ascontiguousarray(self.positions_m, dtype=np.float64).tobytes())
        h.update(np.ascontiguousarray(self.frame_region, dtype=np.int64).tobytes())
        h.update(json.dumps(graph_to_json(self.graph), sort_keys=True).encode())
        h.update(repr((self.region_area, self.eval_frames, self.reference)).encode())
        h.update(repr((self.image_size, self.ground_truth_hash)).encode())
        if self.labels is not None:
            h.update(np.ascontiguousarray(self.labels, dtype=np.int32).tobytes())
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
            "reference": self.reference,
            "image_size": list(self.image_size) if self.image_size else None,
            "regions_per_area": dict(sorted(per_area.items())),
            "edges_per_rule": dict(
                sorted(
                    Counter(
                        d.get("rule", "layout") for *_, d in self.graph.edges(data=True)
                    ).items()
                )
            ),
            "cells_seen_never_stood_in": int(self.unvisited.sum())
            if self.unvisited is not None
            else 0,
        }


def spread_holdout(n_frames: int, seed: int, share: float = HOLDOUT_SHARE) -> tuple[int, ...]:
    """Indices of held-out frames spread over a recording, chosen deterministically.

    The ``n_frames`` frames (recording order) are cut into ``round(share x
    n_frames)`` (at least one) contiguous blocks of nearly equal length; one
    frame is drawn from each with the generator seeded by ``seed``. So every
    stretch of the recording is represented and the same seed gives the
    same frames.
    """
    if n_frames < 2:
        msg = f"Expected at least 2 frames to hold some out, but got {n_frames}"
        raise EvaluationError(msg)
    k = min(n_frames - 1, max(1, round(share * n_frames)))
    rng = np.random.default_rng(seed)
    return tuple(int(b[rng.integers(b.size)]) for b in np.array_split(np.arange(n_frames), k))


def held_out(ds: Any, seed: int = 0) -> tuple[tuple[str, ...], str]:
    """(held-out frame names, reference) of a dataset (see :func:`environment_from_dataset`).

    The eval split when the dataset has one, else :func:`spread_holdout`
    frames (among the frames with ground truth, when only some have it);
    the reference is ``ground-truth`` when the dataset or one of its layers
    holds ground-truth saliency masks (boxes alone do not score a map),
    else ``segmentation``.
    """
    masks = ds.message_counts().get(GT_SALIENCY.name, 0)
    reference = "ground-truth" if masks else "segmentation"
    if ds.eval_split:
        return tuple(ds.eval_split), reference
    names = list(ds.names)
    if reference == "ground-truth":
        names = [
            f.name for f in ds.iter_frames(fields=("gt_saliency",)) if f.gt_saliency is not None
        ]
    return tuple(names[i] for i in spread_holdout(len(names), seed)), reference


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


def _routes(
    region: np.ndarray, positions_m: np.ndarray, usable: np.ndarray, max_step_m: float
) -> list[tuple[int, int]]:
    """Region pairs of consecutive frames less than ``max_step_m`` apart, most travelled first.

    Frames are in recording order: the camera went straight from one to the
    next, so their regions are connected whatever the views saw between them.
    """
    step = np.hypot(*np.diff(positions_m, axis=0).T) if len(region) > 1 else np.zeros(0)
    a, b = region[:-1], region[1:]
    ok = usable[:-1] & usable[1:] & (a != b) & (step <= max_step_m)
    pairs = Counter((int(min(x, y)), int(max(x, y))) for x, y in zip(a[ok], b[ok], strict=True))
    return [p for p, _ in sorted(pairs.items(), key=lambda kv: (-kv[1], kv[0]))]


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
    reference: str = "ground-truth",
    image_size: tuple[int, int] | None = None,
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
        reference: what the held-out frames are scored against (:data:`REFERENCES`).
        image_size: (width, height) of the frames (px).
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
        reference=reference,
        image_size=image_size,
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
    reference: str = "ground-truth",
    image_size: tuple[int, int] | None = None,
) -> Environment:
    """Regions and navigation graph from the grid and the views alone (PAPER.md 6).

    1. Regions: :class:`rliac_data.regions.RegionBuilder` grows them view by
       view (every frame, held-out ones included: the robot saw them).
    2. Each frame was taken in the region under its camera position (the
       nearest region cell when the camera is over no region cell).
    3. A region in which no training frame was taken (seen, e.g. through a
       door, but never stood in) is kept out of the graph: the semi-simulated
       robot can only stand where a frame was recorded, so such a region
       would offer the learner nothing and keep the R-MAX progress for ever.
       Its cells are ``unvisited``; a held-out frame taken in it is counted
       in the nearest kept region.
    4. Edges (:func:`~rliac_eval.exploration.navigation.navigation_graph`):
       shared borders (the paper's rule), then the grid's free space between
       regions of 4-adjacent proto-regions or within one, then consecutive
       frames less than a proto-region apart (the camera went between them),
       then the closest centroids for whatever is still apart; each edge
       names its rule.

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
        reference: what the held-out frames are scored against (:data:`REFERENCES`).
        image_size: (width, height) of the frames (px).
    """
    builder = RegionBuilder(grid, proto_size_m)
    for view in views:
        builder.update(view)
    if not builder.region_ids:
        msg = f"{name}: no frame sees a free cell of the grid, so there is no region"
        raise EvaluationError(msg)
    pos = np.asarray(positions_m, dtype=np.float64).reshape(-1, 2)
    cells = grid.world_to_cell(pos)
    seen = builder.labels_
    # The region each frame was taken in: the one under the camera, else the nearest.
    stood = regions_at(seen, cells)
    index = {n: i for i, n in enumerate(frame_names)}
    held = {index[n] for n in eval_names if n in index}
    learnt = sorted({int(stood[i]) for i in range(len(frame_names)) if i not in held})
    if not learnt:
        msg = f"{name}: every frame is held out, so no region holds a training frame"
        raise EvaluationError(msg)
    # Regions seen but never stood in (no training frame) stay out of the graph.
    kept = np.where(np.isin(seen, learnt), seen, -1)
    g = navigation_graph(
        kept,
        grid,
        builder.proto_cells,
        free=free_cells(grid),
        routes=_routes(stood, pos, np.isin(stood, learnt), proto_size_m),
        connect=True,
    )
    g, mapping = relabel_graph(g)
    labels = relabel(kept, mapping)
    frame_region = np.array([mapping.get(int(r), -1) for r in stood], dtype=np.int64)
    moved = frame_region < 0  # held-out frames of a region left out: the nearest kept region
    if moved.any():
        frame_region[moved] = regions_at(labels, cells[moved])
    n = g.number_of_nodes()
    region_frames, eval_frames = _split(frame_region, frame_names, eval_names, n)
    areas = _areas(frame_region, frame_area or [None] * len(frame_names), n)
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
        labels=labels.astype(np.int32),
        unvisited=(seen >= 0) & (kept < 0),
        source_hash=source_hash,
        reference=reference,
        image_size=image_size,
    )


def environment_from_dataset(
    path: str | Path | Sequence[str | Path],
    *,
    proto_size_m: float = 5.0,
    views: str = "depth",
    footprint_radius_m: float = 2.0,
    max_range_m: float = 3.0,
    stride_px: int | None = None,
    use_layout: bool = True,
    holdout_seed: int = 0,
) -> Environment:
    """An environment from a unified MCAP dataset (see the module docstring).

    The held-out frames are the dataset's eval split; a dataset without one
    (a recording converted alone) gets :func:`spread_holdout` frames. They are
    scored against the ground truth when the dataset (or a ground-truth layer
    among ``path``) has some, else against their depth segmentation
    (:attr:`Environment.reference`).

    Args:
        path: dataset file(s): a base file and its layers (ground truth,
            segmentation).
        proto_size_m: proto-region edge (m) when regions are built.
        views: ``"depth"`` (rays of the depth image from the pose) or
            ``"footprint"`` (a disc of ``footprint_radius_m`` around the camera).
        footprint_radius_m: footprint radius (m).
        max_range_m: depth beyond this is not used (m).
        stride_px: depth pixels cast as rays, one every ``stride_px`` (px);
            None scales it with the image width
            (:func:`rliac_data.regions.ray_stride_px`).
        use_layout: use the ``rliac.regions`` layout record when present.
        holdout_seed: seed of the held-out frames of a dataset without an eval split.
    """
    from rliac_data.mcap.reader import open_dataset

    with open_dataset(path) as ds:
        return _environment_of(
            ds,
            path,
            proto_size_m=proto_size_m,
            views=views,
            footprint_radius_m=footprint_radius_m,
            max_range_m=max_range_m,
            stride_px=stride_px,
            use_layout=use_layout,
            holdout_seed=holdout_seed,
        )


def _environment_of(
    ds: Any,
    path: Any,
    *,
    proto_size_m: float,
    views: str,
    footprint_radius_m: float,
    max_range_m: float,
    stride_px: int | None,
    use_layout: bool,
    holdout_seed: int,
) -> Environment:
    info = ds.info
    name = info.dataset_name
    names = tuple(ds.names)
    eval_names, reference = held_out(ds, holdout_seed)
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
        env = environment_from_layout(
            name,
            layout=layout,
            frame_names=names,
            positions_m=None if np.isnan(pos).all() else pos,
            eval_names=eval_names,
            frame_area=areas,
            grid=grid,
            source_hash=info.content_hash,
            reference=reference,
            image_size=ds.camera.size,
        )
    else:
        assert grid is not None
        env = environment_from_views(
            name,
            grid=grid,
            frame_names=names,
            positions_m=pos,
            views=masks,
            eval_names=eval_names,
            frame_area=areas,
            proto_size_m=proto_size_m,
            source_hash=info.content_hash,
            reference=reference,
            image_size=ds.camera.size,
        )
    return replace(env, ground_truth=info.ground_truth, ground_truth_hash=info.ground_truth_hash)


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
    "HOLDOUT_SHARE",
    "REFERENCES",
    "UNKNOWN_AREA",
    "Environment",
    "environment_from_dataset",
    "environment_from_layout",
    "environment_from_region_files",
    "environment_from_views",
    "held_out",
    "spread_holdout",
    "write_region_files",
]
