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
    """4x4 transform from a translation (m) and a quaternion (x, y, z, w), normalised first.

    The closed form scipy's ``Rotation.from_quat(...).as_matrix()`` computes,
    without its per-call cost (one /tf message decoded in 0.1 ms instead of 0.5).

    Raises:
        ValueError: a zero quaternion.
    """
    x, y, z, w = (float(v) for v in quat_xyzw)
    n = x * x + y * y + z * z + w * w
    if n == 0.0:
        msg = "Expected a non-zero quaternion, but got (0, 0, 0, 0)"
        raise ValueError(msg)
    s = 2.0 / n
    rotation = np.array(
        [
            [1.0 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
            [s * (x * y + z * w), 1.0 - s * (x * x + z * z), s * (y * z - x * w)],
            [s * (x * z - y * w), s * (y * z + x * w), 1.0 - s * (x * x + y * y)],
        ]
    )
    return make_transform(rotation, np.asarray(translation_m))


def to_quaternion(transform: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(translation (m), unit quaternion (x, y, z, w) with w >= 0) of a rigid 4x4 transform.

    Shepperd's method on the largest of the four squared components, as
    scipy's ``Rotation.from_matrix`` does for a rotation matrix, without its
    per-call cost (0.5 ms, the bulk of writing a /tf message).
    """
    r = np.asarray(transform, dtype=np.float64)[:3, :3].tolist()
    trace = r[0][0] + r[1][1] + r[2][2]
    candidates = (r[0][0], r[1][1], r[2][2], trace)
    k = max(range(4), key=candidates.__getitem__)
    q = [0.0, 0.0, 0.0, 0.0]
    if k == 3:
        q[3] = 1.0 + trace
        q[0] = r[2][1] - r[1][2]
        q[1] = r[0][2] - r[2][0]
        q[2] = r[1][0] - r[0][1]
    else:
        i, j, m = k, (k + 1) % 3, (k + 2) % 3
        q[i] = 1.0 - trace + 2.0 * r[i][i]
        q[j] = r[j][i] + r[i][j]
        q[m] = r[m][i] + r[i][m]
        q[3] = r[m][j] - r[j][m]
    norm = float(np.sqrt(sum(v * v for v in q)))
    quat = np.array(q) / norm
    if quat[3] < 0:
        quat = -quat
    return np.array(transform[:3, 3], dtype=np.float64), quat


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
