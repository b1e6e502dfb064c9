"""Triangle-mesh scenes of the synthetic buildings and their surface appearance.

A scene is a list of *parts* (one open3d mesh each, map frame, metres, z up,
floor at z = 0). Every part carries a semantic class, an instance id (0 for
structure), a room index (for the lighting) and a :class:`Material`. The
RaycastingScene is built lazily, so constructing a building stays cheap.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rliac_data.synth.labels import OBJECT

#: Texture codes of :class:`Material` (procedural, from surface coordinates in m).
PLAIN = 0
STRIPES = 1
CHECKER = 2
GRAIN = 3
POSTER = 4
WINDOW = 5

#: Saturated colours for posters (linear RGB 0..1).
POSTER_PALETTE = np.array(
    [
        [0.9, 0.1, 0.1],
        [0.1, 0.5, 0.9],
        [0.95, 0.8, 0.1],
        [0.1, 0.7, 0.2],
        [0.95, 0.95, 0.95],
        [0.1, 0.1, 0.1],
        [0.8, 0.2, 0.7],
        [1.0, 0.5, 0.0],
    ],
    dtype=np.float32,
)

_NOISE_SIZE = 256


@dataclass(frozen=True)
class Material:
    """Appearance of a part.

    Attributes:
        color: base albedo, linear RGB in [0, 1].
        texture: one of PLAIN, STRIPES, CHECKER, GRAIN, POSTER, WINDOW.
        scale_m: texture period (m).
        no_depth: the Kinect returns no reading on it (black / reflective).
        emissive: lit independently of the room light (windows).
    """

    color: tuple[float, float, float]
    texture: int = PLAIN
    scale_m: float = 0.1
    no_depth: bool = False
    emissive: bool = False


@dataclass(frozen=True)
class Part:
    """One mesh of the scene (map frame, metres)."""

    vertices: np.ndarray  # Vx3 float32
    triangles: np.ndarray  # Tx3 uint32
    semantic: int
    instance: int
    room: int
    material: Material


@dataclass(frozen=True)
class SceneObject:
    """Ground-truth record of one object or distractor instance.

    Attributes:
        instance: instance id as in ``SyntheticView.instance_id`` (>= 1).
        label: class name (chair, box, mug, poster, ...).
        semantic: semantic code (OBJECT for salient things).
        room: index of the room it stands in.
        center_m: centre of its bounding box (map frame, m).
        size_m: bounding-box extent (x, y, z) (m).
        no_depth: whether it returns no depth.
    """

    instance: int
    label: str
    semantic: int
    room: int
    center_m: tuple[float, float, float]
    size_m: tuple[float, float, float]
    no_depth: bool = False

    @property
    def salient(self) -> bool:
        """True for objects standing on the floor or a table."""
        return self.semantic == OBJECT


def box_mesh(lo: Sequence[float], hi: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of the axis-aligned box [lo, hi] (m)."""
    import open3d as o3d

    lo_a = np.asarray(lo, dtype=np.float64)
    size = np.asarray(hi, dtype=np.float64) - lo_a
    mesh = o3d.geometry.TriangleMesh.create_box(float(size[0]), float(size[1]), float(size[2]))
    mesh.translate(lo_a)
    return np.asarray(mesh.vertices, np.float32), np.asarray(mesh.triangles, np.uint32)


