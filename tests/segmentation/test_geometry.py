"""Building blocks against independent references: voxels, planes, walls, normals, clusters."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from rliac_data.camera import Camera
from rliac_data.segmentation import Plane, SegmentationParams
from rliac_data.segmentation.cloud import Backprojector, euclidean_clusters, voxelize
from rliac_data.segmentation.plane import PlaneTracker, fit_plane, ransac_plane
from rliac_data.segmentation.walls import find_walls

coords = st.floats(-3.0, 3.0, allow_nan=False, width=32)


@settings(max_examples=40, deadline=None)
@given(points=arrays(np.float32, st.tuples(st.integers(1, 300), st.just(3)), elements=coords))
def test_voxelize_matches_numpy_unique(points: np.ndarray) -> None:
    leaf = 0.25
    grid = voxelize(points, leaf)
    cells = np.floor(points * np.float32(1.0 / leaf)).astype(np.int64)
    uniq, inverse, counts = np.unique(cells, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    assert len(grid) == len(uniq)
    # same partition of the points, same counts and centroids per voxel
    pairs = set(zip(grid.inverse.tolist(), inverse.tolist(), strict=True))
    assert len(pairs) == len(uniq)
    for ours, ref in pairs:
        assert grid.counts[ours] == counts[ref]
        expected = points[inverse == ref].astype(np.float64).mean(axis=0)
        assert np.allclose(grid.centroids[ours], expected, atol=1e-5)


def test_plane_orientation_and_fit_by_hand() -> None:
    plane = Plane.from_coefficients(0.0, 2.0, 0.0, -3.0)  # y = 1.5, camera (origin) below
    assert plane.normal == (0.0, -1.0, 0.0) and plane.offset_m == 1.5
    assert np.allclose(plane.heights(np.array([[0.0, 1.0, 2.0]], np.float32)), [0.5])
    rng = np.random.default_rng(1)
    xz = rng.uniform(-1, 1, (200, 2))
    pts = np.column_stack([xz[:, 0], 0.2 * xz[:, 0] - 0.1 * xz[:, 1] + 1.0, xz[:, 1]])
    fitted = fit_plane(pts)
    assert fitted is not None
    n = np.array([0.2, -1.0, -0.1]) / np.linalg.norm([0.2, -1.0, -0.1])
    assert np.isclose(abs(fitted.cos_to(n)), 1.0, atol=1e-9)
    assert np.allclose(fitted.heights(pts), 0.0, atol=1e-9)


def test_ransac_finds_the_plane_among_outliers() -> None:
    rng = np.random.default_rng(2)
    floor = np.column_stack([rng.uniform(-2, 2, 800), np.full(800, 1.0), rng.uniform(1, 4, 800)])
    floor[:, 1] += rng.normal(0, 0.005, 800)
    clutter = rng.uniform([-2, -1, 1], [2, 0.8, 4], (300, 3))
    found = ransac_plane(np.vstack([floor, clutter]), 0.05, 200, 0)
    assert found is not None
    plane, inliers = found
    assert plane.cos_to(np.array([0.0, -1.0, 0.0])) > 0.999
    assert abs(plane.offset_m - 1.0) < 0.02
    assert np.count_nonzero(inliers < 800) >= 780


def test_walls_are_found_perpendicular_and_sized() -> None:
    rng = np.random.default_rng(3)
    floor = Plane.from_coefficients(0.0, -1.0, 0.0, 1.0)  # y = 1 (1 m below the camera)
    wall = np.column_stack(
        [rng.uniform(-1.5, 1.5, 1500), rng.uniform(-1.0, 1.0, 1500), np.full(1500, 3.0)]
    )
    small = np.column_stack(
        [np.full(300, 1.0), rng.uniform(0.5, 1.0, 300), rng.uniform(1.5, 1.9, 300)]
    )
    params = SegmentationParams.profile("floor")
    walls = find_walls(np.vstack([wall, small]), floor, params)
    assert len(walls) == 1
    (w,) = walls
    assert abs(w.plane.cos_to(np.array([0.0, 0.0, 1.0]))) > 0.999
    assert abs(w.plane.offset_m - 3.0) < 0.01
    assert w.diagonal_m > 3.0
    assert w.contains(
        np.array([[0.0, 0.0, 2.95], [0.0, 0.0, 2.5], [5.0, 0.0, 3.0]]), 0.1
    ).tolist() == [
        True,
        False,
        False,
    ]


def test_surface_normals_of_a_tilted_plane() -> None:
    camera = Camera.kinect(160, 120)
    n = np.array([0.0, -0.94, -0.342])
    n /= np.linalg.norm(n)
    rays = camera.backproject(np.ones((120, 160)))
    t = -1.0 / (rays @ n)  # ray depth to the plane n.p + 1 = 0
    depth = np.where(t > 0, t, 0).astype(np.float32)
    depth[depth > 5] = 0
    points, normals = Backprojector(camera).surface_normals(depth, depth > 0, 2, 2)
    assert len(points) > 500
    cos = np.abs(normals @ n)
    # exact inside; the smoothing is one-sided next to the 5 m cut-off
    assert np.mean(cos > 0.9999) > 0.9
    assert cos.min() > 0.99
    assert np.abs(points @ n + 1.0).max() < 3e-3  # smoothing a convex z(u, v): mm bias


@settings(max_examples=25, deadline=None)
@given(
    points=arrays(
        np.float64,
        st.tuples(st.integers(1, 120), st.just(3)),
        elements=st.floats(0.0, 1.0, allow_nan=False),
    )
)
def test_euclidean_clusters_are_the_components_of_the_distance_graph(points: np.ndarray) -> None:
    eps = 0.15
    gaps = np.linalg.norm(points[:, None] - points[None], axis=-1)
    # a gap of exactly eps is on the boundary of both definitions (open3d and scipy
    # round differently there): not what this property is about
    assume(not np.any(np.abs(gaps - eps) < 1e-9))
    labels = euclidean_clusters(points, eps)
    pairs = cKDTree(points).query_pairs(eps, output_type="ndarray")
    graph = np.zeros((len(points), len(points)), dtype=bool)
    graph[pairs[:, 0], pairs[:, 1]] = True
    _, reference = connected_components(graph, directed=False)
    # same partition up to renaming
    assert len(set(zip(labels.tolist(), reference.tolist(), strict=True))) == len(set(labels))
    assert len(set(labels)) == len(set(reference))


def test_tracker_keeps_the_table_over_the_floor_and_never_takes_a_wall() -> None:
    rng = np.random.default_rng(4)
    up = np.array([0.0, -1.0, 0.0])

    def horizontal(y: float, n: int) -> np.ndarray:
        return np.column_stack([rng.uniform(-1, 1, n), np.full(n, y), rng.uniform(1, 3, n)])

    floor, table = horizontal(1.4, 3000), horizontal(0.7, 1500)
    wall = np.column_stack(
        [rng.uniform(-1, 1, 4000), rng.uniform(-1, 1.4, 4000), np.full(4000, 3.0)]
    )
    grid = np.vstack([floor, table, wall]).astype(np.float32)
    normals = np.vstack([np.tile(up, (4500, 1)), np.tile([0.0, 0.0, -1.0], (4000, 1))]).astype(
        np.float32
    )
    params = SegmentationParams.profile("tabletop")
    tracker = PlaneTracker(params)
    plane, warnings = tracker.update(grid, grid, 1000, up, (grid, normals, 1))
    assert warnings == [] and plane is not None
    assert abs(plane.offset_m - 0.7) < 0.01  # the table, not the larger floor
    # a frame of only the wall: no plane, and the table is kept for the next frame
    only_wall = wall.astype(np.float32)
    plane, warnings = tracker.update(only_wall, only_wall, 1000, up, (only_wall, normals[4500:], 1))
    assert plane is None and "no major plane found" in warnings
    assert tracker.plane_ is not None and abs(tracker.plane_.offset_m - 0.7) < 0.01


def test_coplanar_pieces_far_apart_are_not_one_wall() -> None:
    rng = np.random.default_rng(5)
    floor = Plane.from_coefficients(0.0, -1.0, 0.0, 1.0)

    def patch(x0: float) -> np.ndarray:  # 0.6 x 0.6 m, vertical, at z = 2 m
        n = 400
        return np.column_stack(
            [rng.uniform(x0, x0 + 0.6, n), rng.uniform(0.0, 0.6, n), np.full(n, 2.0)]
        )

    params = SegmentationParams.profile("floor")
    # together they span 2.6 m (a "wall" by extent), but they are two objects
    assert find_walls(np.vstack([patch(-1.3), patch(0.7)]), floor, params) == ()


def test_ransac_is_reproducible() -> None:
    rng = np.random.default_rng(6)
    pts = np.vstack([rng.uniform(-1, 1, (500, 3)), rng.uniform(-1, 1, (500, 3)) * [1, 0, 1]])
    a = ransac_plane(pts, 0.02, 200, 7)
    b = ransac_plane(pts.copy(), 0.02, 200, 7)
    assert a is not None and b is not None
    assert a[0] == b[0] and np.array_equal(a[1], b[1])
    assert abs(a[0].cos_to(np.array([0.0, 1.0, 0.0]))) > 0.99
