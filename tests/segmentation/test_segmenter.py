"""The segmenter on analytic scenes: plane, objects, every filter, bad input."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from segmentation.seg_scenes import FIRST_BOX, FLOOR, WALL, Scene, box_bbox

from rliac_data.camera import Camera
from rliac_data.errors import SegmentationError
from rliac_data.schema import NOT_SALIENT, SALIENT, UNAVAILABLE, UNDETERMINED
from rliac_data.segmentation import (
    LABEL_OBJECT,
    SegmentationParams,
    Segmenter,
    segment,
    up_from_pose,
)

CAMERA = Camera.kinect(160, 120)
FLOOR_PARAMS = SegmentationParams.profile("floor")
LABELS = {SALIENT, NOT_SALIENT, UNDETERMINED, UNAVAILABLE}
TWO_BOXES = Scene(
    boxes=((-0.6, 1.8, 0.0, -0.2, 2.2, 0.4), (0.3, 2.0, 0.0, 0.6, 2.3, 0.6)),
    walls_y_m=(3.5,),
)


def plane_error_m(found: tuple[float, ...], truth: tuple[float, ...], points: np.ndarray) -> float:
    """Mean |distance| of true plane points to the found plane (m)."""
    n = np.asarray(found[:3])
    return float(np.mean(np.abs(points @ n + found[3])))


def floor_points(scene: Scene, depth_mm: np.ndarray, labels: np.ndarray) -> np.ndarray:
    pts = CAMERA.backproject(depth_mm / 1000.0)
    return pts[labels == FLOOR]


def test_floor_and_two_boxes() -> None:
    depth, labels = TWO_BOXES.render(CAMERA)
    result = segment(depth, CAMERA, FLOOR_PARAMS)
    assert result.warnings == ()
    assert result.plane_camera is not None
    assert np.allclose(result.plane_camera[:3], TWO_BOXES.floor_plane_camera()[:3], atol=0.01)
    assert plane_error_m(result.plane_camera, (), floor_points(TWO_BOXES, depth, labels)) < 0.005
    mask = result.mask
    assert mask.shape == depth.shape and mask.dtype == np.uint8
    assert set(np.unique(mask)) <= LABELS
    salient = mask == SALIENT
    is_box = labels >= FIRST_BOX
    assert salient[is_box].mean() > 0.8  # box pixels lose only their 5 cm plane band
    assert is_box[salient].mean() == 1.0
    assert (mask[labels == FLOOR] != SALIENT).all()
    # the large wall (3.5 m away is beyond the 3 m range) is unavailable, not salient
    assert (mask[labels == WALL] == UNAVAILABLE).all()
    for i in range(2):
        gx0, gy0, gx1, gy1 = box_bbox(labels, FIRST_BOX + i)
        best = max(
            result.kept,
            key=lambda c, g=(gx0, gy0, gx1, gy1): iou(c.box.as_xyxy(), g),
        )
        assert iou(best.box.as_xyxy(), (gx0, gy0, gx1, gy1)) > 0.75
        assert best.box.label == LABEL_OBJECT
        assert best.rejected_by is None
        assert 0.3 < best.size_m < 1.0


def iou(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    x0, y0 = max(a[0], b[0]), max(a[1], b[1])
    x1, y1 = min(a[2], b[2]), min(a[3], b[3])
    inter = max(0.0, x1 - x0) * max(0.0, y1 - y0)
    area = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1])
    return inter / (area - inter)


def test_boxes_are_exact_to_the_pixel() -> None:
    """A SegBox bounds exactly the candidate's pixels, which fill the object to its base."""
    scene = Scene(boxes=((-0.2, 1.8, 0.0, 0.2, 2.2, 0.5),))
    depth, labels = scene.render(CAMERA)
    result = segment(depth, CAMERA, FLOOR_PARAMS)
    (candidate,) = result.candidates
    salient = result.mask == SALIENT
    rows, cols = np.nonzero(salient)
    assert candidate.box.as_xyxy() == (cols.min(), rows.min(), cols.max() + 1, rows.max() + 1)
    assert candidate.pixels == int(salient.sum())
    is_box = labels == FIRST_BOX
    assert is_box[salient].mean() > 0.97  # at most a voxel's worth of floor at the base
    assert salient[is_box].mean() > 0.9
    gt = box_bbox(labels, FIRST_BOX)
    assert iou(candidate.box.as_xyxy(), gt) > 0.9


