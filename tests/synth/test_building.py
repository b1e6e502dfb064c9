"""The building contract: names, counts, stamps, eval split, determinism."""

from __future__ import annotations

import re

import numpy as np
import pytest

from rliac_data.errors import DatasetError
from rliac_data.synth import BUILDINGS, FRAME_PERIOD_NS, SyntheticBuilding, generate

SIZE = (160, 120)


@pytest.mark.parametrize("name", BUILDINGS)
def test_frame_count_is_exact_and_names_follow_the_convention(name: str) -> None:
    b = generate(name, frames=123, seed=3, size=SIZE)
    assert b.frame_count == 123 == sum(len(s) for s in b.sequences)
    assert b.building == name
    names = [n for s in b.sequences for n in s.frame_names]
    assert len(set(names)) == 123
    for s in b.sequences:
        for i, n in enumerate(s.frame_names):
            assert n == f"{s.name}/{s.name}_{i}"
    assert b.profile == ("floor" if name == "office" else "tabletop")
    assert b.grid.resolution_m == pytest.approx(0.05)


def test_stamps_are_5hz_and_increase_over_sequences(short_corridor: SyntheticBuilding) -> None:
    stamps = np.array([t for s in short_corridor.sequences for t in s.stamps_ns])
    assert (np.diff(stamps) > 0).all()
    for s in short_corridor.sequences:
        assert set(np.diff(s.stamps_ns)) == {FRAME_PERIOD_NS}
        assert all(isinstance(t, int) for t in s.stamps_ns)


def test_eval_split_is_a_tenth_spread_over_every_sequence(
    short_corridor: SyntheticBuilding,
) -> None:
    b = short_corridor
    split = set(b.eval_split)
    assert abs(len(split) - b.frame_count / 10) <= len(b.sequences)
    names = {n for s in b.sequences for n in s.frame_names}
    assert split <= names
    for s in b.sequences:
        assert split & set(s.frame_names), s.name


def test_areas(office: SyntheticBuilding) -> None:
    assert set(office.areas) == {"lab", "office", "corridor", "hall"}
    assert set(office.sequences[0].areas) == set(office.areas)


def test_same_seed_same_arrays_other_seed_differs() -> None:
    a = generate("room", frames=12, seed=5, size=SIZE)
    b = generate("room", frames=12, seed=5, size=SIZE)
    c = generate("room", frames=12, seed=6, size=SIZE)
    for va, vb in zip(a.views(), b.views(), strict=True):
        fa, fb = va.frame, vb.frame
        assert fa.name == fb.name and fa.stamp_ns == fb.stamp_ns
        for x, y in [
            (fa.rgb, fb.rgb),
            (fa.depth_mm, fb.depth_mm),
            (fa.gt_saliency, fb.gt_saliency),
            (fa.pose_map_camera, fb.pose_map_camera),
            (va.instance_id, vb.instance_id),
        ]:
            assert x.dtype == y.dtype and np.array_equal(x, y)
        assert fa.gt_boxes == fb.gt_boxes
    vc = next(iter(c.views())).frame
    va = next(iter(a.views())).frame
    assert not np.array_equal(va.rgb, vc.rgb)
    assert not np.array_equal(va.pose_map_camera, vc.pose_map_camera)


def test_random_access_equals_sequential_rendering(room: SyntheticBuilding) -> None:
    seq = room.sequences[0]
    sequential = list(seq.views())
    again = room.view(seq.frame_names[7])
    assert np.array_equal(sequential[7].frame.rgb, again.frame.rgb)
    assert np.array_equal(sequential[7].frame.depth_mm, again.frame.depth_mm)


def test_view_arrays_have_the_documented_types(room: SyntheticBuilding) -> None:
    v = room.sequences[0].view(3)
    w, h = SIZE
    f = v.frame
    assert f.rgb.shape == (h, w, 3) and f.rgb.dtype == np.uint8
    assert f.depth_mm.shape == (h, w) and f.depth_mm.dtype == np.uint16
    assert f.gt_saliency.dtype == np.uint8 and set(np.unique(f.gt_saliency)) <= {0, 128, 255}
    assert v.instance_id.dtype == np.int32 and v.semantic.dtype == np.uint8
    assert v.depth_true_m.dtype == np.float32
    assert f.pose_map_camera.shape == (4, 4)
    assert np.allclose(
        f.pose_map_camera[:3, :3] @ f.pose_map_camera[:3, :3].T, np.eye(3), atol=1e-9
    )
    assert re.fullmatch(r"desk_1/desk_1_3", f.name)
    assert f.area == "desk_1" and v.sequence == "desk_1" and v.index == 3


def test_errors_name_what_was_expected() -> None:
    with pytest.raises(DatasetError, match="Unknown building 'castle'"):
        generate("castle")
    with pytest.raises(DatasetError, match="at least"):
        generate("long-corridor", frames=10)
    b = generate("room", frames=5, size=SIZE)
    with pytest.raises(DatasetError, match="no frame"):
        b.sequences[0].view(5)
    with pytest.raises(DatasetError, match="no sequence"):
        b.view("kitchen/kitchen_0")


def test_default_frame_counts() -> None:
    assert generate("office").frame_count == 4000
    assert generate("room").frame_count == 300
    assert 1000 <= generate("short-corridor").frame_count <= 1100
    assert 2500 <= generate("long-corridor").frame_count <= 3000


def test_a_building_pickles_for_process_pools(room: SyntheticBuilding) -> None:
    import pickle

    room.sequences[0].view(0)  # renderer and Embree scene exist now
    clone = pickle.loads(pickle.dumps(room))
    a, b = room.sequences[0].view(2), clone.sequences[0].view(2)
    assert np.array_equal(a.frame.rgb, b.frame.rgb)
    assert np.array_equal(a.frame.depth_mm, b.frame.depth_mm)


def test_office_robot_drives_half_a_metre_per_second_with_the_kinect_1m_up() -> None:
    b = generate("office")
    seq = b.sequences[0]
    step = np.linalg.norm(np.diff(seq.positions_xy, axis=0), axis=1)
    speed = step.mean() / (FRAME_PERIOD_NS * 1e-9)
    assert 0.45 <= speed <= 0.6
    assert np.allclose(seq.poses[:, 2, 3], 1.0)
    forward = seq.poses[:, :3, 2]  # optical axis in the map
    tilt = np.degrees(np.arcsin(-forward[:, 2]))
    assert np.allclose(tilt, 20.0, atol=1e-6)
    assert np.allclose(b.base_to_camera[2, 3], 1.0)


def test_rooms_are_filmed_around_their_table(room: SyntheticBuilding) -> None:
    seq = room.sequences[0]
    table = next(o for o in room.objects if o.label == "table")
    d = np.linalg.norm(seq.positions_xy - np.array(table.center_m[:2]), axis=1)
    assert (d > 0.8).all() and (d < 2.6).all()
    heights = seq.poses[:, 2, 3]
    assert (heights > 1.0).all() and (heights < 2.0).all()
    to_table = np.array(table.center_m) - seq.poses[:, :3, 3]
    to_table /= np.linalg.norm(to_table, axis=1, keepdims=True)
    assert (np.einsum("ij,ij->i", to_table, seq.poses[:, :3, 2]) > 0.9).all()


def test_keep_freed_memory_applies_on_glibc() -> None:
    import platform

    from rliac_data.synth.render import keep_freed_memory

    expected = platform.libc_ver()[0] == "glibc"
    assert keep_freed_memory() is expected
    assert keep_freed_memory() is expected  # idempotent
