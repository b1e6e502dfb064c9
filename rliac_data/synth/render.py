"""Ray-cast rendering of one view: RGB, Kinect depth, instance and class ids.

One ray per pixel through its centre (pinhole, no distortion) is cast into
open3d's CPU RaycastingScene (Embree). Ray directions are ``K^-1 (u, v, 1)``
rotated into the map, so the hit distance is the depth along the optical
axis. Colour = textured albedo x (ambient + room light + camera fill) x the
room's tint, times a fixed vignette, plus sensor noise.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rliac_data.camera import Camera
from rliac_data.synth.kinect import KinectModel
from rliac_data.synth.labels import GT_OF_SEMANTIC
from rliac_data.synth.scene import PLAIN, SceneGeometry

_NOISE_PAD = 32


@dataclass(frozen=True)
class Lighting:
    """Light of every room.

    Attributes:
        direction: Rx3 unit vectors from the lights towards the floor (map frame).
        gain: Rx3 colour gain per room (brightness and tint).
    """

    direction: np.ndarray
    gain: np.ndarray


@dataclass(frozen=True, eq=False)
class Rendered:
    """Raw rendering of one view (all HxW)."""

    rgb: np.ndarray  # uint8 HxWx3
    depth_mm: np.ndarray  # uint16, Kinect model, 0 = no reading
    depth_true_m: np.ndarray  # float32 exact depth along the optical axis, 0 = miss
    instance_id: np.ndarray  # int32, 0 = structure
    semantic: np.ndarray  # uint8 class codes
    gt_saliency: np.ndarray  # uint8 255 / 0 / 128


class Renderer:
    """Renders views of one scene with one camera.

    Args:
        geometry: the scene.
        camera: intrinsics (px).
        lighting: per-room lights.
        kinect: depth model.
        threads: Embree threads (1 = one core; 0 = all).
        seed: seed of the fixed sensor-noise pattern.
    """

    AMBIENT = 0.32
    DIFFUSE = 0.45
    FILL = 0.3

    def __init__(
        self,
        geometry: SceneGeometry,
        camera: Camera,
        lighting: Lighting,
        kinect: KinectModel,
        *,
        threads: int = 1,
        seed: Sequence[int] = (0,),
    ) -> None:
        self.geometry = geometry
        self.camera = camera
        self.lighting = lighting
        self.kinect = kinect
        self.threads = threads
        w, h = camera.width, camera.height
        u = (np.arange(w, dtype=np.float64) - camera.cx) / camera.fx
        v = (np.arange(h, dtype=np.float64) - camera.cy) / camera.fy
        uu, vv = np.meshgrid(u, v)
        self._dirs_cam = np.stack([uu, vv, np.ones_like(uu)], axis=-1).reshape(-1, 3)
        self._inv_norm = (1.0 / np.linalg.norm(self._dirs_cam, axis=1)).astype(np.float32)
        r2 = (uu**2 + vv**2) / max(float((u**2).max() + (v**2).max()), 1e-9)
        self._vignette = (1.0 - 0.25 * r2).astype(np.float32).reshape(-1, 1)
        rng = np.random.default_rng([*seed, 11])
        self._noise = rng.normal(0.0, 2.0, (h + _NOISE_PAD, w + _NOISE_PAD, 3)).astype(np.float32)
        self._rays = np.empty((h * w, 6), dtype=np.float32)

    def cast(self, pose_map_camera: np.ndarray) -> dict[str, np.ndarray]:
        """Raw ray results (flat arrays) for the camera at ``pose_map_camera``."""
        import open3d as o3d

        rot = pose_map_camera[:3, :3]
        self._rays[:, :3] = pose_map_camera[:3, 3]
        self._rays[:, 3:] = self._dirs_cam @ rot.T
        result = self.geometry.raycasting.cast_rays(
            o3d.core.Tensor.from_numpy(self._rays), nthreads=self.threads
        )
        return {k: v.numpy() for k, v in result.items()}

    def render(self, pose_map_camera: np.ndarray, rng: np.random.Generator) -> Rendered:
        """Render the view of the camera at ``pose_map_camera`` (4x4, optical frame in map)."""
        geo = self.geometry
        h, w = self.camera.height, self.camera.width
        hit = self.cast(pose_map_camera)
        t = hit["t_hit"]
        index = np.minimum(hit["geometry_ids"], geo.miss_index).astype(np.intp)
        finite = np.isfinite(t)
        z = np.where(finite, t, np.float32(0.0)).astype(np.float32)
        dirs = self._rays[:, 3:]
        normals = hit["primitive_normals"]
        ndot = np.einsum("ij,ij->i", normals, dirs)
        cos_inc = np.abs(ndot) * self._inv_norm
        # Face the normals towards the camera.
        normals = normals * np.where(ndot > 0, np.float32(-1.0), np.float32(1.0))[:, None]

        color = geo.color[index]
        textured = np.flatnonzero(geo.texture[index] != PLAIN)
        if textured.size:
            pts = self._rays[textured, :3] + z[textured, None] * dirs[textured]
            color[textured] = geo.albedo(pts, normals[textured], index[textured])
        room = geo.room[index]
        light = self.lighting.direction[room]
        diffuse = np.maximum(-np.einsum("ij,ij->i", normals, light), 0.0)
        shade = self.AMBIENT + self.DIFFUSE * diffuse + self.FILL * cos_inc
        shade = np.where(geo.emissive[index], np.float32(1.0), shade).astype(np.float32)
        rgb = color * (shade[:, None] * self._vignette) * self.lighting.gain[room]
        oy, ox = rng.integers(0, _NOISE_PAD, 2)
        rgb = rgb.reshape(h, w, 3) * np.float32(255.0) + self._noise[oy : oy + h, ox : ox + w]
        rgb8 = np.clip(rgb, 0.0, 255.0).astype(np.uint8)

        semantic = geo.semantic[index].reshape(h, w)
        instance = geo.instance[index].reshape(h, w)
        z2 = z.reshape(h, w)
        depth_mm = self.kinect.apply(
            z2, cos_inc.reshape(h, w), geo.no_depth[index].reshape(h, w), rng
        )
        return Rendered(
            rgb=rgb8,
            depth_mm=depth_mm,
            depth_true_m=z2,
            instance_id=instance,
            semantic=semantic,
            gt_saliency=GT_OF_SEMANTIC[semantic],
        )


__all__ = ["Lighting", "Rendered", "Renderer"]
