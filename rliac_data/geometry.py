"""Rigid transforms: 4x4 homogeneous matrices, quaternions (x, y, z, w), SLERP.

All translations are in metres. A transform ``T_a_b`` maps points from frame
``b`` into frame ``a``: ``p_a = T_a_b @ p_b``.
"""

from __future__ import annotations

import numpy as np

# scipy is imported inside the functions: it costs ~0.5 s at start-up, which
# every command's --help would otherwise pay through rliac_data.synth.


def make_transform(rotation: np.ndarray, translation_m: np.ndarray) -> np.ndarray:
    """4x4 transform from a 3x3 rotation matrix and a translation (m)."""
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = translation_m
    return t


def from_quaternion(translation_m: np.ndarray, quat_xyzw: np.ndarray) -> np.ndarray:
    """4x4 transform from a translation (m) and a quaternion (x, y, z, w)."""
    from scipy.spatial.transform import Rotation

    return make_transform(Rotation.from_quat(quat_xyzw).as_matrix(), np.asarray(translation_m))


def to_quaternion(transform: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(translation (m), quaternion (x, y, z, w) with w >= 0) of a 4x4 transform."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(transform[:3, :3]).as_quat()
    if q[3] < 0:
        q = -q
    return transform[:3, 3].copy(), q


def invert(transform: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform."""
    r = transform[:3, :3]
    return make_transform(r.T, -r.T @ transform[:3, 3])


def interpolate(stamps_ns: np.ndarray, transforms: np.ndarray, query_ns: np.ndarray) -> np.ndarray:
    """Transforms at ``query_ns``: translation linear, rotation SLERP.

    Args:
        stamps_ns: N increasing stamps (ns), N >= 1.
        transforms: Nx4x4 transforms at those stamps.
        query_ns: M query stamps (ns), each within [stamps_ns[0], stamps_ns[-1]].

    Returns:
        Mx4x4 transforms.
    """
    from scipy.spatial.transform import Rotation, Slerp

    stamps = np.asarray(stamps_ns, dtype=np.int64)
    query = np.asarray(query_ns, dtype=np.int64)
    if len(stamps) == 1:
        return np.repeat(transforms[:1], len(query), axis=0)
    t0 = stamps[0]
    times = (stamps - t0).astype(np.float64)
    q = (query - t0).astype(np.float64)
    rot = Slerp(times, Rotation.from_matrix(transforms[:, :3, :3]))(q).as_matrix()
    trans = np.stack([np.interp(q, times, transforms[:, i, 3]) for i in range(3)], axis=1)
    out = np.tile(np.eye(4), (len(query), 1, 1))
    out[:, :3, :3] = rot
    out[:, :3, 3] = trans
    return out


#: Rotation from a robot body frame (x forward, y left, z up) to a camera
#: optical frame (z forward, x right, y down): ``R_body_optical``.
BODY_FROM_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


__all__ = [
    "BODY_FROM_OPTICAL",
    "from_quaternion",
    "interpolate",
    "invert",
    "make_transform",
    "to_quaternion",
]
