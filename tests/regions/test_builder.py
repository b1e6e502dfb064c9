from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from rliac_data.camera import Camera
from rliac_data.grid import OccupancyGrid
from rliac_data.regions import RegionBuilder, footprint_cells, visible_free_cells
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