@pytest.mark.parametrize(
    ("box", "override", "expected"),
    [
        ((-0.04, 2.0, 0.0, 0.04, 2.08, 0.09), {}, "too_small"),
        ((-0.9, 1.6, 0.0, 0.9, 2.0, 0.9), {}, "too_large"),
        (
            (-0.2, 1.9, 0.5, 0.2, 2.2, 0.8),
            {"object_max_plane_distance_m": 0.3},
            "too_far_from_plane",
        ),
        (
            (-0.2, 1.9, 0.0, 0.2, 2.3, 0.035),  # a mat: inside the 5 cm plane band
            {"object_min_plane_distance_m": 0.01},
            "too_close_to_plane",
        ),
        ((0.75, 1.6, 0.0, 1.2, 2.0, 0.4), {}, "border"),
    ],
)
def test_each_filter_rejects_and_labels_the_box(
    box: tuple[float, ...], override: dict[str, float], expected: str
) -> None:
    scene = Scene(boxes=(box,))  # type: ignore[arg-type]
    depth, labels = scene.render(CAMERA)
    params = dataclasses.replace(FLOOR_PARAMS, **override)  # type: ignore[arg-type]
    result = segment(depth, CAMERA, params)
    assert len(result.candidates) >= 1
    main = max(result.candidates, key=lambda c: c.pixels)
    assert not main.kept
    assert main.rejected_by == expected
    assert main.box.label == expected
    assert not (result.mask == SALIENT).any()
    inside = labels == FIRST_BOX
    assert (result.mask[inside] != SALIENT).all()
    # rejected candidates are undetermined, except where they lie in the plane band
    label = NOT_SALIENT if expected == "too_close_to_plane" else UNDETERMINED
    assert (result.mask[inside & ~result_band(params)] == label).any()


def result_band(params: SegmentationParams) -> np.ndarray:
    band = np.ones((CAMERA.height, CAMERA.width), dtype=bool)
    b = params.border_px
    band[b:-b, b:-b] = False
    return band


def test_range_border_rejects_candidates_cut_by_the_far_limit() -> None:
    scene = Scene(boxes=((-0.3, 2.9, 0.0, 0.3, 3.3, 0.9),))  # front face spans z 2.76-3.07 m
    depth, _ = scene.render(CAMERA)
    result = segment(depth, CAMERA, FLOOR_PARAMS)
    main = max(result.candidates, key=lambda c: c.pixels)
    assert main.rejected_by == "border"
    assert main.centroid_camera_m[2] < FLOOR_PARAMS.max_range_m


def test_walls_are_not_salient_and_near_wall_candidates_rejected() -> None:
    # A thin box against the wall: with a 3 cm wall band its centroid stays within 0.1 m.
    scene = Scene(
        height_m=1.0, tilt_deg=10.0, boxes=((-0.3, 2.42, 0.0, 0.3, 2.5, 0.5),), walls_y_m=(2.5,)
    )
    depth, labels = scene.render(CAMERA)
    params = dataclasses.replace(FLOOR_PARAMS, wall_threshold_m=0.03)
    result = segment(depth, CAMERA, params)
    assert len(result.walls) == 1
    wall = result.walls[0]
    assert abs(abs(wall.plane.cos_to(np.asarray(scene.floor_plane_camera()[:3])))) < 0.05
    assert wall.diagonal_m >= 1.5
    band = result_band(params)
    assert (result.mask[(labels == WALL) & ~band] == NOT_SALIENT).mean() > 0.95
    main = max(result.candidates, key=lambda c: c.pixels)
    assert main.rejected_by == "near_wall"
    assert not (result.mask == SALIENT).any()


def test_plane_is_tracked_and_kept_across_a_sequence() -> None:
    seg = Segmenter(CAMERA, FLOOR_PARAMS)
    depth, _ = TWO_BOXES.render(CAMERA)
    first = seg(depth)
    assert first.plane_camera is not None
    tilted = Scene(tilt_deg=22.0, boxes=TWO_BOXES.boxes)
    second = seg(tilted.render(CAMERA)[0])
    assert second.warnings == ()
    assert second.plane_camera is not None
    assert np.allclose(second.plane_camera[:3], tilted.floor_plane_camera()[:3], atol=0.01)


