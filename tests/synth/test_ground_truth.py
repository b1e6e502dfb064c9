"""Ground truth agrees with what was rendered: masks, instance ids, boxes."""

from __future__ import annotations

import numpy as np

from rliac_data.synth import DISTRACTOR, OBJECT, SyntheticBuilding
from rliac_data.synth.labels import CEILING, FLOOR, SUPPORT, TABLE, WALL


def _views(b: SyntheticBuilding, step: int) -> list:
    return [s.view(i) for s in b.sequences for i in range(0, len(s), step)]


def test_gt_mask_is_exactly_the_object_pixels(
    office: SyntheticBuilding, room: SyntheticBuilding
) -> None:
    for b in (office, room):
        salient_ids = np.array(sorted(o.instance for o in b.objects if o.salient))
        for v in _views(b, 7):
            gt = v.frame.gt_saliency
            from_ids = np.isin(v.instance_id, salient_ids)
            assert np.array_equal(gt == 255, from_ids)
            assert np.array_equal(gt == 255, v.semantic == OBJECT)
            structure = np.isin(v.semantic, [FLOOR, WALL, CEILING])
            assert (v.instance_id[structure] == 0).all()
            assert (v.instance_id[~structure] > 0).all()
            assert (gt[np.isin(v.semantic, [FLOOR, WALL, CEILING, TABLE, DISTRACTOR])] == 0).all()
            assert (gt[v.semantic == SUPPORT] == 128).all()


def test_boxes_are_tight_around_each_visible_instance(office: SyntheticBuilding) -> None:
    by_id = {o.instance: o for o in office.objects}
    seen = 0
    for v in _views(office, 3):
        boxes = {int(b.instance): b for b in v.frame.gt_boxes}
        ids, counts = np.unique(v.instance_id, return_counts=True)
        for inst, n in zip(ids, counts, strict=True):
            obj = by_id.get(int(inst))
            if obj is None or not obj.salient:
                assert int(inst) not in boxes
                continue
            if n < office.min_box_pixels:
                assert int(inst) not in boxes
                continue
            box = boxes[int(inst)]
            rows, cols = np.nonzero(v.instance_id == inst)
            assert (box.x_min, box.y_min) == (cols.min(), rows.min())
            assert (box.x_max, box.y_max) == (cols.max() + 1, rows.max() + 1)
            assert box.label == obj.label
            seen += 1
        assert set(boxes) <= {int(i) for i in ids}
    assert seen >= 5


def test_office_hall_has_objects_and_distractors_corridor_has_no_objects(
    office: SyntheticBuilding,
) -> None:
    plan = office.layout.plan
    area_of = {i: r.area for i, r in enumerate(plan.rooms)}
    by_area: dict[str, list] = {}
    for o in office.objects:
        by_area.setdefault(area_of[o.room], []).append(o)
    assert not [o for o in by_area["corridor"] if o.salient]
    hall = by_area["hall"]
    assert sum(o.salient for o in hall) >= 15
    assert sum(o.semantic == DISTRACTOR for o in hall) >= 10
    labels = {o.label for o in office.objects if o.salient}
    assert {"chair", "desk", "box", "bin"} <= labels
    assert {"poster", "socket", "window"} <= {o.label for o in office.objects if not o.salient}


def test_object_sizes_fit_the_segmentation_profiles(
    office: SyntheticBuilding, short_corridor: SyntheticBuilding
) -> None:
    desk_tops = {
        round(o.center_m[2] + o.size_m[2] / 2, 9) for o in office.objects if o.label == "desk"
    }
    on_desks = 0
    for o in office.objects:
        if not o.salient:
            continue
        bottom = o.center_m[2] - o.size_m[2] / 2
        if bottom == 0.0:  # stands on the floor: the floor profile's sizes
            assert max(o.size_m) >= 0.2 and np.linalg.norm(o.size_m) <= 1.5, o
        else:  # the lab look's clutter on desks: the tabletop profile's sizes
            assert round(bottom, 9) in desk_tops, o
            assert 0.08 <= np.linalg.norm(o.size_m) <= 0.8, o
            on_desks += 1
    assert on_desks == 0 or office.style == "lab"
    table_objects = [o for o in short_corridor.objects if o.salient and o.label != "chair"]
    assert len(table_objects) >= 15
    for o in table_objects:
        assert 0.08 <= np.linalg.norm(o.size_m) <= 0.8, o


def test_walls_keep_their_distance_from_floor_objects(office: SyntheticBuilding) -> None:
    plan = office.layout.plan
    for o in office.objects:
        if not o.salient:
            continue
        r = plan.rooms[o.room].rect
        x, y, _ = o.center_m
        hx, hy = o.size_m[0] / 2, o.size_m[1] / 2
        assert min(x - hx - r.x0, r.x1 - x - hx, y - hy - r.y0, r.y1 - y - hy) >= 0.15


def test_some_objects_return_no_depth_but_stay_salient(
    short_corridor: SyntheticBuilding, visible_frames
) -> None:
    b = short_corridor
    dark = [o for o in b.objects if o.no_depth and o.salient]
    assert dark
    checked = 0
    for o in dark:
        for seq, i in visible_frames(b, o.center_m)[:2]:
            v = b.sequence(seq).view(i)
            px = v.instance_id == o.instance
            if px.sum() < 5:
                continue
            assert (v.frame.depth_mm[px] == 0).all()
            assert (v.frame.gt_saliency[px] == 255).all()
            assert (v.depth_true_m[px] > 0).all()
            checked += 1
    assert checked >= 1


def test_objects_are_cut_by_the_image_border_sometimes(office: SyntheticBuilding) -> None:
    w, h = office.camera.size
    cut = 0
    for v in _views(office, 2):
        for box in v.frame.gt_boxes:
            cut += box.x_min == 0 or box.y_min == 0 or box.x_max == w or box.y_max == h
    assert cut >= 2
