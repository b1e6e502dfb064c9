"""Occupancy grid of the floor plan and the region layouts."""

from __future__ import annotations

import numpy as np
import pytest

from rliac_data.grid import FREE, OCCUPIED, UNKNOWN
from rliac_data.regions import OPPOSITE, RegionLayout
from rliac_data.synth import BUILDINGS, OBJECT, SyntheticBuilding, generate
from rliac_data.synth.labels import DISTRACTOR


@pytest.mark.parametrize("name", BUILDINGS)
def test_grid_walls_occupied_trajectory_free(name: str) -> None:
    b = generate(name, frames=150, seed=2, size=(32, 24))
    g = b.grid
    assert set(np.unique(g.data)) == {UNKNOWN, FREE, OCCUPIED}
    for w in b.layout.plan.wall_rects():
        xs = np.arange(w.x0 + 0.025, w.x1, 0.05)
        ys = np.arange(w.y0 + 0.025, w.y1, 0.05)
        xy = np.array(
            [(x, y) for x in xs[:: max(1, len(xs) // 5)] for y in ys[:: max(1, len(ys) // 5)]]
        )
        rc = g.world_to_cell(xy)
        assert (g.data[rc[:, 0], rc[:, 1]] == OCCUPIED).all()
    for s in b.sequences:
        rc = g.world_to_cell(s.positions_xy)
        assert g.contains(rc).all()
        assert (g.data[rc[:, 0], rc[:, 1]] == FREE).all(), s.name


def test_rendered_walls_match_the_grid(office: SyntheticBuilding) -> None:
    """Wall pixels back-projected into the map fall on occupied cells."""
    from rliac_data.synth import WALL

    g = office.grid
    checked = 0
    for i in range(0, len(office.sequences[0]), 15):
        v = office.sequences[0].view(i)
        pts = office.camera.backproject(v.depth_true_m)[(v.semantic == WALL) & (v.depth_true_m > 0)]
        if len(pts) == 0:
            continue
        pose = v.frame.pose_map_camera
        pm = pts @ pose[:3, :3].T + pose[:3, 3]
        pm = pm[(pm[:, 2] > 0.1) & (pm[:, 2] < 2.0)]  # below lintels
        # Step 2 cm back along the surface normal is unknown here; accept the cell or a neighbour.
        rc = g.world_to_cell(pm[:, :2])
        near = np.zeros(len(rc), bool)
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                r = np.clip(rc[:, 0] + dr, 0, g.height - 1)
                c = np.clip(rc[:, 1] + dc, 0, g.width - 1)
                near |= g.data[r, c] == OCCUPIED
        assert near.mean() > 0.99
        checked += 1
    assert checked > 3


def _check_layout(b: SyntheticBuilding) -> RegionLayout:
    r = b.regions
    assert r is not None
    names = {n for s in b.sequences for n in s.frame_names}
    assert set(r.frame_region) == names
    assert set(r.frame_region.values()) == set(r.region_area) == set(r.centroids_m)
    for region in r.regions:
        nb = r.neighbours(region)
        assert len(nb) <= 4
        for d, other in nb.items():
            assert r.neighbours(other)[OPPOSITE[d]] == region
    assert len({(a, b_) for a, b_, _ in r.edges}) == len(r.edges)
    # Connected graph.
    import networkx as nx

    graph = nx.Graph([(a, b_) for a, b_, _ in r.edges])
    graph.add_nodes_from(r.regions)
    assert nx.is_connected(graph)
    assert RegionLayout.from_json(r.to_json()).to_json() == r.to_json()
    return r


def test_short_corridor_layout(short_corridor: SyntheticBuilding) -> None:
    r = _check_layout(short_corridor)
    areas = list(r.region_area.values())
    assert areas.count("corridor") == 3
    rooms = [a for a in set(areas) if a != "corridor"]
    assert len(rooms) == 5
    for room in rooms:
        assert 5 <= areas.count(room) <= 6


def test_long_corridor_layout_is_about_half_corridor() -> None:
    b = generate("long-corridor", frames=300, seed=0, size=(32, 24))
    r = _check_layout(b)
    areas = list(r.region_area.values())
    assert 0.35 <= areas.count("corridor") / len(areas) <= 0.55
    assert len(set(areas)) == 9


def test_room_and_office_layouts(room: SyntheticBuilding, office: SyntheticBuilding) -> None:
    assert len(_check_layout(room).regions) in (5, 6)
    r = _check_layout(office)
    assert len(r.regions) >= 10
    assert set(r.region_area.values()) == {"lab", "office", "corridor", "hall"}


def test_office_regions_are_the_floor_parts_of_each_proto_region(
    office: SyntheticBuilding,
) -> None:
    """Reference: scipy's components of the free floor in every 5 m block, frames by first use."""
    from scipy import ndimage

    from rliac_data.synth.layouts import REGION_SIZE_M
    from rliac_data.synth.plans import RESOLUTION_M

    free, _, _ = office.layout.plan.rasters()
    p = round(REGION_SIZE_M / RESOLUTION_M)
    part = np.zeros(free.shape, dtype=np.int64)
    n = 0
    for r0 in range(0, free.shape[0], p):
        for c0 in range(0, free.shape[1], p):
            lab, k = ndimage.label(free[r0 : r0 + p, c0 : c0 + p])
            part[r0 : r0 + p, c0 : c0 + p] = np.where(lab > 0, lab + n, 0)
            n += k
    g = office.grid
    assert office.regions is not None
    got = office.regions.frame_region
    part_region: dict[int, int] = {}
    first: dict[int, int] = {}
    for s in office.sequences:
        rc = g.world_to_cell(s.positions_xy)
        for name, (r, c) in zip(s.frame_names, rc, strict=True):
            assert part[r, c] > 0  # every frame stands on the free floor
            # a floor part lies in one region (slivers join a neighbour, never split)
            assert part_region.setdefault(int(part[r, c]), got[name]) == got[name]
            first.setdefault(got[name], len(first))
    assert all(first[k] == k for k in first)  # numbered by first use
    assert len(set(part_region.values())) < len(part_region)  # 120 frames: slivers merged


@pytest.mark.parametrize("seed", [0, 2, 4])
def test_office_regions_hold_enough_training_frames(seed: int) -> None:
    """At the default 4000 frames every region has 25 training frames (issue 22); seeds 2 and
    4 had slivers of 14 and 4 the tour only crossed."""
    from collections import Counter

    from rliac_data.synth.building import MIN_REGION_TRAIN_FRAMES

    b = generate("office", seed=seed, size=(32, 24))
    assert b.frame_count == 4000 and b.regions is not None
    held_out = set(b.eval_split)
    train = Counter(r for n, r in b.regions.frame_region.items() if n not in held_out)
    assert min(train.values()) >= MIN_REGION_TRAIN_FRAMES == 25
    assert len(train) >= 25  # still the 5 m cut, not a few big regions
    assert set(b.regions.region_area.values()) == {"lab", "office", "corridor", "hall"}


def test_corridor_regions_hold_no_salient_pixels(short_corridor: SyntheticBuilding) -> None:
    b = short_corridor
    r = b.regions
    assert r is not None
    corridor = {k for k, a in r.region_area.items() if a == "corridor"}
    seen = 0
    for s in b.sequences:
        for i, name in enumerate(s.frame_names):
            if r.frame_region[name] in corridor:
                v = s.view(i)
                assert v.region in corridor
                assert not (v.semantic == OBJECT).any()
                assert not (v.frame.gt_saliency == 255).any()
                assert not v.frame.gt_boxes
                seen += 1
    assert seen >= 3


def test_scene_points_of_a_room(room: SyntheticBuilding) -> None:
    pts, colors, labels = room.scene_points("desk_1", spacing_m=0.03)
    assert pts.dtype == np.float64 and pts.shape[1] == 3
    assert colors.dtype == np.uint8 and colors.shape == pts.shape
    assert labels.dtype == np.int32 and labels.shape == (len(pts),)
    rect = room.layout.plan.rooms[0].rect
    assert (pts[:, 0] > rect.x0 - 0.16).all() and (pts[:, 0] < rect.x1 + 0.16).all()
    salient = {o.instance for o in room.objects if o.salient}
    assert salient <= set(np.unique(labels).tolist())
    for o in room.objects:
        if o.salient:
            p = pts[labels == o.instance]
            lo = np.array(o.center_m) - np.array(o.size_m) / 2 - 1e-4
            hi = np.array(o.center_m) + np.array(o.size_m) / 2 + 1e-4
            assert ((p >= lo) & (p <= hi)).all()
    assert len(pts) == len(room.scene_points("desk_1", spacing_m=0.03)[0])


def test_scene_points_refuse_a_cloud_too_large(office: SyntheticBuilding) -> None:
    from rliac_data.errors import DatasetError

    with pytest.raises(DatasetError, match="expected a spacing of at least"):
        office.scene_points("ensta", spacing_m=0.005)
    pts, _, labels = office.scene_points("ensta", spacing_m=0.2)
    assert len(pts) > 10_000 and (labels > 0).any()


@pytest.mark.parametrize("name", BUILDINGS)
def test_every_wall_distractor_has_a_wall_behind_it(name: str) -> None:
    # where two corridors meet, the open side of one has no wall: a socket
    # plate or a poster placed there hung in the air, and the segmentation
    # found it as an object standing 0.3 m above the floor (issue 22)
    b = generate(name, frames=150, seed=29, size=(32, 24))
    plan = b.layout.plan
    flat = [
        o
        for o in b.objects
        if o.semantic == DISTRACTOR and min(o.size_m[:2]) <= 0.03 and o.center_m[2] > 0.1
    ]
    assert flat
    for o in flat:
        axis = int(np.argmin(o.size_m[:2]))
        behind = np.array([o.center_m[:2], o.center_m[:2]], dtype=float)
        behind[0, axis] -= 0.05
        behind[1, axis] += 0.05
        assert plan.is_wall(behind).any(), (o.label, o.center_m)


def test_wall_behind_a_corridor_side_is_false_where_it_opens() -> None:
    b = generate("long-corridor", frames=150, seed=29, size=(32, 24))
    plan = b.layout.plan
    a = plan.rooms[0].rect  # the first corridor; the second starts at its east end
    assert plan.wall_behind(a, 2, a.x0 + 1.0, a.x0 + 3.0)  # its south wall
    assert not plan.wall_behind(a, 3, a.x1 - 1.0, a.x1 - 0.2)  # opens north onto the second
    assert not plan.wall_behind(a, 3, a.x1 - 3.0, a.x1 - 0.2)  # partly open: not a wall
