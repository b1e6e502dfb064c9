"""Ceiling lights of the ``lab`` look: placement, cast shadows and ambient falloff.

Each room has a grid of point lights just under its ceiling (about one per
3.2 x 3.2 m), with a colour temperature and a brightness of its own; some
lamps are off. A surface point receives

    E = fill(room) x ao(p) + sum over its K nearest lamps of
        power x max(0, n . l) / (d^2 + 0.3) x visible(p, lamp)

where visibility comes from open3d shadow rays (``test_occlusions``) from
the point toward each lamp, so objects cast shadows on floors, tables and
walls; glossy surfaces (tiles, metal, plastic) also show the lamps'
highlights. ``ao`` darkens the ambient term in corners, along the foot of walls
and under furniture: a Gaussian blur (0.3 m) of the occupancy grid, read
10 cm off the surface along its normal, weighted by the nearness of floor
and ceiling. The other lamps of the room are part of the fill.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rliac_data.synth.labels import FLOOR
from rliac_data.synth.plans import RESOLUTION_M, FloorPlan, Rect

#: Lamps per point that cast shadows.
NEAREST = 2
#: Spacing of the lamp grid (m).
SPACING_M = 3.2
#: Blur of the occupancy grid for the ambient falloff (m).
AO_SIGMA_M = 0.3
#: Blinn-Phong exponent of the highlights on glossy surfaces.
SHININESS = 40


@dataclass(frozen=True, eq=False)
class Lights:
    """The lamps of a building and the lookup tables of its shading (map frame, m).

    Attributes:
        position_m: Lx3 lamp positions (a last lamp of power 0 pads rooms without one).
        power: L irradiance of a surface facing the lamp at 1 m (relative units).
        room_color: Rx3 colour of each room's light (mean 1).
        room_fill: R ambient level of each room.
        nearest: KxHxW lamp indices of the K nearest lamps of each plan cell's room.
        occupancy_blur: HxW blurred occupancy (walls, outside and furniture footprints).
        wall_blur: HxW the same without furniture.
        origin_xy: map position of cell (0, 0)'s corner (m).
        height_m: ceiling height (m).
    """

    position_m: np.ndarray
    power: np.ndarray
    room_color: np.ndarray
    room_fill: np.ndarray
    nearest: np.ndarray
    occupancy_blur: np.ndarray
    wall_blur: np.ndarray
    origin_xy: tuple[float, float]
    height_m: float

    def cells(self, xy: np.ndarray) -> np.ndarray:
        """Flat plan-cell index of Nx2 map points (m), clipped to the grid."""
        h, w = self.wall_blur.shape
        col = np.clip(
            ((xy[:, 0] - self.origin_xy[0]) * (1 / RESOLUTION_M)).astype(np.int64), 0, w - 1
        )
        row = np.clip(
            ((xy[:, 1] - self.origin_xy[1]) * (1 / RESOLUTION_M)).astype(np.int64), 0, h - 1
        )
        return row * w + col

    def irradiance(
        self,
        scene: object,
        points: np.ndarray,
        normals: np.ndarray,
        room: np.ndarray,
        semantic: np.ndarray,
        threads: int = 1,
    ) -> np.ndarray:
        """Light reaching Nx3 surface points (m): :meth:`shade` without highlights."""
        return self.shade(scene, points, normals, room, semantic, threads)[0]

    def shade(
        self,
        scene: object,
        points: np.ndarray,
        normals: np.ndarray,
        room: np.ndarray,
        semantic: np.ndarray,
        threads: int = 1,
        *,
        eye: np.ndarray | None = None,
        gloss: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Light reaching Nx3 surface points (m) with unit normals facing the camera.

        With ``eye`` (the camera position, m) and ``gloss`` (N specular
        reflectances), also the lamps' highlights seen from the eye
        (Blinn-Phong, exponent :data:`SHININESS`, from the nearest lamp where the
        point sees it).

        Args:
            scene: the open3d RaycastingScene of the building (shadow rays).
            points: Nx3 float32 surface points (map frame, m).
            normals: Nx3 float32 unit normals, on the camera's side of the surface.
            room: N room index of each point's part.
            semantic: N class code of each point's part (floors read the
                furniture's occupancy for the ambient falloff).
            threads: Embree threads.

        Returns:
            (N float32 irradiance, relative units: a white floor under a lamp
            is about 1; N float32 highlight radiance or None without ``eye``).
        """
        import open3d as o3d

        off = points[:, :2] + np.float32(0.1) * normals[:, :2]
        cell = self.cells(off)
        occ = np.where(
            semantic == FLOOR,
            np.take(self.occupancy_blur, cell),
            np.take(self.wall_blur, cell),
        )
        z = points[:, 2]
        near = np.exp(-np.maximum(z, 0) / np.float32(0.35)) + np.exp(
            -np.maximum(self.height_m - z, 0) / np.float32(0.35)
        )
        ao = 1.0 - 0.6 * occ * (0.4 + 0.6 * np.minimum(near, 1.0))
        light = (np.take(self.room_fill, room) * ao).astype(np.float32)
        highlight = None if eye is None or gloss is None else np.zeros(len(points), np.float32)
        own = self.cells(points[:, :2])
        origin = points + np.float32(0.004) * normals
        for k in range(self.nearest.shape[0]):
            lamp = np.take(self.nearest[k], own)
            vec = np.take(self.position_m, lamp, axis=0) - points
            d2 = np.einsum("ij,ij->i", vec, vec)
            cos = np.einsum("ij,ij->i", vec, normals) / np.sqrt(np.maximum(d2, 1e-6))
            power = np.take(self.power, lamp)
            lit = np.flatnonzero((cos > 0) & (power > 0))
            if lit.size == 0:
                continue
            rays = np.empty((lit.size, 6), np.float32)
            rays[:, :3] = np.take(origin, lit, axis=0)
            rays[:, 3:] = np.take(vec, lit, axis=0)
            occluded = scene.test_occlusions(  # type: ignore[attr-defined]
                o3d.core.Tensor.from_numpy(rays), tnear=0.0, tfar=0.999, nthreads=threads
            ).numpy()
            keep = lit[~occluded]
            falloff = np.take(power, keep) / (np.take(d2, keep) + np.float32(0.3))
            light[keep] += falloff * np.take(cos, keep)
            if k == 0 and highlight is not None and gloss is not None and eye is not None:
                shiny = np.flatnonzero(np.take(gloss, keep) > 0)
                if shiny.size:
                    at = keep[shiny]
                    p = np.take(points, at, axis=0)
                    to_eye = eye.astype(np.float32) - p
                    to_eye /= np.linalg.norm(to_eye, axis=1, keepdims=True)
                    half = np.take(vec, at, axis=0) / np.sqrt(np.take(d2, at))[:, None] + to_eye
                    half /= np.maximum(np.linalg.norm(half, axis=1, keepdims=True), 1e-6)
                    nh = np.maximum(np.einsum("ij,ij->i", half, np.take(normals, at, axis=0)), 0)
                    norm = np.float32((SHININESS + 8) / (8 * np.pi))
                    highlight[at] += np.take(gloss, at) * norm * nh**SHININESS * falloff[shiny]
        return light, highlight


