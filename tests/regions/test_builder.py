"""The grid region builder: proto-regions, views, borders, frame assignment (PAPER.md 6)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from rliac_data.camera import Camera
from rliac_data.errors import DatasetError
from rliac_data.grid import OccupancyGrid
from rliac_data.regions import (
    EdgeSet,
    RegionBuilder,
    border_candidates,
    cell_centroids,
    footprint_cells,
    free_cells,
    free_space_candidates,
    join_borders,
    ray_stride_px,
    regions_at,
    relabel,
    visible_free_cells,
)
from rliac_eval.exploration.navigation import navigation_graph


def free_grid(h: int, w: int, res: float = 1.0) -> OccupancyGrid:
    return OccupancyGrid(np.zeros((h, w), dtype=np.int8), res)


def box(shape: tuple[int, int], r0: int, r1: int, c0: int, c1: int) -> np.ndarray:
    m = np.zeros(shape, dtype=bool)
    m[r0:r1, c0:c1] = True
    return m


def test_create_then_extend_keeps_one_region() -> None:
    b = RegionBuilder(free_grid(10, 10), proto_size_m=5.0)
    b.update(box((10, 10), 0, 2, 0, 2))
    assert b.region_ids == (0,)
    b.update(box((10, 10), 1, 4, 1, 4))  # overlaps region 0: extend
    assert b.region_ids == (0,)
    assert (b.labels_[:4, :4] >= 0).sum() == 4 + 9 - 1
    # a view touching it (cell (3, 4) shares an edge with (3, 3)): extend
    b.update(box((10, 10), 3, 4, 4, 5))
    assert b.region_ids == (0,)
    # a view that does not meet it, in the same proto-region: a new region
    b.update(box((10, 10), 0, 1, 4, 5))
    assert b.region_ids == (0, 1)
    assert b.labels_[0, 4] == 1 and b.labels_[3, 4] == 0


def test_separate_views_create_then_a_bridge_merges() -> None:
    b = RegionBuilder(free_grid(10, 10), proto_size_m=5.0)
    b.update(box((10, 10), 0, 1, 0, 1))
    b.update(box((10, 10), 4, 5, 4, 5))
    assert b.region_ids == (0, 1)
    bridge = box((10, 10), 0, 5, 2, 3) | box((10, 10), 0, 1, 0, 3) | box((10, 10), 4, 5, 2, 5)
    b.update(bridge)
    # both old regions are met by one component: merged into a new id, old ids gone
    assert b.region_ids == (2,)
    assert ((b.labels_ == 2) == bridge).all()


def test_view_across_proto_regions_splits_by_proto() -> None:
    b = RegionBuilder(free_grid(10, 10), proto_size_m=5.0)
    b.update(box((10, 10), 3, 7, 3, 7))  # covers 4 proto-regions
    assert len(b.region_ids) == 4
    g = navigation_graph(b.labels_, b.grid, b.proto_cells)
    assert g.number_of_edges() == 4  # a square: each region has 2 neighbours
    for u, v, d in g.edges(data=True):
        assert np.isclose(d["weight"], np.hypot(*np.subtract(g.nodes[u]["pos"], g.nodes[v]["pos"])))


def test_wall_splits_a_proto_region() -> None:
    data = np.zeros((10, 10), dtype=np.int8)
    data[:, 2] = 100  # a wall through proto-regions (0, 0) and (1, 0)
    b = RegionBuilder(OccupancyGrid(data, 1.0), proto_size_m=5.0)
    b.update(np.ones((10, 10), dtype=bool))
    labels = b.labels_
    left, right = labels[0, 0], labels[0, 4]
    assert left != right and left >= 0 and right >= 0
    assert (labels[:, 2] == -1).all()
    # 2 regions per proto-region column on the left, 1 proto-region to the right, 2 rows
    assert len(b.region_ids) == 2 * 2 + 2
    g = navigation_graph(b.labels_, b.grid, b.proto_cells)
    assert not g.has_edge(left, right)  # the wall separates them: no shared border


def test_graph_keeps_one_neighbour_per_direction() -> None:
    # proto-region (0, 0) holds one region; above it, a wall splits proto (1, 0) in two
    data = np.zeros((10, 5), dtype=np.int8)
    data[5:, 2] = 100
    b = RegionBuilder(OccupancyGrid(data, 1.0), proto_size_m=5.0)
    b.update(np.ones((10, 5), dtype=bool))
    g = navigation_graph(b.labels_, b.grid, b.proto_cells)
    bottom = int(b.labels_[0, 0])
    assert len(b.region_ids) == 3
    assert g.degree[bottom] == 1  # two regions above, only one "up" neighbour kept
    (other,) = g.neighbors(bottom)
    assert other == b.labels_[9, 0] or other == b.labels_[9, 4]
    # the longer shared border wins: left part spans columns 0-1, right part 3-4 (equal): tie by id
    assert g.edges[bottom, other]["moves"][bottom] == "up"


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(0, 19), st.integers(0, 19), st.integers(1, 8)),
        min_size=1,
        max_size=12,
    ),
    st.integers(0, 3),
)
def test_region_invariants_on_random_views(
    views: list[tuple[int, int, int]], wall_seed: int
) -> None:
    rng = np.random.default_rng(wall_seed)
    data = np.where(rng.random((20, 20)) < 0.15, 100, 0).astype(np.int8)
    grid = OccupancyGrid(data, 0.5)
    b = RegionBuilder(grid, proto_size_m=2.5)  # 5-cell proto-regions
    for r, c, s in views:
        b.update(box((20, 20), r, r + s, c, c + s))
    labels = b.labels_
    assert (labels[data == 100] == -1).all()
    for rid in b.region_ids:
        cells = labels == rid
        rows, cols = np.nonzero(cells)
        assert len(set(rows // 5)) == 1 and len(set(cols // 5)) == 1  # inside one proto-region
        assert ndimage.label(cells)[1] == 1  # connected
    g = navigation_graph(b.labels_, b.grid, b.proto_cells)
    assert max((d for _, d in g.degree), default=0) <= 4
    for node in g.nodes:
        moves = [g.edges[node, o]["moves"][node] for o in g.neighbors(node)]
        assert len(moves) == len(set(moves))


def test_visible_free_cells_stop_at_walls() -> None:
    data = np.zeros((40, 40), dtype=np.int8)
    data[:, 30] = 100  # wall at x = 3.0-3.1 m
    grid = OccupancyGrid(data, 0.1)
    cam = Camera.kinect(80, 60)
    # camera at (0.5, 2.0, 0.5) looking along +x (optical z -> map x, optical x -> map -y, y -> -z)
    pose = np.eye(4)
    pose[:3, :3] = np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]], dtype=float)
    pose[:3, 3] = [0.5, 2.0, 0.5]
    depth = np.full((60, 80), 2.0)
    seen = visible_free_cells(grid, depth, cam, pose, max_range_m=4.0, stride_px=4)
    assert seen.any()
    cols = np.nonzero(seen)[1]
    assert cols.max() < 30 and cols.min() >= 5
    assert not seen[data == 100].any()


def test_footprint_excludes_cells_behind_a_wall() -> None:
    data = np.zeros((20, 20), dtype=np.int8)
    data[:, 10] = 100
    grid = OccupancyGrid(data, 0.1)
    m = footprint_cells(grid, np.array([0.85, 1.0]), 0.5)
    assert m.any() and not m[:, 10:].any()


def _components_per_proto(free: np.ndarray, p: int) -> np.ndarray:
    """Reference static cut: scipy's 4-connected components of each p x p block, -1 elsewhere."""
    out = np.full(free.shape, -1, dtype=np.int64)
    n = 0
    for r0 in range(0, free.shape[0], p):
        for c0 in range(0, free.shape[1], p):
            lab, k = ndimage.label(free[r0 : r0 + p, c0 : c0 + p])
            out[r0 : r0 + p, c0 : c0 + p] = np.where(lab > 0, lab - 1 + n, -1)
            n += k
    return out


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([3, 4, 5]), st.integers(7, 23), st.integers(7, 23))
def test_one_view_of_the_whole_floor_gives_the_parts_of_each_proto_region(
    seed: int, p: int, h: int, w: int
) -> None:
    rng = np.random.default_rng(seed)
    data = np.where(rng.random((h, w)) < 0.3, 100, 0).astype(np.int8)
    data[rng.random((h, w)) < 0.05] = -1  # unknown cells are not free either
    grid = OccupancyGrid(data, 1.0)
    b = RegionBuilder(grid, proto_size_m=float(p))
    b.update(free_cells(grid))
    # the same cells, the same ids (numbered proto by proto in row-major order, as scipy does)
    assert np.array_equal(b.labels_, _components_per_proto(free_cells(grid), p))


