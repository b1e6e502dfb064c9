"""Analytic depth scenes for the segmentation tests: exact ray casting, no generator.

World frame: x right, y forward, z up (m); the camera is at (0, 0, height)
looking along +y, tilted down by ``tilt_deg``. A scene is a floor (z = 0),
optional walls ``y = const`` and axis-aligned boxes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rliac_data.camera import Camera

NONE, FLOOR, WALL = 0, 1, 2
#: Label of box i in the label image.
FIRST_BOX = 3


@dataclass(frozen=True)
class Scene:
    """Boxes as (x0, y0, z0, x1, y1, z1) in the world frame (m)."""

    height_m: float = 1.0
    tilt_deg: float = 20.0
    boxes: tuple[tuple[float, float, float, float, float, float], ...] = ()
    walls_y_m: tuple[float, ...] = ()
    extra_walls_x_m: tuple[float, ...] = field(default=())

    def rotation(self) -> np.ndarray:
        """3x3 camera optical frame -> world rotation."""
        t = np.deg2rad(self.tilt_deg)
        x = np.array([1.0, 0.0, 0.0])
        z = np.array([0.0, np.cos(t), -np.sin(t)])
        y = np.cross(z, x)
        return np.stack([x, y, z], axis=1)

    def floor_plane_camera(self) -> tuple[float, float, float, float]:
        """The floor as (a, b, c, d) in the camera frame, normal up, d = camera height."""
        up = self.rotation().T @ np.array([0.0, 0.0, 1.0])
        return (float(up[0]), float(up[1]), float(up[2]), self.height_m)

    def pose_map_camera(self) -> np.ndarray:
        """4x4 camera pose in the world frame."""
        pose = np.eye(4)
        pose[:3, :3] = self.rotation()
        pose[2, 3] = self.height_m
        return pose

    def render(self, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
        """Exact depth (HxW uint16 mm, 0 = no hit) and labels (HxW int)."""
        h, w = camera.height, camera.width
        u, v = np.meshgrid(np.arange(w), np.arange(h))
        rays_c = np.stack(
            [(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, np.ones_like(u, float)], -1
        )
        d = rays_c @ self.rotation().T  # world directions, t along them = optical depth
        origin = np.array([0.0, 0.0, self.height_m])
        best = np.full((h, w), np.inf)
        label = np.zeros((h, w), dtype=np.int64)

        def take(t: np.ndarray, code: int) -> None:
            better = (t > 1e-6) & (t < best)
            best[better] = t[better]
            label[better] = code

        with np.errstate(divide="ignore", invalid="ignore"):
            take(np.where(d[..., 2] < 0, -origin[2] / d[..., 2], np.inf), FLOOR)
            for y_wall in self.walls_y_m:
                take(np.where(d[..., 1] > 0, (y_wall - origin[1]) / d[..., 1], np.inf), WALL)
            for x_wall in self.extra_walls_x_m:
                t = (x_wall - origin[0]) / d[..., 0]
                take(np.where(np.isfinite(t), t, np.inf), WALL)
            for i, (x0, y0, z0, x1, y1, z1) in enumerate(self.boxes):
                lo = (np.array([x0, y0, z0]) - origin) / d
                hi = (np.array([x1, y1, z1]) - origin) / d
                t_near = np.nanmax(np.minimum(lo, hi), axis=-1)
                t_far = np.nanmin(np.maximum(lo, hi), axis=-1)
                hit = (t_near <= t_far) & (t_far > 0)
                take(np.where(hit, t_near, np.inf), FIRST_BOX + i)
        depth_mm = np.where(np.isfinite(best), np.round(best * 1000.0), 0)
        depth_mm = np.clip(depth_mm, 0, 65535).astype(np.uint16)
        label[depth_mm == 0] = NONE
        return depth_mm, label


def box_bbox(labels: np.ndarray, code: int) -> tuple[int, int, int, int]:
    """Pixel bbox (x_min, y_min, x_max, y_max), edges inclusive-exclusive, of a label."""
    rows, cols = np.nonzero(labels == code)
    return int(cols.min()), int(rows.min()), int(cols.max()) + 1, int(rows.max()) + 1
