"""The Kinect depth model and the geometry it measures."""

from __future__ import annotations

import numpy as np
import open3d as o3d
import pytest

from rliac_data.synth import MAX_DEPTH_M, MIN_DEPTH_M, KinectModel, generate


def _angle_deg(n1: np.ndarray, n2: np.ndarray) -> float:
    c = abs(float(np.dot(n1, n2)) / (np.linalg.norm(n1) * np.linalg.norm(n2)))
    return float(np.degrees(np.arccos(min(c, 1.0))))


@pytest.mark.parametrize(("building", "index"), [("office", 10), ("office", 55), ("room", 4)])
def test_ransac_recovers_the_known_floor_plane(building: str, index: int) -> None:
    b = generate(building, frames=80 if building == "office" else 12, seed=1, size=(320, 240))
    seq = b.sequences[0]
    v = seq.view(index)
    pts = b.camera.backproject(v.frame.depth_m)
    if building == "room":  # the major plane is the table top: RANSAC on the table's pixels
        from rliac_data.synth import TABLE

        pts = pts[v.semantic == TABLE]
    pts = pts.reshape(-1, 3)
    pts = pts[pts[:, 2] > 0]
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    o3d.utility.random.seed(0)
    model, inliers = cloud.segment_plane(0.02, 3, 300)
    assert len(inliers) > 0.2 * len(pts)
    est = np.array(model[:3])
    known = np.array(b.floor_plane_camera(v))
    assert _angle_deg(est, known[:3]) < 2.0
    if np.dot(est, known[:3]) < 0:
        model = -np.asarray(model)
    assert abs(model[3] / np.linalg.norm(model[:3]) - known[3]) < 0.02


def test_known_floor_plane_holds_the_floor_points() -> None:
    b = generate("office", frames=40, seed=0, size=(160, 120))
    from rliac_data.synth import FLOOR

    v = b.sequences[0].view(5)
    a, bb, c, d = b.floor_plane_camera(v)
    pts = b.camera.backproject(v.depth_true_m)[v.semantic == FLOOR]
    assert np.abs(pts @ np.array([a, bb, c]) + d).max() < 1e-3
    assert d == pytest.approx(b.base_to_camera[2, 3] + 0.0, abs=1e-6)


def test_depth_is_zero_outside_the_valid_range(office) -> None:  # type: ignore[no-untyped-def]
    far = near = 0
    for i in range(0, len(office.sequences[0]), 9):
        v = office.sequences[0].view(i)
        mm = v.frame.depth_mm
        valid = mm > 0
        assert (mm[valid] >= MIN_DEPTH_M * 1000).all() and (mm[valid] <= MAX_DEPTH_M * 1000).all()
        far += int(((v.depth_true_m > MAX_DEPTH_M + 0.2) & valid).sum())
        near += int(((v.depth_true_m > 0) & (v.depth_true_m < MIN_DEPTH_M - 0.05) & valid).sum())
        assert (~valid[v.depth_true_m > MAX_DEPTH_M + 0.2]).all()
    assert far == near == 0


def test_depth_error_grows_with_z_squared() -> None:
    model = KinectModel()
    rng = np.random.default_rng(0)
    errors = {}
    for z in (1.0, 3.0):
        depth = np.full((200, 200), z, np.float32)
        mm = model.apply(
            depth,
            np.ones_like(depth),
            np.zeros(depth.shape, bool),
            rng.standard_normal(depth.shape, dtype=np.float32),
        )
        inner = mm[10:-10, 10:-10].astype(float) / 1000
        assert abs(inner.mean() - z) < 0.01 * z
        errors[z] = inner.std()
    assert errors[3.0] / errors[1.0] == pytest.approx(9.0, rel=0.35)
    assert errors[3.0] == pytest.approx(float(model.sigma_m(np.float32(3.0))), rel=0.35)


def test_holes_at_grazing_angles_and_in_the_projector_shadow() -> None:
    model = KinectModel()
    depth = np.full((60, 640), 3.0, np.float32)
    depth[:, 300:400] = 1.0  # a near object in front of a wall
    cos = np.ones_like(depth)
    cos[:10] = 0.05  # a surface seen edge-on
    mm = model.apply(depth, cos, np.zeros(depth.shape, bool), np.zeros_like(depth), 525.0)
    assert (mm[:10] == 0).all()
    # The projector, 7.5 cm to the right, leaves a band of f B (1/1 - 1/3) = 26 px
    # unlit left of the object; right of it only the edge pixel is lost.
    width = 525.0 * 0.075 * (1.0 - 1.0 / 3.0)
    row = mm[30]
    assert (row[300 - int(width) + 1 : 300] == 0).all()
    assert (row[: 300 - int(width) - 2] > 0).all()
    assert (row[300:400] > 0).all()
    assert (row[402:] > 0).all() and row[400] == 0
    assert len(np.unique(row[402:])) == 1  # no noise given: one quantised value
    shadow = model.projector_shadow(depth, 525.0)
    assert shadow[:, :300].sum(axis=1)[0] == pytest.approx(width, abs=1.5)
