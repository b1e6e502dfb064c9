"""The lab look: exact ground truth, clutter, distractors, lamps and the camera model."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rliac_data.manifest import array_digest
from rliac_data.synth import (
    DEFAULT_STYLE,
    DISTRACTOR,
    OBJECT,
    STYLES,
    TABLE,
    SyntheticBuilding,
    generate,
)

SIZE = (160, 120)


@pytest.fixture(scope="module")
def lab_office() -> SyntheticBuilding:
    return generate("office", frames=120, seed=0, size=SIZE, style="lab")


@pytest.fixture(scope="module")
def lab_room() -> SyntheticBuilding:
    return generate("room", frames=30, seed=0, size=SIZE, style="lab")


def test_styles_and_their_record() -> None:
    from rliac_data.cli import synth as synth_cli

    assert STYLES == synth_cli._STYLES and DEFAULT_STYLE == synth_cli._DEFAULT_STYLE
    plain = generate("room", frames=5, size=(32, 24), style="plain")
    lab = generate("room", frames=5, size=(32, 24), style="lab")
    assert (plain.style, plain.name) == ("plain", "synthetic-room-plain")
    assert (lab.style, lab.name) == ("lab", "synthetic-room")
    # The look dresses the same plan and trajectory.
    assert np.array_equal(plain.sequences[0].poses, lab.sequences[0].poses)
    assert plain.regions is not None and lab.regions is not None
    assert plain.regions.to_json() == lab.regions.to_json()
    from rliac_data.errors import DatasetError

    with pytest.raises(DatasetError, match="Unknown style 'neon'; expected one of: plain, lab"):
        generate("room", style="neon")


def test_plain_look_is_the_earlier_generator_bit_for_bit() -> None:
    """Digests recorded with the generator before the lab look existed (version 1)."""
    b = generate("room", frames=12, seed=5, size=(64, 48), style="plain")
    v = b.sequences[0].view(7)
    assert array_digest(v.frame.rgb)[:16] == "a3cc7f77fc403b15"
    assert array_digest(v.frame.depth_mm)[:16] == "31f9029230a4a901"
    assert array_digest(v.frame.gt_saliency)[:16] == "dd8e6da959269d33"


def test_lab_is_deterministic_and_depends_on_the_seed() -> None:
    a = generate("room", frames=10, seed=3, size=(80, 60), style="lab")
    b = generate("room", frames=10, seed=3, size=(80, 60), style="lab")
    c = generate("room", frames=10, seed=4, size=(80, 60), style="lab")
    va, vb, vc = a.sequences[0].view(6), b.sequences[0].view(6), c.sequences[0].view(6)
    for x, y in [(va.frame.rgb, vb.frame.rgb), (va.frame.depth_mm, vb.frame.depth_mm)]:
        assert np.array_equal(x, y)
    assert va.frame.gt_boxes == vb.frame.gt_boxes
    assert not np.array_equal(va.frame.rgb, vc.frame.rgb)
    # random access after other frames gives the same arrays
    a.sequences[0].view(2)
    assert np.array_equal(a.sequences[0].view(6).frame.rgb, va.frame.rgb)


@pytest.mark.parametrize("style", STYLES)
def test_ground_truth_is_exact_in_every_look(style: str) -> None:
    for name, frames in (("office", 60), ("room", 12)):
        b = generate(name, frames=frames, seed=1, size=(120, 90), style=style)
        salient = np.array(sorted(o.instance for o in b.objects if o.salient))
        for s in b.sequences:
            for i in range(0, len(s), 5):
                v = s.view(i)
                gt = v.frame.gt_saliency
                assert np.array_equal(gt == 255, np.isin(v.instance_id, salient))
                assert np.array_equal(gt == 255, v.semantic == OBJECT)
                assert (gt[v.semantic == DISTRACTOR] == 0).all()


def test_at_least_twenty_object_kinds_on_floors_and_tables(
    lab_office: SyntheticBuilding, lab_room: SyntheticBuilding
) -> None:
    kinds = {o.label for b in (lab_office, lab_room) for o in b.objects if o.salient}
    assert len(kinds) >= 20, sorted(kinds)
    for b, support in ((lab_office, "desk"), (lab_room, "table")):
        tops = [(o.center_m[2] + o.size_m[2] / 2, o) for o in b.objects if o.label == support]
        on_top = 0
        for o in b.objects:
            bottom = o.center_m[2] - o.size_m[2] / 2
            if not o.salient or bottom < 0.05:
                continue
            # standing on a desk / table: its bottom is that top, its centre above it
            assert any(
                abs(bottom - z) < 1e-6
                and abs(o.center_m[0] - t.center_m[0]) <= t.size_m[0] / 2
                and abs(o.center_m[1] - t.center_m[1]) <= t.size_m[1] / 2
                for z, t in tops
            ), o
            on_top += 1
        assert on_top >= 8
    floor = [o for o in lab_office.objects if o.salient and o.center_m[2] == o.size_m[2] / 2]
    assert len({o.label for o in floor}) >= 10


def test_distractors_on_walls_and_floors_are_flat_and_not_salient(
    lab_office: SyntheticBuilding,
) -> None:
    items = [o for o in lab_office.objects if o.semantic == DISTRACTOR]
    labels = {o.label for o in items}
    assert {"poster", "socket", "window", "sign", "notice", "plate", "rug", "floor_tape"} <= labels
    for o in items:
        assert min(o.size_m) <= 0.021, o  # flat: walls and floors keep them in their plane
        if o.label in ("rug", "floor_tape"):
            assert o.center_m[2] - o.size_m[2] / 2 == 0.0 and o.size_m[2] <= 0.006
    seen = 0
    for i in range(0, len(lab_office.sequences[0]), 3):
        v = lab_office.sequences[0].view(i)
        px = v.semantic == DISTRACTOR
        seen += int(px.sum())
        assert (v.frame.gt_saliency[px] == 0).all()
    assert seen > 1000


def test_objects_occlude_each_other(
    lab_office: SyntheticBuilding, lab_room: SyntheticBuilding
) -> None:
    """Neighbouring pixels of two objects at different depths: one hides part of the other."""
    borders = 0
    for b in (lab_office, lab_room):
        for s in b.sequences:
            for i in range(0, len(s), 2):
                v = s.view(i)
                inst, z = v.instance_id, v.depth_true_m
                obj = v.semantic == OBJECT
                a, c = inst[:, :-1], inst[:, 1:]
                pair = obj[:, :-1] & obj[:, 1:] & (a != c)
                borders += int((pair & (np.abs(z[:, :-1] - z[:, 1:]) > 0.1)).sum())
    assert borders > 50


def test_windows_blow_out(lab_office: SyntheticBuilding) -> None:
    window_ids = {o.instance for o in lab_office.objects if o.label == "window"}
    bright = total = 0
    for i in range(0, len(lab_office.sequences[0]), 2):
        v = lab_office.sequences[0].view(i)
        px = np.isin(v.instance_id, list(window_ids))
        if px.sum() < 30:
            continue
        grey = v.frame.rgb.astype(int).min(axis=2)[px]
        bright += int((grey >= 245).sum())
        total += int(px.sum())
    assert total > 0 and bright / total > 0.5


def _one_lamp_scene() -> tuple[object, object]:
    """A floor, a 0.4 m cube on it and one lamp 2 m above the cube."""
    from rliac_data.synth.labels import FLOOR as FLOOR_CODE
    from rliac_data.synth.lights import Lights
    from rliac_data.synth.scene import Material, SceneBuilder

    sb = SceneBuilder()
    sb.add_box(
        (-3, -3, -0.05), (3, 3, 0.0), semantic=FLOOR_CODE, material=Material((1, 1, 1)), room=0
    )
    inst = sb.new_instance("box", OBJECT, 0, (-0.2, -0.2, 0), (0.2, 0.2, 0.4))
    sb.add_box(
        (-0.2, -0.2, 0),
        (0.2, 0.2, 0.4),
        semantic=OBJECT,
        material=Material((1, 1, 1)),
        room=0,
        instance=inst,
    )
    geo = sb.build([0])
    h, w = 120, 120  # 5 cm cells from (-3, -3)
    lights = Lights(
        position_m=np.array([[0.0, 0.0, 2.4], [0.0, 0.0, 9.0]], np.float32),
        power=np.array([4.0, 0.0], np.float32),
        room_color=np.ones((1, 3), np.float32),
        room_fill=np.array([0.25], np.float32),
        nearest=np.stack([np.zeros((h, w), np.int32), np.ones((h, w), np.int32)]),
        occupancy_blur=np.zeros((h, w), np.float32),
        wall_blur=np.zeros((h, w), np.float32),
        origin_xy=(-3.0, -3.0),
        height_m=2.5,
    )
    return geo, lights


def test_irradiance_is_ambient_plus_unshadowed_lamps_by_hand() -> None:
    from rliac_data.synth.labels import FLOOR as FLOOR_CODE

    geo, lights = _one_lamp_scene()
    pts = np.array([[0.1, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.4]], np.float32)
    up = np.tile(np.array([0, 0, 1], np.float32), (3, 1))
    e = lights.irradiance(geo.raycasting, pts, up, np.zeros(3, int), np.full(3, FLOOR_CODE))  # type: ignore[attr-defined]
    # ambient: fill x (1 - 0.6 x occupancy 0 ...) = 0.25 everywhere here
    fill = 0.25
    # in the cube's shadow: the ambient only
    assert e[0] == pytest.approx(fill, abs=1e-5)
    # in the open, 1 m beside: + power cos / (d^2 + 0.3)
    d2 = 1.0 + 2.4**2
    assert e[1] == pytest.approx(fill + 4.0 * (2.4 / np.sqrt(d2)) / (d2 + 0.3), rel=1e-4)
    # on top of the cube, straight below the lamp
    assert e[2] == pytest.approx(fill + 4.0 / (2.0**2 + 0.3), rel=1e-4)


def test_tone_curve_and_blur_kernel_by_hand() -> None:
    from rliac_data.synth.sensor import blur_kernel, tone_curve

    lut = tone_curve()
    assert lut[0] == 0 and (np.diff(lut.astype(int)) >= 0).all()
    index = lambda x: int(np.sqrt(x / 4) * (len(lut) - 1))  # noqa: E731
    assert lut[index(1.6)] >= 254  # beyond white: blown out
    assert abs(int(lut[index(0.2)]) - round(255 * (1.055 * 0.2 ** (1 / 2.4) - 0.055))) <= 2
    assert blur_kernel((0.5, 0.0), 0.6) is None
    k = blur_kernel((8.0, 0.0), 0.6)
    assert k is not None and k.sum() == pytest.approx(1.0, abs=1e-5)
    ys, xs = np.mgrid[0 : k.shape[0], 0 : k.shape[1]]
    cx, cy = (k * xs).sum(), (k * ys).sum()
    assert cx == pytest.approx(k.shape[1] // 2, abs=1e-3) and cy == pytest.approx(
        k.shape[0] // 2, abs=1e-3
    )
    # variance along x: a uniform segment of 8 px (8^2 / 12), the bilinear splat of points
    # at uniform sub-pixel offsets (1 / 6) and the Gaussian's sigma^2
    assert (k * (xs - cx) ** 2).sum() == pytest.approx(64 / 12 + 1 / 6 + 0.36, rel=0.03)
    assert (k * (ys - cy) ** 2).sum() == pytest.approx(0.36, rel=0.15)


def test_auto_exposure_white_balance_and_vignetting() -> None:
    from rliac_data.synth.sensor import Sensor, SensorModel, Shot

    model = SensorModel(read_noise=0.0, shot_noise=0.0, glare=0.0)
    s = Sensor(model, 64, 48, 52.5, [0])
    rng = np.random.default_rng(0)
    dim = s.develop(np.full((48, 64, 3), 0.05, np.float32), Shot(), 2.0, rng)
    lit = s.develop(np.full((48, 64, 3), 0.6, np.float32), Shot(), 2.0, rng)
    # the same after auto-exposure (the meter's 1e-3 floor costs a level in the dark frame)
    assert np.abs(dim.astype(int) - lit).max() <= 2
    assert lit[24, 32].mean() > lit[0, 0].mean() + 10  # vignetting
    warm = s.develop(
        np.full((48, 64, 3), 0.8, np.float32), Shot(white_balance=(1.1, 1.0, 0.9)), 2.0, rng
    )
    assert warm[24, 32, 0] > warm[24, 32, 1] > warm[24, 32, 2]
    noisy = Sensor(SensorModel(), 64, 48, 52.5, [0])
    frame = noisy.develop(np.full((48, 64, 3), 0.8, np.float32), Shot(), 2.0, rng)
    assert frame[20:28, 28:36].std() > 0.5


def test_motion_blur_follows_the_real_speed_not_the_sampling() -> None:
    """The robot drives at ~0.5 m/s whatever the frame count: the same motion per exposure."""
    dense = generate("office", frames=None, seed=0, size=(32, 24), style="lab")
    sparse = generate("office", frames=400, seed=0, size=(32, 24), style="lab")
    speeds = []
    for b in (dense, sparse):
        seq = b.sequences[0]
        shots = [b._shot(seq, i, 1.0, 0.0) for i in range(5, len(seq) - 5, max(1, len(seq) // 50))]
        speeds.append(np.median([np.linalg.norm(s.linear_velocity) for s in shots]))
    assert speeds[0] == pytest.approx(0.53, abs=0.08)
    assert speeds[1] == pytest.approx(speeds[0], rel=0.1)


def test_textures_vary_per_instance_and_photos_come_from_scikit_image() -> None:
    from rliac_data.synth import textures as tx

    for code, size in tx.TILE_SIZE.items():
        a = tx.make_tile(code, (0.6, 0.5, 0.4), np.random.default_rng(1), image="coffee")
        b = tx.make_tile(code, (0.6, 0.5, 0.4), np.random.default_rng(2), image="coffee")
        assert a.shape == (size, size, 3) and a.dtype == np.float32
        assert np.isfinite(a).all() and a.min() >= 0 and a.max() <= 1
        if code not in (tx.KEYS, tx.PLATE):  # patterns: instances differ by colour only
            assert not np.array_equal(a, b), code
    from skimage import data

    photo = tx.photo_tile("astronaut", 1.0, 64)
    ref = tx.srgb_to_linear(np.asarray(data.astronaut()))
    assert abs(float(photo.mean()) - float(ref.mean())) < 0.02


def test_style_is_recorded_in_manifest_and_mcap(tmp_path: Path) -> None:
    from rliac_data.mcap.reader import open_dataset
    from rliac_data.synth import mcap as mcap_format

    b = generate("room", frames=6, seed=2, size=(48, 36), style="lab")
    out = mcap_format.write(b, tmp_path / "r.mcap", quiet=True).path
    man = json.loads((tmp_path / "r.mcap.manifest.json").read_text())
    assert man["building"]["style"] == "lab" and man["building"]["name"] == "synthetic-room"
    with open_dataset(out) as ds:
        assert ds.metadata("rliac.synth") == {
            "building": "room",
            "seed": "2",
            "style": "lab",
            "generator_version": "1",
        }
        assert ds.info.dataset_name == "synthetic-room"


def test_table_top_stays_the_major_plane(lab_room: SyntheticBuilding) -> None:
    """Clutter leaves enough of the table top visible for the tabletop profile's plane.

    The profile needs 5000 plane points at 640x480, 1.6 % of the image.
    """
    seen = [int((lab_room.sequences[0].view(i).semantic == TABLE).sum()) for i in range(0, 30, 6)]
    assert min(seen) > 0.02 * SIZE[0] * SIZE[1]
