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

from rliac_data.synth import textures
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


@dataclass(frozen=True)
class Material:
    """Appearance of a part.

    Attributes:
        color: base albedo, linear RGB in [0, 1].
        texture: one of PLAIN, STRIPES, CHECKER, GRAIN, POSTER, WINDOW (the
            plain look) or a code of :mod:`rliac_data.synth.textures` (the lab look).
        scale_m: texture period (m).
        no_depth: the Kinect returns no reading on it (black / reflective).
        emissive: lit independently of the room light (windows, screens).
        variant: seed of a lab texture's own tile (per-instance variation).
        emission: radiance of an emissive lab part, relative to a white
            surface under the room's light (> 1 blows out).
        image: ``skimage.data`` photograph of a PHOTO texture.
        uv_rect: (a0, b0, a1, b1), the face coordinates (m, the two map axes
            the face's normal selects, see SceneGeometry) that the tile spans
            exactly once; None repeats the tile every ``scale_m``.
    """

    color: tuple[float, float, float]
    texture: int = PLAIN
    scale_m: float = 0.1
    no_depth: bool = False
    emissive: bool = False
    variant: int = 0
    emission: float = 1.0
    image: str = ""
    uv_rect: tuple[float, float, float, float] | None = None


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
    """Frozen parts plus lookup tables and the raycasting scene.

    Per-part tables (``semantic``, ``instance``, ``room``, ...) have one entry
    per part plus a last one for "no hit", so ``table[np.minimum(ids, n)]``
    works on raw ray results. Per-triangle tables are indexed by the global
    triangle number ``tri_offset[part] + primitive_id`` (last entry = no hit).
    Textures are tiles of an atlas (:data:`TILE` texels a side, albedo in
    linear RGB) repeated over the surface coordinates of each triangle.
    """

    TILE = 32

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
        self.no_depth = np.array([p.material.no_depth for p in parts] + [True], dtype=bool)
        self.emissive = np.array([p.material.emissive for p in parts] + [False], dtype=bool)
        counts = np.array([len(p.triangles) for p in parts] + [1], dtype=np.int64)
        self.tri_offset = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
        self.tri_part = np.repeat(np.arange(n + 1), counts)
        normals = [_face_normals(p.vertices, p.triangles) for p in parts]
        self.tri_normal = np.concatenate([*normals, np.zeros((1, 3), np.float32)])
        # Plane offsets n . v0 (m): a ray o + t d meets triangle k at
        # t = (tri_plane[k] - n_k . o) / (n_k . d).
        first = [p.vertices[p.triangles[:, 0]].astype(np.float64) for p in parts]
        offsets = [
            np.einsum("ij,ij->i", n.astype(np.float64), v)
            for n, v in zip(normals, first, strict=True)
        ]
        self.tri_plane = np.concatenate([*offsets, np.zeros(1)])
        self.miss_triangle = len(self.tri_plane) - 1
        # Surface axes: 0 -> (y, z) on x-facing faces, 1 -> (x, z), 2 -> (x, y).
        an = np.abs(self.tri_normal)
        self.tri_axis = np.where(
            an[:, 0] >= np.maximum(an[:, 1], an[:, 2]), 0, np.where(an[:, 2] >= an[:, 1], 2, 1)
        ).astype(np.uint8)
        self.emission = np.array([p.material.emission for p in parts] + [0.0], dtype=np.float32)
        self._noise_seed = tuple(int(v) for v in noise_seed)
        #: Whether any part has a lab texture (variable tile sizes, uv rectangles).
        self.lab_textures = bool((self.texture >= textures.FIRST_CODE).any())

    def __getattr__(self, name: str) -> Any:
        # The texture tables are built on first use: a lab building's tiles take
        # seconds and tens of MB, and generate() renders nothing yet.
        if name in _TEXTURE_TABLES:
            self._build_textures()
            return self.__dict__[name]
        msg = f"{type(self).__name__!r} object has no attribute {name!r}"
        raise AttributeError(msg)

    def _build_textures(self) -> None:
        rng = np.random.default_rng([*self._noise_seed, 7])
        tiles, tile_of_part, sizes, uv = self._atlas(rng)
        self.atlas = np.concatenate(tiles).reshape(-1, 3) if tiles else np.zeros((0, 3), np.float32)
        self.tile_of_part = tile_of_part
        # Per-triangle copies for one-gather lookups when rendering.
        part = self.tri_part
        self.tri_textured = tile_of_part[part] >= 0
        offsets = np.concatenate([[0], np.cumsum([len(t) for t in tiles])]).astype(np.int64)
        tile = np.maximum(tile_of_part, 0)
        self.tri_tile_base = offsets[tile][part] if tiles else np.zeros(len(part), np.int64)
        self.tri_tile_size = sizes[part]
        self.tri_uv = uv[part]  # (origin u, origin v, texels per m along u, along v)
        self.tri_texel_scale = self.tri_uv[:, 2].copy()

    def _atlas(
        self, rng: np.random.Generator
    ) -> tuple[list[np.ndarray], np.ndarray, np.ndarray, np.ndarray]:
        """Tiles (flattened), tile per part (-1 = plain colour), tile side per part, uv per part.

        Plain textures are 32-texel tiles drawn in part order from ``rng``;
        a lab texture gets one tile per distinct material, drawn from that
        material's own generator, so adding a part never changes another's.
        """
        from scipy.ndimage import gaussian_filter

        t = self.TILE
        tiles: list[np.ndarray] = []
        n = len(self.parts) + 1
        tile_of_part = np.full(n, -1, dtype=np.int64)
        sizes = np.full(n, t, dtype=np.int64)
        uv = np.zeros((n, 4), dtype=np.float32)
        uv[:, 2:] = t
        half = (np.arange(t) >= t // 2).astype(np.float32)
        known: dict[Material, int] = {}
        for i, part in enumerate(self.parts):
            mat = part.material
            if mat.texture == PLAIN:
                continue
            if mat.texture >= textures.FIRST_CODE:
                size = textures.TILE_SIZE[mat.texture]
                if mat not in known:
                    known[mat] = len(tiles)
                    tiles.append(self._lab_tile(mat, part).reshape(-1, 3))
                tile_of_part[i] = known[mat]
                sizes[i] = size
                if mat.uv_rect is None:
                    uv[i] = (0.0, 0.0, size / mat.scale_m, size / mat.scale_m)
                else:
                    a0, b0, a1, b1 = mat.uv_rect
                    uv[i] = (a0, b0, size / (a1 - a0), size / (b1 - b0))
                continue
            base = np.array(mat.color, dtype=np.float32)
            if mat.texture == STRIPES:  # two horizontal bands per tile
                k = np.broadcast_to((0.72 + 0.28 * half)[:, None], (t, t))
                tile, span = base * k[..., None], 2.0
            elif mat.texture == CHECKER:
                k = 0.7 + 0.3 * ((half[:, None] + half[None, :]) % 2)
                tile, span = base * k[..., None], 2.0
            elif mat.texture == GRAIN:
                noise = gaussian_filter(rng.random((t, t)), (3.0, 0.7), mode="wrap")
                noise = (noise - noise.min()) / max(float(np.ptp(noise)), 1e-9)
                tile, span = base * (0.7 + 0.6 * noise)[..., None], 4.0
            elif mat.texture == POSTER:  # 8 x 8 blocks of saturated colour
                blocks = POSTER_PALETTE[rng.integers(len(POSTER_PALETTE), size=(8, 8))]
                tile, span = np.repeat(np.repeat(blocks, t // 8, 0), t // 8, 1), 8.0
            else:  # WINDOW: one pane with its frame, lighter at the top
                pane = np.array([0.75, 0.87, 1.0], np.float32)
                tile = np.broadcast_to(pane, (t, t, 3)) * (0.85 + 0.15 * half)[:, None, None]
                bar = np.zeros((t, t), bool)
                bar[:2, :] = bar[:, :2] = True
                tile = np.where(bar[..., None], np.float32(0.15), tile)
                span = 1.0
            tile_of_part[i] = len(tiles)
            # texels per metre, as float32 like the lookup
            k32 = np.float32(1.0 / (mat.scale_m * span)) * np.float32(t)
            uv[i, 2:] = k32
            tiles.append(np.ascontiguousarray(tile, dtype=np.float32).reshape(-1, 3))
        return tiles, tile_of_part, sizes, uv

    def _lab_tile(self, mat: Material, part: Part) -> np.ndarray:
        aspect = 1.0
        if mat.uv_rect is not None:
            a0, b0, a1, b1 = mat.uv_rect
            aspect = abs(a1 - a0) / max(abs(b1 - b0), 1e-6)
        seed = [*self._noise_seed, 8, mat.texture, mat.variant]
        return textures.make_tile(
            mat.texture,
            mat.color,
            np.random.default_rng(seed),
            image=mat.image,
            aspect=aspect,
        )

    def __getstate__(self) -> dict[str, Any]:
        # The Embree scene cannot be pickled; it is rebuilt on first use, and so
        # are the texture tables (deterministic, and cheaper than pickling them).
        state = self.__dict__.copy()
        state.pop("raycasting", None)
        for name in _TEXTURE_TABLES:
            state.pop(name, None)
        return state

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

    def textured(self, tri: np.ndarray) -> np.ndarray:
        """Boolean mask of the global triangles ``tri`` whose part has a texture."""
        return np.take(self.tri_textured, tri, mode="clip")

    def texel(self, points: np.ndarray, tri: np.ndarray) -> np.ndarray:
        """Albedo (Nx3 float32) of textured triangles ``tri`` at ``points`` (Nx3, m)."""
        axis = np.take(self.tri_axis, tri, mode="clip")
        a = np.where(axis == 0, points[:, 1], points[:, 0])
        b = np.where(axis == 2, points[:, 1], points[:, 2])
        if not self.lab_textures:  # one tile size, no offsets: the plain look's lookup
            k = np.take(self.tri_texel_scale, tri, mode="clip")
            t = self.TILE
            u = np.floor(a * k).astype(np.int64) & (t - 1)
            v = np.floor(b * k).astype(np.int64) & (t - 1)
            flat = np.take(self.tri_tile_base, tri, mode="clip") + v * t + u
            return np.take(self.atlas, flat, axis=0, mode="clip")
        uv = np.take(self.tri_uv, tri, axis=0, mode="clip")
        size = np.take(self.tri_tile_size, tri, mode="clip")
        mask = size - 1
        u = np.floor((a - uv[:, 0]) * uv[:, 2]).astype(np.int64) & mask
        v = np.floor((b - uv[:, 1]) * uv[:, 3]).astype(np.int64) & mask
        flat = np.take(self.tri_tile_base, tri, mode="clip") + v * size + u
        return np.take(self.atlas, flat, axis=0, mode="clip")

    def albedo(self, points: np.ndarray, tri: np.ndarray) -> np.ndarray:
        """Albedo (Nx3 float32, linear 0..1) of global triangles ``tri`` at ``points`` (m)."""
        color = np.take(self.color, np.take(self.tri_part, tri, mode="clip"), axis=0)
        sel = np.flatnonzero(self.textured(tri))
        if sel.size:
            color[sel] = self.texel(points[sel], tri[sel])
        return color


#: Attributes of SceneGeometry built by _build_textures.
_TEXTURE_TABLES = frozenset(
    {
        "atlas",
        "tile_of_part",
        "tri_textured",
        "tri_tile_base",
        "tri_tile_size",
        "tri_uv",
        "tri_texel_scale",
    }
)


def _face_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    a, b, c = (vertices[triangles[:, k]].astype(np.float64) for k in range(3))
    n = np.cross(b - a, c - a)
    return (n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)).astype(np.float32)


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