def test_a_frame_of_only_wall_gives_no_plane_and_the_floor_is_not_lost() -> None:
    seg = Segmenter(CAMERA, FLOOR_PARAMS)
    depth, _ = TWO_BOXES.render(CAMERA)
    seg(depth)
    floor = seg.plane_
    wall_only = Scene(tilt_deg=0.0, walls_y_m=(1.2,), height_m=1.0)
    wall_depth, wall_labels = wall_only.render(CAMERA)
    # keep only the wall: the camera sees nothing else
    wall_depth[wall_labels != WALL] = 0
    result = seg(wall_depth)
    assert result.plane_camera is None
    assert "no major plane found" in result.warnings
    assert set(np.unique(result.mask)) <= {UNDETERMINED, UNAVAILABLE}
    assert not (result.mask == SALIENT).any()
    assert seg.plane_ == floor  # never jumps to the wall
    back = seg(depth)
    assert back.plane_camera is not None
    assert np.allclose(back.plane_camera[:3], TWO_BOXES.floor_plane_camera()[:3], atol=0.01)


def test_first_detection_uses_the_up_direction_from_the_pose() -> None:
    steep = Scene(tilt_deg=45.0, boxes=((-0.2, 0.9, 0.0, 0.2, 1.2, 0.3),), height_m=1.0)
    depth, _ = steep.render(CAMERA)
    # 45 degrees is outside cos 0.9 of the level camera's up: no plane by default ...
    assert segment(depth, CAMERA, FLOOR_PARAMS).plane_camera is None
    up = up_from_pose(steep.pose_map_camera())
    result = segment(depth, CAMERA, FLOOR_PARAMS, up_camera=up)
    assert result.plane_camera is not None
    assert np.allclose(result.plane_camera[:3], steep.floor_plane_camera()[:3], atol=0.01)
    assert len(result.kept) == 1


def test_tabletop_profile_on_a_table_scene() -> None:
    # camera 0.6 m above the table top, objects of 10-25 cm
    table = Scene(
        height_m=0.6,
        tilt_deg=35.0,
        boxes=((-0.15, 0.7, 0.0, -0.05, 0.8, 0.2), (0.05, 0.8, 0.0, 0.2, 0.9, 0.12)),
    )
    depth, labels = table.render(CAMERA)
    params = dataclasses.replace(
        SegmentationParams.profile("tabletop"), up_camera=tuple(table.floor_plane_camera()[:3])
    )
    result = segment(depth, CAMERA, params)
    assert result.plane_camera is not None
    assert len(result.kept) == 2
    salient = result.mask == SALIENT
    assert (labels[salient] >= FIRST_BOX).all()


@pytest.mark.parametrize(
    "depth",
    [
        np.zeros((120, 160), np.uint16),
        np.full((120, 160), np.nan, np.float32),
        np.full((120, 160), -5.0),
        np.full((120, 160), 9000, np.uint16),  # all beyond max range
    ],
    ids=["zeros", "nan", "negative", "far"],
)
def test_frames_without_usable_depth_are_unavailable(depth: np.ndarray) -> None:
    result = segment(depth, CAMERA, FLOOR_PARAMS)
    assert (result.mask == UNAVAILABLE).all()
    assert result.candidates == ()
    assert result.plane_camera is None
    assert "no valid depth within range" in result.warnings


def test_nan_and_negative_pixels_are_ignored_with_a_warning() -> None:
    depth, _ = TWO_BOXES.render(CAMERA)
    bad = depth.astype(np.float64)
    bad[::7, ::5] = np.nan
    bad[3::11, ::3] = -100.0
    result = segment(bad, CAMERA, FLOOR_PARAMS)
    assert "non-finite depth values ignored" in result.warnings
    assert "negative depth values ignored" in result.warnings
    assert (result.mask[np.isnan(bad)] == UNAVAILABLE).all()
    assert (result.mask[bad < 0] == UNAVAILABLE).all()
    assert len(result.kept) >= 2


def test_a_flat_floor_has_no_candidates() -> None:
    depth, _ = Scene().render(CAMERA)
    result = segment(depth, CAMERA, FLOOR_PARAMS)
    assert result.candidates == ()
    assert set(np.unique(result.mask)) == {NOT_SALIENT, UNAVAILABLE}


