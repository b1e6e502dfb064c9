"""RGB-D pose estimation: end-point error against open3d's own frame-to-frame chaining."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from rliac_data.converters.pose_estimation import PoseEstimator, open3d_chain
from rliac_data.geometry import invert
from rliac_data.synth import generate


def _sequence(frames: int, seed: int, **kwargs: Any) -> tuple[list[Any], Any]:
    building = generate("room", frames=frames, seed=seed, size=(160, 120), **kwargs)
    views = list(building.views())
    first = views[0].sequence
    return [v.frame for v in views if v.sequence == first], building.camera


def _open3d_chain(frames: list[Any], camera: Any) -> np.ndarray:
    """Open3D's hybrid RGB-D odometry chained frame to frame from no motion (the reference)."""
    return open3d_chain([(f.rgb, f.depth_mm) for f in frames], camera)


def _end_error(poses: np.ndarray, truth: np.ndarray) -> float:
    """End-point translation error relative to the first pose (m)."""
    est = invert(poses[0]) @ poses[-1]
    ref = invert(truth[0]) @ truth[-1]
    return float(np.linalg.norm(est[:3, 3] - ref[:3, 3]))


@pytest.mark.parametrize("seed", [0, 2])
def test_end_point_error_close_to_open3d_chaining(seed: int) -> None:
    # 40 frames of 21-26 cm / 6 deg steps. Starting every registration from the last
    # motion alone grew the error a step geometrically (end error 9 % of the path for
    # seed 0 against open3d's 0.18 %), and a keyframe made at every frame never ran the
    # keyframe check.
    frames, camera = _sequence(40, seed)
    truth = np.stack([f.pose_map_camera for f in frames])
    estimator = PoseEstimator(camera)
    poses = np.stack([estimator.update(f.rgb, f.depth_mm) for f in frames])
    path = float(np.linalg.norm(np.diff(truth[:, :3, 3], axis=0), axis=1).sum())
    reference = _end_error(_open3d_chain(frames, camera), truth)
    ours = _end_error(poses, truth)
    assert path > 8.0
    assert ours <= max(1.5 * reference, 0.005 * path), (ours, reference, path)
    assert not estimator.lost_
    # Every other frame is 0.3 m from its keyframe: the others are registered to it.
    assert len(estimator.keyframes_) < 0.75 * len(frames)


def test_large_steps_use_the_last_motion() -> None:
    # 24 frames along a 10 m orbit (43 cm steps): open3d from no motion loses the track
    # (end error about 1 m), the last motion as the start keeps it.
    frames, camera = _sequence(24, 2, style="plain")
    truth = np.stack([f.pose_map_camera for f in frames])
    estimator = PoseEstimator(camera)
    poses = np.stack([estimator.update(f.rgb, f.depth_mm) for f in frames])
    reference = _end_error(_open3d_chain(frames, camera), truth)
    ours = _end_error(poses, truth)
    assert ours < 0.1 * reference and ours < 0.01 * 10.0, (ours, reference)
    assert not estimator.lost_
