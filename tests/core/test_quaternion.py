"""geometry.to_quaternion against scipy's Rotation (the reference it replaced for speed)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from rliac_data.geometry import from_quaternion, to_quaternion


def test_quaternions_equal_scipys_on_random_and_half_turn_rotations() -> None:
    rotations = list(Rotation.random(2000, random_state=3).as_matrix())
    rotations += [np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0])]
    rotations += [np.diag([-1.0, -1.0, 1.0])]  # half turns: w = 0, the sign is a convention
    for r in rotations:
        t = np.eye(4)
        t[:3, :3] = r
        t[:3, 3] = (1.0, -2.0, 0.5)
        trans, q = to_quaternion(t)
        ref = Rotation.from_matrix(r).as_quat()
        ref = -ref if ref[3] < 0 else ref
        assert q[3] >= 0 and abs(np.linalg.norm(q) - 1.0) < 1e-12
        assert min(np.abs(q - ref).max(), np.abs(q + ref).max() if ref[3] == 0 else 1.0) < 1e-12
        np.testing.assert_allclose(from_quaternion(trans, q), t, atol=1e-12)