def test_wrong_shapes_and_types_raise() -> None:
    with pytest.raises(SegmentationError, match="160x120"):
        segment(np.zeros((10, 10), np.uint16), CAMERA, FLOOR_PARAMS)
    with pytest.raises(SegmentationError, match="2-D"):
        segment(np.zeros((120, 160, 3), np.uint16), CAMERA, FLOOR_PARAMS)
    with pytest.raises(SegmentationError, match="dtype"):
        segment(np.zeros((120, 160), bool), CAMERA, FLOOR_PARAMS)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**16),
    invalid=st.floats(0.0, 1.0),
    scale=st.sampled_from([0.0, 0.01, 0.3]),
)
def test_never_crashes_and_the_mask_is_always_valid(
    seed: int, invalid: float, scale: float
) -> None:
    rng = np.random.default_rng(seed)
    depth, _ = TWO_BOXES.render(CAMERA)
    noisy = depth.astype(np.float64) * (1.0 + scale * rng.standard_normal(depth.shape))
    noisy[rng.random(depth.shape) < invalid] = np.nan
    result = segment(noisy, CAMERA, FLOOR_PARAMS)
    assert set(np.unique(result.mask)) <= LABELS
    assert (result.mask[result_band(FLOOR_PARAMS)] == UNAVAILABLE).all()
    assert (result.mask[~np.isfinite(noisy)] == UNAVAILABLE).all()
    assert len({c.box for c in result.candidates}) == len(result.candidates)
    for c in result.candidates:
        assert c.kept == (c.rejected_by is None)
        assert c.box.label == (LABEL_OBJECT if c.kept else c.rejected_by)


def test_tabletop_first_plane_without_a_pose_within_45_degrees() -> None:
    table = Scene(height_m=0.6, tilt_deg=38.0, boxes=((-0.1, 0.7, 0.0, 0.05, 0.8, 0.15),))
    depth, _ = table.render(CAMERA)
    tabletop = SegmentationParams.profile("tabletop")
    result = segment(depth, CAMERA, tabletop)  # no up direction given: the level default
    assert result.plane_camera is not None
    assert np.allclose(result.plane_camera[:3], table.floor_plane_camera()[:3], atol=0.01)
    strict = dataclasses.replace(tabletop, up_cos_threshold=0.9)
    assert segment(depth, CAMERA, strict).plane_camera is None


@settings(max_examples=40, deadline=None)
@given(
    depth=arrays(
        np.float64,
        (24, 32),
        elements=st.one_of(
            st.floats(allow_nan=True, allow_infinity=True),
            st.floats(0.0, 5000.0),
        ),
    ),
    profile=st.sampled_from(["floor", "tabletop"]),
)
def test_arbitrary_float_depth_never_crashes(depth: np.ndarray, profile: str) -> None:
    camera = Camera.kinect(32, 24)
    params = dataclasses.replace(SegmentationParams.profile(profile), border_px=2)
    seg = Segmenter(camera, params)
    for frame in (depth, depth[::-1]):
        result = seg(frame)
        assert result.mask.shape == (24, 32)
        assert set(np.unique(result.mask)) <= LABELS
        bad = ~np.isfinite(frame) | (frame <= 0)
        assert (result.mask[bad] == UNAVAILABLE).all()


def test_a_reading_of_exactly_the_range_limit_is_within_range() -> None:
    from rliac_data.segmentation.cloud import depth_to_metres

    depth = np.full((CAMERA.height, CAMERA.width), 3000, dtype=np.uint16)
    metres, _ = depth_to_metres(depth, CAMERA)
    assert metres.dtype == np.float32
    assert (metres == np.float32(3.0)).all()  # float32(3000) * float32(1e-3) is 3.0000002
    as_float, _ = depth_to_metres(depth.astype(np.float64), CAMERA)
    assert (as_float == np.float32(3.0)).all()
    mask = segment(depth, CAMERA, FLOOR_PARAMS).mask
    assert (mask[~result_band(FLOOR_PARAMS)] == UNDETERMINED).all()  # valid, not unavailable


