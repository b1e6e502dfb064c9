"""Ray-cast rendering of one view: RGB, Kinect depth, instance and class ids.

One ray per pixel through its centre (pinhole, no distortion) is cast into
open3d's CPU RaycastingScene (Embree). Ray directions are ``K^-1 (u, v, 1)``
rotated into the map, so the hit distance is the depth along the optical
axis. Colour = textured albedo x (ambient + room light) x the room's tint x
a camera fill light x a fixed vignette, plus sensor noise. Noise (colour
and depth) comes from fixed patterns of Gaussian deviates cut at a random
offset every frame, which costs a slice instead of drawing 300k numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from rliac_data.camera import Camera
from rliac_data.synth import textures
from rliac_data.synth.kinect import KinectModel
from rliac_data.synth.labels import GT_OF_SEMANTIC
from rliac_data.synth.lights import Lights
from rliac_data.synth.scene import SceneGeometry
from rliac_data.synth.sensor import Sensor, SensorModel, Shot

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

    Lighting that does not depend on the view (ambient + the room's light
    on each triangle, times the room's tint) is computed once per triangle;
    per pixel only the camera fill light ``0.75 + 0.35 |cos|`` (ray vs
    normal), the vignette and the textures remain.

    Args:
        geometry: the scene.
        camera: intrinsics (px).
        lighting: per-room lights.
        kinect: depth model.
        threads: Embree threads (1 = one core; 0 = all).
        seed: seed of the fixed sensor-noise pattern.
        sparse: cast every other pixel of every other row first and fill the
            pixels between samples that hit one triangle by intersecting that
            triangle's plane; cast the rest. False casts every pixel.
    """

    AMBIENT = 0.4
    DIFFUSE = 0.6

    def __init__(
        self,
        geometry: SceneGeometry,
        camera: Camera,
        lighting: Lighting,
        kinect: KinectModel,
        *,
        threads: int = 1,
        seed: Sequence[int] = (0,),
        sparse: bool = True,
    ) -> None:
        self.geometry = geometry
        self.camera = camera
        self.lighting = lighting
        self.kinect = kinect
        self.threads = threads
        self.sparse = sparse
        w, h = camera.width, camera.height
        u = (np.arange(w, dtype=np.float64) - camera.cx) / camera.fx
        v = (np.arange(h, dtype=np.float64) - camera.cy) / camera.fy
        uu, vv = np.meshgrid(u, v)
        dirs = np.stack([uu, vv, np.ones_like(uu)], axis=-1).reshape(-1, 3)
        self._dirs_cam = dirs.astype(np.float32)
        self._inv_norm = (1.0 / np.linalg.norm(dirs, axis=1)).astype(np.float32)
        r2 = (uu**2 + vv**2) / max(float((u**2).max() + (v**2).max()), 1e-9)
        self._vignette = (255.0 * (1.0 - 0.25 * r2)).astype(np.float32).reshape(-1)
        rng = np.random.default_rng([*seed, 11])
        self._noise = rng.normal(0.0, 2.0, (h + _NOISE_PAD, w + _NOISE_PAD, 3)).astype(np.float32)
        self._depth_noise = rng.standard_normal((h + _NOISE_PAD, w + _NOISE_PAD), np.float32)
        self._rays = np.empty((h * w, 6), dtype=np.float32)
        self._dirs_world = np.empty((h * w, 3), dtype=np.float32)
        part = geometry.tri_part
        room = geometry.room[part]
        facing = -np.einsum("ij,ij->i", geometry.tri_normal, lighting.direction[room])
        shade = self.AMBIENT + self.DIFFUSE * np.maximum(facing, 0.0)
        shade = np.where(geometry.emissive[part], 1.0, shade)
        self._tri_light = (lighting.gain[room] * shade[:, None]).astype(np.float32)
        self._tri_plain = (geometry.color[part] * self._tri_light).astype(np.float32)
        self._tri_textured = geometry.tri_textured

    def _cast(self, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(global triangle, hit distance) of Mx6 rays; misses -> miss triangle, inf."""
        import open3d as o3d

        hit = self.geometry.raycasting.cast_rays(
            o3d.core.Tensor.from_numpy(np.ascontiguousarray(rays)), nthreads=self.threads
        )
        gid = hit["geometry_ids"].numpy()
        # Misses carry INVALID_ID: mode="clip" maps them to the tables' last ("miss") entry.
        tri = np.take(self.geometry.tri_offset, gid, mode="clip") + hit["primitive_ids"].numpy()
        return np.minimum(tri, self.geometry.miss_triangle), hit["t_hit"].numpy()

    def cast(self, pose_map_camera: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every pixel's ray: (global triangle, hit distance) as flat arrays."""
        self._set_rays(pose_map_camera)
        return self._cast(self._rays)

    def _set_rays(self, pose_map_camera: np.ndarray) -> None:
        rot = pose_map_camera[:3, :3].astype(np.float32)
        np.matmul(self._dirs_cam, rot.T, out=self._dirs_world)
        self._rays[:, :3] = pose_map_camera[:3, 3]
        self._rays[:, 3:] = self._dirs_world

    def trace(self, pose_map_camera: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per pixel (flat): global triangle (int64), depth along the optical axis
        (float32 m, 0 = miss) and the dot product of triangle normal and ray
        (see :meth:`trace_sparse`)."""
        tri, z, ndot, _ = self.trace_sparse(pose_map_camera)
        return tri, z, ndot

    def trace_sparse(
        self, pose_map_camera: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
        """Per pixel (flat): global triangle (int64), depth along the optical axis
        (float32 m, 0 = miss) and the dot product of triangle normal and ray.

        Sparse mode: a ray is cast through every other pixel of every other
        row. A pixel between two samples of its row or column, or inside four
        samples, that all hit the same triangle lies inside that triangle's
        image (a convex polygon), so it gets the triangle and the depth where
        its ray meets the triangle's plane; every other pixel is cast. Only
        something thinner than 2 px between agreeing samples can be missed.

        Returns:
            (triangle, depth, normal . ray, the flat indices of the pixels
            that were cast on their own or None when every pixel was).
        """
        if not self.sparse:
            tri, t = self.cast(pose_map_camera)
            normals = np.take(self.geometry.tri_normal, tri, axis=0)
            ndot = np.einsum("ij,ij->i", normals, self._dirs_world)
            depth = np.where(np.isfinite(t), t, np.float32(0.0)).astype(np.float32)
            return tri, depth, ndot, None
        geo = self.geometry
        rot = pose_map_camera[:3, :3].astype(np.float32)
        np.matmul(self._dirs_cam, rot.T, out=self._dirs_world)
        origin = pose_map_camera[:3, 3]
        h, w = self.camera.height, self.camera.width
        samples = self._dirs_world.reshape(h, w, 3)[::2, ::2].reshape(-1, 3)
        tri_s, t_s = self._cast(_rays(origin, samples))
        h2, w2 = (h + 1) // 2, (w + 1) // 2
        pad = np.full((h2 + 1, w2 + 1), -1, dtype=np.int64)
        pad[:h2, :w2] = tri_s.reshape(h2, w2)
        a = pad[:h2, :w2]
        tri = np.full((h, w), -1, dtype=np.int64)
        tri[0::2, 0::2] = a
        right, down, diag = pad[:h2, 1:], pad[1:, :w2], pad[1:, 1:]
        ho, wo = h // 2, w // 2  # counts of odd rows / columns
        tri[0::2, 1::2] = np.where(a == right, a, -1)[:, :wo]
        tri[1::2, 0::2] = np.where(a == down, a, -1)[:ho, :]
        four = (a == right) & (a == down) & (a == diag)
        tri[1::2, 1::2] = np.where(four, a, -1)[:ho, :wo]
        tri = tri.reshape(-1)
        cast = np.flatnonzero(tri < 0)
        if cast.size:
            tri_c, t_c = self._cast(_rays(origin, np.take(self._dirs_world, cast, axis=0)))
            tri[cast] = tri_c
        # Depth from the plane of each pixel's triangle; the cast pixels keep Embree's.
        plane = (geo.tri_plane - geo.tri_normal @ origin).astype(np.float32)
        ndot = np.einsum("ij,ij->i", np.take(geo.tri_normal, tri, axis=0), self._dirs_world)
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.take(plane, tri) / ndot
        z.reshape(h, w)[0::2, 0::2] = t_s.reshape(h2, w2)
        if cast.size:
            z[cast] = t_c
        z[(tri == geo.miss_triangle) | ~np.isfinite(z)] = 0.0
        return tri, z.astype(np.float32, copy=False), ndot, cast

    def render(
        self, pose_map_camera: np.ndarray, rng: np.random.Generator, exposure: float = 1.0
    ) -> Rendered:
        """Render the view of the camera at ``pose_map_camera`` (4x4, optical frame in map).

        ``exposure`` scales the colour image (auto-exposure drift); depth is unaffected.
        """
        geo = self.geometry
        h, w = self.camera.height, self.camera.width
        tri, z, ndot = self.trace(pose_map_camera)
        gid = np.take(geo.tri_part, tri)
        dirs = self._dirs_world
        cos_inc = np.abs(ndot) * self._inv_norm

        color = np.take(self._tri_plain, tri, axis=0, mode="clip")
        textured = np.flatnonzero(np.take(self._tri_textured, tri, mode="clip"))
        if textured.size:
            sub = np.take(tri, textured)
            pts = np.take(dirs, textured, axis=0)
            pts *= np.take(z, textured)[:, None]
            pts += pose_map_camera[:3, 3].astype(np.float32)
            light = np.take(self._tri_light, sub, axis=0, mode="clip")
            color[textured] = geo.texel(pts, sub) * light
        fill = (np.float32(0.75) + np.float32(0.35) * cos_inc) * (
            self._vignette * np.float32(exposure)
        )
        oy, ox, dy, dx = rng.integers(0, _NOISE_PAD, 4)
        color *= fill[:, None]
        rgb = color.reshape(h, w, 3)
        rgb += self._noise[oy : oy + h, ox : ox + w]
        np.clip(rgb, 0.0, 255.0, out=rgb)
        rgb8 = rgb.astype(np.uint8)

        semantic = np.take(geo.semantic, gid, mode="clip").reshape(h, w)
        instance = np.take(geo.instance, gid, mode="clip").reshape(h, w)
        z2 = z.reshape(h, w)
        depth_noise = self._depth_noise[dy : dy + h, dx : dx + w]
        depth_mm = self.kinect.apply(
            z2,
            cos_inc.reshape(h, w),
            np.take(geo.no_depth, gid, mode="clip").reshape(h, w),
            depth_noise,
            self.camera.fx,
        )
        return Rendered(
            rgb=rgb8,
            depth_mm=depth_mm,
            depth_true_m=z2,
            instance_id=instance,
            semantic=semantic,
            gt_saliency=GT_OF_SEMANTIC[semantic],
        )


#: Specular reflectance of glossy lab materials (texture code -> share).
_GLOSS = {
    textures.TILES: 0.3,
    textures.METAL: 0.35,
    textures.PLASTIC: 0.15,
    textures.WHITEBOARD: 0.3,
}


class LabRenderer(Renderer):
    """Renders the ``lab`` look: lamps with cast shadows and a camera model.

    Radiance = textured albedo x the room light's colour x the irradiance
    of :meth:`Lights.irradiance` (ambient with falloff + the nearest lamps,
    shadow rays toward them); emissive parts (windows, screens) give their
    albedo x emission instead. The irradiance is computed where rays were
    cast (every other pixel of every other row, and every pixel cast on its
    own) and interpolated between samples that hit one triangle, like the
    depth; glossy materials (tiles, metal, plastic, whiteboards) add the
    lamps' highlights. :class:`~rliac_data.synth.sensor.Sensor` develops the radiance
    into the RGB frame. Depth and ground truth are the plain renderer's.

    Args:
        geometry, camera, lighting, kinect, threads, seed, sparse: as :class:`Renderer`.
        lights: the building's lamps and shading tables.
        sensor: the colour camera's parameters.
    """

    def __init__(
        self,
        geometry: SceneGeometry,
        camera: Camera,
        lighting: Lighting,
        kinect: KinectModel,
        lights: Lights,
        sensor: SensorModel,
        *,
        threads: int = 1,
        seed: Sequence[int] = (0,),
        sparse: bool = True,
    ) -> None:
        super().__init__(
            geometry, camera, lighting, kinect, threads=threads, seed=seed, sparse=sparse
        )
        self.lights = lights
        self.sensor = Sensor(sensor, camera.width, camera.height, camera.fx, [*seed, 17])
        part = geometry.tri_part
        emissive = geometry.emissive[part]
        tint = lights.room_color[np.minimum(geometry.room[part], len(lights.room_color) - 1)]
        gain = np.where(emissive[:, None], geometry.emission[part][:, None], tint)
        self._tri_gain = gain.astype(np.float32)
        self._tri_lab = (geometry.color[part] * gain).astype(np.float32)
        self._tri_emissive = emissive
        h, w = camera.height, camera.width
        self._grid = np.arange(h * w).reshape(h, w)[0::2, 0::2].ravel()
        gloss = np.array([_GLOSS.get(p.material.texture, 0.0) for p in geometry.parts] + [0.0])
        self._part_gloss = gloss.astype(np.float32)

    def _full(self, values: np.ndarray, cast: np.ndarray | None) -> np.ndarray:
        """Flat HxW values from those at the sample grid then the cast pixels."""
        if cast is None:
            return values
        h, w = self.camera.height, self.camera.width
        h2, w2 = (h + 1) // 2, (w + 1) // 2
        full = _fill_between_samples(values[: h2 * w2].reshape(h2, w2), h, w)
        full[cast] = values[h2 * w2 :]
        return full

    def render(
        self,
        pose_map_camera: np.ndarray,
        rng: np.random.Generator,
        exposure: float = 1.0,
        shot: Shot | None = None,
    ) -> Rendered:
        """Render the view of the camera at ``pose_map_camera`` (4x4, optical frame in map).

        ``shot`` carries the frame's exposure drift, white balance and motion
        (default: none); ``exposure`` multiplies its exposure.
        """
        geo = self.geometry
        h, w = self.camera.height, self.camera.width
        tri, z, ndot, cast = self.trace_sparse(pose_map_camera)
        gid = np.take(geo.tri_part, tri)
        dirs = self._dirs_world
        origin = pose_map_camera[:3, 3].astype(np.float32)
        where = np.arange(h * w) if cast is None else np.concatenate([self._grid, cast])
        t_e = np.take(tri, where)
        p_e = np.take(dirs, where, axis=0) * np.take(z, where)[:, None] + origin
        n_e = np.take(geo.tri_normal, t_e, axis=0)
        n_e *= np.where(np.take(ndot, where) > 0, np.float32(-1), np.float32(1))[:, None]
        part_e = np.take(geo.tri_part, t_e)
        irr, shine = self.lights.shade(
            geo.raycasting,
            p_e,
            n_e,
            np.take(geo.room, part_e),
            np.take(geo.semantic, part_e),
            self.threads,
            eye=origin,
            gloss=np.take(self._part_gloss, part_e),
        )
        light = self._full(irr, cast)
        highlight = None if shine is None or not shine.any() else self._full(shine, cast)
        emissive = np.take(self._tri_emissive, tri)
        light[emissive] = 1.0

        # Nearly every lab part is textured: look every pixel up, then fix the plain ones.
        pts = dirs * z[:, None]
        pts += origin
        color = geo.texel(pts, tri)
        color *= np.take(self._tri_gain, tri, axis=0, mode="clip")
        plain = np.flatnonzero(~np.take(geo.tri_textured, tri, mode="clip"))
        if plain.size:
            color[plain] = np.take(self._tri_lab, np.take(tri, plain), axis=0, mode="clip")
        color *= light[:, None]
        if highlight is not None:
            highlight[emissive] = 0.0
            color += highlight[:, None]  # the lamp's own colour, near white
        hit = z[::16]
        median = float(np.median(hit[hit > 0])) if (hit > 0).any() else 2.0
        if shot is None:
            shot = Shot()
        if exposure != 1.0:
            shot = replace(shot, exposure=shot.exposure * exposure)
        rgb8 = self.sensor.develop(color.reshape(h, w, 3), shot, median, rng)

        semantic = np.take(geo.semantic, gid, mode="clip").reshape(h, w)
        instance = np.take(geo.instance, gid, mode="clip").reshape(h, w)
        z2 = z.reshape(h, w)
        dy, dx = rng.integers(0, _NOISE_PAD, 2)
        depth_mm = self.kinect.apply(
            z2,
            (np.abs(ndot) * self._inv_norm).reshape(h, w),
            np.take(geo.no_depth, gid, mode="clip").reshape(h, w),
            self._depth_noise[dy : dy + h, dx : dx + w],
            self.camera.fx,
        )
        return Rendered(
            rgb=rgb8,
            depth_mm=depth_mm,
            depth_true_m=z2,
            instance_id=instance,
            semantic=semantic,
            gt_saliency=GT_OF_SEMANTIC[semantic],
        )


def _fill_between_samples(grid: np.ndarray, h: int, w: int) -> np.ndarray:
    """Flat HxW values from samples at every other pixel of every other row (bilinear).

    Pixels without two (or four) neighbouring samples take edge-replicated
    values; the renderer overwrites them, they were cast on their own.
    """
    h2, w2 = grid.shape
    ho, wo = h // 2, w // 2
    g = np.pad(grid, ((0, 1), (0, 1)), mode="edge")
    out = np.empty((h, w), np.float32)
    out[0::2, 0::2] = grid
    out[0::2, 1::2] = 0.5 * (g[:h2, :wo] + g[:h2, 1 : wo + 1])
    out[1::2, 0::2] = 0.5 * (g[:ho, :w2] + g[1 : ho + 1, :w2])
    out[1::2, 1::2] = 0.25 * (
        g[:ho, :wo] + g[:ho, 1 : wo + 1] + g[1 : ho + 1, :wo] + g[1 : ho + 1, 1 : wo + 1]
    )
    return out.reshape(-1)


def _rays(origin: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Mx6 float32 rays (origin, direction) for open3d."""
    rays = np.empty((len(directions), 6), dtype=np.float32)
    rays[:, :3] = origin
    rays[:, 3:] = directions
    return rays


def keep_freed_memory() -> bool:
    """Ask glibc to keep freed large blocks for reuse instead of unmapping them.

    A frame allocates tens of MB of short-lived arrays; with glibc's
    defaults each of them is a fresh mmap whose pages fault in on first
    touch, which costs about 15 % of the rendering time. This raises the
    mmap threshold to 32 MiB and the trim threshold to 1 GiB for the whole
    process (the memory stays with the process). The ``synth`` command and
    the benchmark call it; library users may. Returns False where it does
    not apply (not glibc).
    """
    import ctypes
    import ctypes.util

    name = ctypes.util.find_library("c")
    if name is None:
        return False
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3
    ok = mallopt(m_mmap_threshold, 32 * 1024 * 1024) == 1
    return bool(ok and mallopt(m_trim_threshold, 1024 * 1024 * 1024) == 1)


__all__ = ["LabRenderer", "Lighting", "Rendered", "Renderer", "keep_freed_memory"]
