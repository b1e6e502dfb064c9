"""Camera trajectories: a wheeled robot along a polyline, a hand-held orbit.

Poses are exact 4x4 transforms of the camera optical frame in the map
(metres); the robot mount is ``base_to_camera`` (base_link -> optical frame).
"""

from __future__ import annotations

import numpy as np

from rliac_data.geometry import BODY_FROM_OPTICAL, make_transform

#: Robot speed (m/s) and frame rate (Hz) of the ENSTA recording.
ROBOT_SPEED_M_S = 0.5
FRAME_RATE_HZ = 5.0


def mount(height_m: float, pitch_rad: float, forward_m: float = 0.1) -> np.ndarray:
    """4x4 base_link -> optical frame for a camera ``height_m`` up, tilted down ``pitch_rad``."""
    c, s = np.cos(pitch_rad), np.sin(pitch_rad)
    tilt = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])  # about y: x goes down
    return make_transform(tilt @ BODY_FROM_OPTICAL, np.array([forward_m, 0.0, height_m]))


def polyline_length(points: np.ndarray) -> float:
    """Length (m) of an Nx2 polyline."""
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def resample(points: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Points (Mx2, m) at arc lengths ``s`` (m) along the Nx2 polyline."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.clip(s, 0.0, cum[-1])
    return np.stack([np.interp(s, cum, points[:, 0]), np.interp(s, cum, points[:, 1])], axis=1)


def robot_base_poses(
    waypoints: np.ndarray,
    n: int,
    *,
    look_ahead_m: float = 0.8,
    sway_rad: float = 0.3,
    sway_period_m: float = 7.0,
    phase: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """``n`` evenly spaced planar poses along a polyline.

    The heading looks ``look_ahead_m`` ahead along the path (smooth turns)
    and sways by ``sway_rad`` with period ``sway_period_m`` of travel, as a
    driver looking around.

    Returns:
        (xy Nx2 (m), yaw N (rad)).
    """
    length = polyline_length(waypoints)
    s = (np.arange(n) + 0.5) * (length / n)
    xy = resample(waypoints, s)
    ahead = resample(waypoints, s + look_ahead_m)
    behind = resample(waypoints, s - look_ahead_m)
    d = ahead - xy
    short = np.linalg.norm(d, axis=1) < 1e-6
    d[short] = (xy - behind)[short]
    yaw = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    yaw = yaw + sway_rad * np.sin(2 * np.pi * s / sway_period_m + phase)
    return xy, yaw


def base_transforms(xy: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Nx4x4 map -> base_link transforms of planar poses (base on the floor)."""
    n = len(xy)
    t = np.tile(np.eye(4), (n, 1, 1))
    c, s = np.cos(yaw), np.sin(yaw)
    t[:, 0, 0], t[:, 0, 1], t[:, 1, 0], t[:, 1, 1] = c, -s, s, c
    t[:, 0, 3], t[:, 1, 3] = xy[:, 0], xy[:, 1]
    return t


def look_at(eye: np.ndarray, target: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """Nx4x4 optical-frame poses at ``eye`` looking at ``target`` (m), rolled (rad)."""
    z = target - eye
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    up = np.array([0.0, 0.0, 1.0])
    x = np.cross(z, up)
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(z, x)
    cr, sr = np.cos(roll)[:, None], np.sin(roll)[:, None]
    x, y = cr * x + sr * y, -sr * x + cr * y
    t = np.tile(np.eye(4), (len(eye), 1, 1))
    t[:, :3, 0], t[:, :3, 1], t[:, :3, 2], t[:, :3, 3] = x, y, z, eye
    return t


def _wobble(rng: np.random.Generator, s: np.ndarray, scale: float, periods: int = 3) -> np.ndarray:
    """Smooth pseudo-random signal of amplitude about ``scale`` over s in [0, 1]."""
    out = np.zeros_like(s)
    for k in range(1, periods + 1):
        out += rng.normal(0.0, scale / k) * np.sin(2 * np.pi * (k * s + rng.random()))
    return out


def handheld_poses(
    rng: np.random.Generator,
    n: int,
    center_xy: tuple[float, float],
    target_z: float,
    radius_m: float,
    height_m: float,
    arc_rad: float,
    start_rad: float,
) -> np.ndarray:
    """Nx4x4 camera poses of a person walking an arc around a table.

    The eye moves along a circle of ``radius_m`` at about ``height_m`` above
    the floor and looks at the table centre, with slow wobble of position,
    aim and roll (hand-held style).
    """
    s = (np.arange(n) + 0.5) / n
    ang = start_rad + arc_rad * s + _wobble(rng, s, 0.05)
    r = radius_m + _wobble(rng, s, 0.12)
    eye = np.stack(
        [
            center_xy[0] + r * np.cos(ang),
            center_xy[1] + r * np.sin(ang),
            height_m + _wobble(rng, s, 0.08),
        ],
        axis=1,
    )
    target = np.stack(
        [
            center_xy[0] + _wobble(rng, s, 0.25),
            center_xy[1] + _wobble(rng, s, 0.25),
            target_z + _wobble(rng, s, 0.1),
        ],
        axis=1,
    )
    return look_at(eye, target, _wobble(rng, s, 0.04))


__all__ = [
    "FRAME_RATE_HZ",
    "ROBOT_SPEED_M_S",
    "base_transforms",
    "handheld_poses",
    "look_at",
    "mount",
    "polyline_length",
    "resample",
    "robot_base_poses",
]