def ceiling_lights(
    plan: FloorPlan, obstacles: list[Rect], rng: np.random.Generator, nearest: int = NEAREST
) -> Lights:
    """Lamps under the ceiling of every room of ``plan`` and the shading tables.

    Args:
        plan: the floor plan (rooms, walls, ceiling height).
        obstacles: furniture footprints (m) for the ambient falloff on floors.
        rng: the look's generator (brightness, colour, lamps switched off).
        nearest: lamps per point that cast shadows.
    """
    from scipy.ndimage import gaussian_filter

    h = plan.height_m
    positions: list[tuple[float, float, float]] = []
    power: list[float] = []
    owner: list[int] = []
    rooms = len(plan.rooms)
    warm = np.array([1.0, 0.84, 0.66])
    cool = np.array([0.9, 0.97, 1.08])
    temperature = rng.uniform(0, 1, rooms)
    color = warm[None] * (1 - temperature[:, None]) + cool[None] * temperature[:, None]
    color /= color.mean(axis=1, keepdims=True)
    fill = rng.uniform(0.2, 0.32, rooms)
    for i, room in enumerate(plan.rooms):
        r = room.rect
        nx = max(1, round(r.width / SPACING_M))
        ny = max(1, round(r.depth / SPACING_M))
        level = rng.uniform(0.75, 1.25)
        for gx in range(nx):
            for gy in range(ny):
                x = r.x0 + (gx + 0.5) * r.width / nx + rng.uniform(-0.2, 0.2)
                y = r.y0 + (gy + 0.5) * r.depth / ny + rng.uniform(-0.2, 0.2)
                on = rng.random() > 0.06
                positions.append((x, y, h - 0.03))
                power.append(float(4.0 * level * rng.uniform(0.85, 1.15)) if on else 0.0)
                owner.append(i)
    positions.append((0.0, 0.0, h))
    power.append(0.0)
    pos = np.array(positions, np.float32)
    own = np.array(owner)
    free, wall, _ = plan.rasters()
    b = plan.bounds
    gh, gw = free.shape
    cy, cx = np.mgrid[0:gh, 0:gw]
    centres = np.column_stack(
        [b.x0 + (cx.ravel() + 0.5) * RESOLUTION_M, b.y0 + (cy.ravel() + 0.5) * RESOLUTION_M]
    )
    # Surfaces lie on free cells and the wall band: the rest keeps the pad lamp.
    inside = np.flatnonzero((free | wall).ravel())
    cell_room = np.full(gh * gw, -1, dtype=np.int64)
    cell_room[inside] = plan.room_at(centres[inside])
    table = np.full((gh * gw, nearest), len(pos) - 1, dtype=np.int32)
    for i in range(rooms):
        mine = np.flatnonzero(own == i)
        cells = np.flatnonzero(cell_room == i)
        if mine.size == 0 or cells.size == 0:
            continue
        diff = centres[cells, None, :] - pos[None, mine, :2]
        d2 = np.einsum("ijk,ijk->ij", diff, diff)
        order = np.argsort(d2, axis=1, kind="stable")[:, :nearest]
        table[cells, : order.shape[1]] = mine[order]
    grid = plan.grid(obstacles).data
    walls_only = plan.grid().data
    sigma = AO_SIGMA_M / RESOLUTION_M
    occ = gaussian_filter((grid != 0).astype(np.float32), sigma)
    occ_walls = gaussian_filter((walls_only != 0).astype(np.float32), sigma)
    return Lights(
        position_m=pos,
        power=np.array(power, np.float32),
        room_color=color.astype(np.float32),
        room_fill=fill.astype(np.float32),
        nearest=np.ascontiguousarray(table.T.reshape(nearest, gh, gw)),
        occupancy_blur=occ.astype(np.float32),
        wall_blur=occ_walls.astype(np.float32),
        origin_xy=(b.x0, b.y0),
        height_m=h,
    )


__all__ = ["AO_SIGMA_M", "NEAREST", "SHININESS", "SPACING_M", "Lights", "ceiling_lights"]