def _brute_force_borders(labels: np.ndarray, p: int) -> dict[tuple[int, int, str], int]:
    out: dict[tuple[int, int, str], int] = {}
    h, w = labels.shape
    for r in range(h):
        for c in range(w):
            for dr, dc, d in ((0, 1, "right"), (1, 0, "up")):
                rr, cc = r + dr, c + dc
                if rr >= h or cc >= w or (r // p, c // p) == (rr // p, cc // p):
                    continue
                a, b = int(labels[r, c]), int(labels[rr, cc])
                if a >= 0 and b >= 0 and a != b:
                    out[(a, b, d)] = out.get((a, b, d), 0) + 1
    return out


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([2, 3, 5]))
def test_border_candidates_count_shared_cell_edges_across_proto_borders(seed: int, p: int) -> None:
    rng = np.random.default_rng(seed)
    data = np.where(rng.random((14, 17)) < 0.25, 100, 0).astype(np.int8)
    grid = OccupancyGrid(data, 1.0)
    b = RegionBuilder(grid, proto_size_m=float(p))
    b.update(free_cells(grid))
    found = border_candidates(b.labels_, p)
    assert {(a, c, d): n for a, c, d, n in found} == _brute_force_borders(b.labels_, p)
    assert [(-n, a, c) for a, c, _, n in found] == sorted((-n, a, c) for a, c, _, n in found)