def cylinder_mesh(
    center_xy: Sequence[float], z0: float, z1: float, radius: float, resolution: int = 20
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a vertical cylinder (m)."""
    import open3d as o3d

    mesh = o3d.geometry.TriangleMesh.create_cylinder(
        radius=radius, height=z1 - z0, resolution=resolution, split=1
    )
    mesh.translate((center_xy[0], center_xy[1], (z0 + z1) / 2.0))
    return np.asarray(mesh.vertices, np.float32), np.asarray(mesh.triangles, np.uint32)


class SceneBuilder:
    """Collects parts and object records; :meth:`build` freezes them."""

    def __init__(self) -> None:
        self.parts: list[Part] = []
        self.objects: list[SceneObject] = []
        self._next_instance = 1

    def new_instance(
        self,
        label: str,
        semantic: int,
        room: int,
        lo: Sequence[float],
        hi: Sequence[float],
        *,
        no_depth: bool = False,
    ) -> int:
        """Reserve an instance id and record its bounding box lo..hi (m)."""
        inst = self._next_instance
        self._next_instance += 1
        lo_a, hi_a = np.asarray(lo, float), np.asarray(hi, float)
        center = tuple(float(v) for v in (lo_a + hi_a) / 2)
        size = tuple(float(v) for v in hi_a - lo_a)
        self.objects.append(
            SceneObject(inst, label, semantic, room, center, size, no_depth)  # type: ignore[arg-type]
        )
        return inst

    def add_box(
        self,
        lo: Sequence[float],
        hi: Sequence[float],
        *,
        semantic: int,
        material: Material,
        room: int,
        instance: int = 0,
    ) -> None:
        """Add the axis-aligned box [lo, hi] (m)."""
        v, t = box_mesh(lo, hi)
        self.parts.append(Part(v, t, semantic, instance, room, material))

    def add_cylinder(
        self,
        center_xy: Sequence[float],
        z0: float,
        z1: float,
        radius: float,
        *,
        semantic: int,
        material: Material,
        room: int,
        instance: int = 0,
    ) -> None:
        """Add a vertical cylinder standing on z0 (m)."""
        v, t = cylinder_mesh(center_xy, z0, z1, radius)
        self.parts.append(Part(v, t, semantic, instance, room, material))

    def build(self, noise_seed: Sequence[int]) -> SceneGeometry:
        """Freeze the parts into a :class:`SceneGeometry`."""
        return SceneGeometry(tuple(self.parts), tuple(self.objects), noise_seed)


class SceneGeometry:
    """Frozen parts plus per-geometry lookup tables and the raycasting scene.

    Lookup arrays have one entry per part and a last entry for "no hit", so
    ``table[np.minimum(geometry_ids, n)]`` works on raw ray results.
    """

    def __init__(
        self, parts: tuple[Part, ...], objects: tuple[SceneObject, ...], noise_seed: Sequence[int]
    ) -> None:
        self.parts = parts
        self.objects = objects
        n = len(parts)
        self.miss_index = n
        self.semantic = np.array([p.semantic for p in parts] + [0], dtype=np.uint8)
        self.instance = np.array([p.instance for p in parts] + [0], dtype=np.int32)
        self.room = np.array([p.room for p in parts] + [0], dtype=np.int32)
        self.color = np.array(
            [p.material.color for p in parts] + [(0.0, 0.0, 0.0)], dtype=np.float32
        )
        self.texture = np.array([p.material.texture for p in parts] + [PLAIN], dtype=np.uint8)
        self.inv_scale = np.array(
            [1.0 / p.material.scale_m for p in parts] + [1.0], dtype=np.float32
        )
        self.no_depth = np.array([p.material.no_depth for p in parts] + [True], dtype=bool)
        self.emissive = np.array([p.material.emissive for p in parts] + [False], dtype=bool)
        rng = np.random.default_rng([*noise_seed, 7])
        from scipy.ndimage import gaussian_filter

        noise = gaussian_filter(rng.random((_NOISE_SIZE, _NOISE_SIZE)), 3.0, mode="wrap")
        noise = (noise - noise.min()) / max(float(np.ptp(noise)), 1e-9)
        self.noise = noise.astype(np.float32)

    @functools.cached_property
    def raycasting(self) -> Any:
        """The open3d RaycastingScene holding every part (geometry id = part index)."""
        import open3d as o3d

        scene = o3d.t.geometry.RaycastingScene()
        for part in self.parts:
            scene.add_triangles(
                o3d.core.Tensor.from_numpy(part.vertices),
                o3d.core.Tensor.from_numpy(part.triangles),
            )
        return scene

    def albedo(self, points: np.ndarray, normals: np.ndarray, index: np.ndarray) -> np.ndarray:
        """Textured albedo (Nx3 float32, linear 0..1) at surface points.

        Args:
            points: Nx3 hit points (map frame, m).
            normals: Nx3 surface normals (map frame).
            index: N part indices (``miss_index`` for no hit).
        """
        color = self.color[index]
        tex = self.texture[index]
        textured = np.flatnonzero(tex != PLAIN)
        if textured.size == 0:
            return color
        p = points[textured]
        n = np.abs(normals[textured])
        sub = index[textured]
        k = self.inv_scale[sub]
        # Surface coordinates (a, b): drop the axis the normal points along; b is
        # height on walls so that stripes run horizontally.
        on_x = n[:, 0] >= np.maximum(n[:, 1], n[:, 2])
        on_z = ~on_x & (n[:, 2] >= n[:, 1])
        a = np.where(on_x, p[:, 1], p[:, 0]) * k
        b = np.where(on_z, p[:, 1], p[:, 2]) * k
        t = tex[textured]
        out = color[textured]
        ia = np.floor(a).astype(np.int64)
        ib = np.floor(b).astype(np.int64)
        m = t == STRIPES
        if m.any():
            out[m] *= (0.72 + 0.28 * (ib[m] & 1))[:, None]
        m = t == CHECKER
        if m.any():
            out[m] *= (0.7 + 0.3 * ((ia[m] + ib[m]) & 1))[:, None]
        m = t == GRAIN
        if m.any():
            u = (a[m] * 24.0).astype(np.int64) % _NOISE_SIZE
            v = (b[m] * 96.0).astype(np.int64) % _NOISE_SIZE
            out[m] *= (0.7 + 0.6 * self.noise[v, u])[:, None]
        m = t == POSTER
        if m.any():
            h = (ia[m] * 73856093) ^ (ib[m] * 19349663) ^ (sub[m].astype(np.int64) * 83492791)
            out[m] = POSTER_PALETTE[h % len(POSTER_PALETTE)]
        m = t == WINDOW
        if m.any():
            fa, fb = a[m] - ia[m], b[m] - ib[m]
            bar = (fa < 0.06) | (fb < 0.06)
            sky = np.array([0.75, 0.87, 1.0], np.float32) * (0.85 + 0.15 * (fb[:, None] > 0.5))
            out[m] = np.where(bar[:, None], np.float32(0.15), sky)
        color[textured] = out
        return color


__all__ = [
    "CHECKER",
    "GRAIN",
    "PLAIN",
    "POSTER",
    "STRIPES",
    "WINDOW",
    "Material",
    "Part",
    "SceneBuilder",
    "SceneGeometry",
    "SceneObject",
    "box_mesh",
    "cylinder_mesh",
]