def test_the_far_limit_rule_does_not_depend_on_the_sensor_depth_steps() -> None:
    # Depth in 60 mm steps (a coarse sensor): no reading falls within 2 cm of
    # the 3 m limit, yet the box's surface goes on past it and is cut.
    scene = Scene(boxes=((-0.3, 2.9, 0.0, 0.3, 3.3, 0.9),))
    depth, _ = scene.render(CAMERA)
    stepped = (np.round((depth.astype(np.float64) - 10) / 60) * 60 + 10).astype(np.uint16)
    stepped[depth == 0] = 0
    assert not ((stepped > 2980) & (stepped <= 3000)).any()
    main = max(segment(stepped, CAMERA, FLOOR_PARAMS).candidates, key=lambda c: c.pixels)
    assert main.rejected_by == "border"
    # the same box well inside the range, stepped the same way, is kept
    near = Scene(boxes=((-0.3, 2.0, 0.0, 0.3, 2.4, 0.6),))
    depth, _ = near.render(CAMERA)
    stepped = (np.round((depth.astype(np.float64) - 10) / 60) * 60 + 10).astype(np.uint16)
    stepped[depth == 0] = 0
    main = max(segment(stepped, CAMERA, FLOOR_PARAMS).candidates, key=lambda c: c.pixels)
    assert main.kept


KINECT_LEVELS_MM = 580.0 * 0.075 * 8 * 1000  # depth = this / disparity step count


def kinect_steps(depth_mm: np.ndarray) -> np.ndarray:
    """Depth rounded to a Kinect 1's levels (disparity in 1/8 px, f 580 px, B 7.5 cm)."""
    d = depth_mm.astype(np.float64)
    steps = np.round(KINECT_LEVELS_MM / np.where(d > 0, d, 1.0))
    return np.where(d > 0, np.round(KINECT_LEVELS_MM / steps), 0).astype(np.uint16)


def test_depth_step_coefficient_reads_the_kinect_law_from_the_levels() -> None:
    from rliac_data.segmentation.cloud import depth_step_coefficient

    depth = kinect_steps(np.linspace(800, 4000, 160 * 120).reshape(120, 160))
    valid = depth > 0
    k = depth_step_coefficient(depth, valid)
    assert k == pytest.approx(1 / (580.0 * 0.075 * 8), rel=0.05)  # 0.0029 / m
    # millimetre depth (every level present) and float depth have no steps to speak of
    dense = np.linspace(800, 4000, 160 * 120).reshape(120, 160).astype(np.uint16)
    assert depth_step_coefficient(dense, dense > 0) < 1e-3
    assert depth_step_coefficient(dense.astype(np.float32), dense > 0) == 0.0


def test_link_space_keeps_near_points_and_shrinks_far_steps() -> None:
    from rliac_data.segmentation.cloud import compress_depth_steps, link_space

    k, d = 1 / 348.0, 0.03
    near = np.array([[0.1, 0.2, 1.5]])
    assert np.allclose(link_space(near, 525.0, k, d), near)  # 640 px, 1.5 m: unchanged
    # one Kinect step at 3.5 m (3.5 cm) becomes half the distance (1.5 cm)
    z = np.array([3.5, 3.5 + k * 3.5**2])
    assert np.diff(compress_depth_steps(z, k, d / 2))[0] == pytest.approx(d / 2, rel=0.03)
    # one pixel at 3.9 m in a 160 px image (fx 131 px) becomes half the distance
    pts = np.array([[0.0, 0.0, 3.9], [3.9 / 131.0, 0.0, 3.9]])
    out = link_space(pts, 131.0, 0.0, d)
    assert out[1, 0] - out[0, 0] == pytest.approx(d / 2)
    assert np.array_equal(
        np.argsort(compress_depth_steps(np.linspace(1, 5, 50), k, d / 2)), np.arange(50)
    )  # monotone


def test_a_far_panel_in_kinect_depth_steps_is_one_candidate() -> None:
    # A panel facing the camera 3.4 m away: at a Kinect's 3.3 cm steps the
    # tabletop's 3 cm cluster distance used to slice it into one slab per step.
    params = SegmentationParams.profile("tabletop")
    scene = Scene(height_m=1.0, tilt_deg=10.0, boxes=((-0.25, 3.4, 0.0, 0.25, 3.45, 0.5),))
    camera = Camera.kinect(640, 480)
    depth, labels = scene.render(camera)
    result = segment(
        kinect_steps(depth), camera, params, up_camera=up_from_pose(scene.pose_map_camera())
    )
    panel = labels == FIRST_BOX
    biggest = max(result.candidates, key=lambda c: c.pixels)
    assert biggest.pixels > 0.8 * np.count_nonzero(panel)
    assert biggest.kept