def test_join_borders_gives_each_direction_to_the_longest_border() -> None:
    # 10 x 5 cells, 5-cell protos: region 0 below; above, a wall at column 1 leaves
    # region 1 (1 cell wide) and region 2 (3 cells wide) side by side.
    labels = np.full((10, 5), -1)
    labels[:5, :] = 0
    labels[5:, 0] = 1
    labels[5:, 2:] = 2
    assert border_candidates(labels, 5) == [(0, 2, "up", 3), (0, 1, "up", 1)]
    edges = EdgeSet({0: (2.5, 2.5), 1: (0.5, 7.5), 2: (3.5, 7.5)})
    assert join_borders(edges, labels, 5) == [(0, 2, "up", 3)]
    assert edges.edges() == ((0, 2, "up"), (2, 0, "down"))


def test_cell_centroids_are_the_mean_cell_centres() -> None:
    labels = np.full((4, 6), -1)
    labels[0, 0:2] = 7  # cells (0, 0) and (0, 1)
    labels[3, 5] = 2
    grid = OccupancyGrid(np.zeros((4, 6), np.int8), 0.5, origin_x_m=10.0, origin_y_m=-1.0)
    centroids, counts = cell_centroids(labels, grid)
    assert counts == {2: 1, 7: 2}
    assert centroids[7] == pytest.approx((10.5, -0.75))
    assert centroids[2] == pytest.approx((12.75, 0.75))
    assert cell_centroids(np.full((2, 2), -1), grid) == ({}, {})


def test_regions_at_takes_the_region_under_else_the_nearest() -> None:
    labels = np.full((5, 9), -1)
    labels[:, :2] = 0
    labels[:, 7:] = 1
    cells = np.array([[2, 1], [2, 3], [2, 5], [0, -4], [9, 40]])
    assert regions_at(labels, cells).tolist() == [0, 0, 1, 0, 1]
    with pytest.raises(DatasetError, match="no"):
        regions_at(np.full((3, 3), -1), np.array([[0, 0]]))


def test_relabel_renames_and_drops_ids() -> None:
    labels = np.array([[-1, 4, 4], [9, 0, -1]])
    assert relabel(labels, {4: 0, 0: 1}).tolist() == [[-1, 0, 0], [-1, 1, -1]]


def test_ray_stride_keeps_one_ray_fan_whatever_the_resolution() -> None:
    assert [ray_stride_px(w) for w in (640, 320, 240, 160, 64)] == [4, 2, 2, 1, 1]
    data = np.zeros((80, 80), dtype=np.int8)
    grid = OccupancyGrid(data, 0.05)
    pose = np.eye(4)  # looking along +x from (0.5, 2.0), 1 m high, tilted down 30 degrees
    tilt = np.deg2rad(30.0)
    forward, down = np.array([np.cos(tilt), 0.0, -np.sin(tilt)]), np.array([0.0, 0.0, -1.0])
    down = down - (down @ forward) * forward
    down /= np.linalg.norm(down)
    pose[:3, :3] = np.stack([np.cross(down, forward), down, forward], axis=1)
    pose[:3, 3] = [0.5, 2.0, 1.0]

    def floor_depth(cam: Camera) -> np.ndarray:
        # depth (m) along the optical axis of the floor z = 0 seen by each pixel
        u, v = np.meshgrid(np.arange(cam.width), np.arange(cam.height))
        rays = np.stack([(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, np.ones(u.shape)], -1)
        dz = rays @ pose[:3, :3].T[:, 2]
        return np.where(dz < 0, -pose[2, 3] / np.minimum(dz, -1e-9), 0.0)

    full = visible_free_cells(grid, floor_depth(Camera.kinect(640, 480)), Camera.kinect(), pose)
    small_cam = Camera.kinect(160, 120)
    small = visible_free_cells(grid, floor_depth(small_cam), small_cam, pose)
    fixed = visible_free_cells(grid, floor_depth(small_cam), small_cam, pose, stride_px=4)

    def iou(a: np.ndarray, b: np.ndarray) -> float:
        return float((a & b).sum() / (a | b).sum())

    # The scaled stride sees at 160x120 what 640x480 sees, in one piece; the old fixed
    # 4 px left a sparse fan of rays whose cells fall apart (4-connectivity, as the
    # region builder cuts them) into many would-be regions.
    assert iou(small, full) > 0.95
    assert ndimage.label(full)[1] == ndimage.label(small)[1] == 1
    assert ndimage.label(fixed)[1] > 10


def _brute_force_free_space(
    labels: np.ndarray, free: np.ndarray, p: int
) -> tuple[dict[tuple[int, int, str], int], set[tuple[int, int]]]:
    """networkx on the free cells of every (pair of) proto-region(s): an independent reference."""
    import networkx as nx

    h, w = labels.shape
    protos = {(r // p, c // p) for r, c in zip(*np.nonzero(labels >= 0), strict=True)}

    def cells_of(blocks: set[tuple[int, int]]) -> nx.Graph:
        g = nx.Graph()
        for r in range(h):
            for c in range(w):
                if free[r, c] and (r // p, c // p) in blocks:
                    g.add_node((r, c))
                    for rr, cc in ((r + 1, c), (r, c + 1)):
                        if rr < h and cc < w and free[rr, cc] and (rr // p, cc // p) in blocks:
                            g.add_edge((r, c), (rr, cc))
        return g

    across: dict[tuple[int, int, str], int] = {}
    inside: set[tuple[int, int]] = set()
    for pr, pc in protos:
        for comp in nx.connected_components(cells_of({(pr, pc)})):
            ids = sorted({int(labels[c]) for c in comp if labels[c] >= 0})
            inside |= {(a, b) for i, a in enumerate(ids) for b in ids[i + 1 :]}
        for d, q in (("right", (pr, pc + 1)), ("up", (pr + 1, pc))):
            if q not in protos:
                continue
            for comp in nx.connected_components(cells_of({(pr, pc), q})):
                mine = {
                    int(labels[c])
                    for c in comp
                    if labels[c] >= 0 and (c[0] // p, c[1] // p) == (pr, pc)
                }
                theirs = {
                    int(labels[c]) for c in comp if labels[c] >= 0 and (c[0] // p, c[1] // p) == q
                }
                step = (0, 1) if d == "right" else (1, 0)
                width = sum(
                    1
                    for c in comp
                    if (c[0] // p, c[1] // p) == (pr, pc)
                    and (c[0] + step[0], c[1] + step[1]) in comp
                    and ((c[0] + step[0]) // p, (c[1] + step[1]) // p) == q
                )
                for a in mine:
                    for b in theirs:
                        across[(a, b, d)] = max(across.get((a, b, d), 0), width)
    return across, inside


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([3, 4, 5]))
def test_free_space_candidates_match_a_networkx_reference(seed: int, p: int) -> None:
    rng = np.random.default_rng(seed)
    data = np.where(rng.random((13, 16)) < 0.25, 100, 0).astype(np.int8)
    grid = OccupancyGrid(data, 1.0)
    b = RegionBuilder(grid, proto_size_m=float(p))
    for _ in range(6):  # partial views: regions hold only some free cells
        r, c, s = rng.integers(0, 13), rng.integers(0, 16), rng.integers(1, 5)
        b.update(box((13, 16), r, r + s, c, c + s))
    found = free_space_candidates(b.labels_, free_cells(grid), p)
    across, inside = _brute_force_free_space(b.labels_, free_cells(grid), p)
    assert {(a, c, d): n for a, c, d, n in found if d is not None} == across
    assert {(a, c) for a, c, d, _ in found if d is None} == inside
    assert all(n > 0 for *_, d, n in found if d is not None)


def test_free_space_joins_regions_the_views_left_apart_but_not_through_a_wall() -> None:
    # 5 x 10 cells, 5-cell protos side by side; the views saw columns 0-2 and 7-9 only.
    grid = free_grid(5, 10)
    labels = np.full((5, 10), -1)
    labels[:, :3] = 0
    labels[1:4, 7:] = 1
    assert border_candidates(labels, 5) == []  # no shared border: the paper's rule joins nothing
    assert free_space_candidates(labels, free_cells(grid), 5) == [(0, 1, "right", 5)]
    walled = grid.data.copy()
    walled[:, 5] = 100
    walled[2, 5] = 0  # a one-cell door
    assert free_space_candidates(labels, free_cells(OccupancyGrid(walled, 1.0)), 5) == [
        (0, 1, "right", 1)
    ]
    walled[2, 5] = 100
    assert free_space_candidates(labels, free_cells(OccupancyGrid(walled, 1.0)), 5) == []
    # two regions of one proto-region joined by unseen free cells: direction left to the centroids
    one = np.full((5, 5), -1)
    one[:, 0] = 3
    one[:, 4] = 4
    assert free_space_candidates(one, free_cells(free_grid(5, 5)), 5) == [(3, 4, None, 0)]
