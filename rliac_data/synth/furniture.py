"""Furniture, objects and wall distractors, built from boxes and cylinders.

Floor objects (robot buildings) have sizes inside the floor segmentation
profile (0.2-1.5 m); tabletop objects inside the tabletop profile
(0.08-0.8 m). Every builder returns the footprint it occupies on its
support (m, map frame) so that placement can keep objects apart.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from rliac_data.synth.labels import OBJECT, SUPPORT, TABLE
from rliac_data.synth.plans import Rect
from rliac_data.synth.scene import (
    CHECKER,
    GRAIN,
    PLAIN,
    POSTER,
    STRIPES,
    WINDOW,
    Material,
    SceneBuilder,
)

#: Share of objects made of black / reflective material (no depth).
NO_DEPTH_SHARE = 0.12

_VIVID = [
    (0.85, 0.15, 0.12),
    (0.12, 0.35, 0.8),
    (0.95, 0.75, 0.1),
    (0.15, 0.6, 0.25),
    (0.6, 0.2, 0.65),
    (0.95, 0.45, 0.1),
    (0.1, 0.6, 0.65),
    (0.9, 0.9, 0.88),
    (0.25, 0.25, 0.28),
]
_WOOD = [(0.62, 0.45, 0.28), (0.75, 0.6, 0.42), (0.45, 0.3, 0.2), (0.85, 0.8, 0.7)]
_CARDBOARD = (0.66, 0.5, 0.32)
_BLACK = Material((0.04, 0.04, 0.05), PLAIN, no_depth=True)
_CHROME = Material((0.55, 0.57, 0.6), STRIPES, 0.02, no_depth=True)


def _vivid(rng: np.random.Generator, texture: int = PLAIN, scale: float = 0.1) -> Material:
    c = _VIVID[int(rng.integers(len(_VIVID)))]
    jitter = rng.uniform(0.9, 1.1, 3)
    return Material(tuple(float(v) for v in np.clip(np.array(c) * jitter, 0, 1)), texture, scale)  # type: ignore[arg-type]


def _wood(rng: np.random.Generator) -> Material:
    return Material(_WOOD[int(rng.integers(len(_WOOD)))], GRAIN, 0.5)


def _maybe_no_depth(rng: np.random.Generator, material: Material) -> Material:
    if rng.random() < NO_DEPTH_SHARE:
        return _BLACK if rng.random() < 0.6 else _CHROME
    return material


# -- floor objects: f(builder, rng, room, x, y) -> footprint -----------------

FloorMaker = Callable[[SceneBuilder, np.random.Generator, int, float, float], Rect]


def chair(b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float) -> Rect:
    """Four legs, a seat and a back rest (about 0.45 x 0.45 x 0.9 m)."""
    s = rng.uniform(0.4, 0.5) / 2
    seat_z = rng.uniform(0.42, 0.48)
    top = seat_z + rng.uniform(0.38, 0.48)
    mat = _maybe_no_depth(rng, _vivid(rng, GRAIN, 0.3))
    frame = Material((0.2, 0.2, 0.22)) if not mat.no_depth else mat
    inst = b.new_instance(
        "chair", OBJECT, room, (x - s, y - s, 0), (x + s, y + s, top), no_depth=mat.no_depth
    )
    leg = 0.02
    for dx in (-s + leg, s - leg):
        for dy in (-s + leg, s - leg):
            b.add_box(
                (x + dx - leg, y + dy - leg, 0.0),
                (x + dx + leg, y + dy + leg, seat_z),
                semantic=OBJECT,
                material=frame,
                room=room,
                instance=inst,
            )
    b.add_box(
        (x - s, y - s, seat_z),
        (x + s, y + s, seat_z + 0.05),
        semantic=OBJECT,
        material=mat,
        room=room,
        instance=inst,
    )
    side = int(rng.integers(4))
    lo, hi = [x - s, y - s, seat_z + 0.05], [x + s, y + s, top]
    if side == 0:
        hi[0] = x - s + 0.05
    elif side == 1:
        lo[0] = x + s - 0.05
    elif side == 2:
        hi[1] = y - s + 0.05
    else:
        lo[1] = y + s - 0.05
    b.add_box(lo, hi, semantic=OBJECT, material=mat, room=room, instance=inst)
    return Rect(x - s, y - s, x + s, y + s)


def desk(b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float) -> Rect:
    """A small desk: wooden top on four legs (about 1.0 x 0.6 x 0.73 m)."""
    hx, hy = rng.uniform(0.45, 0.55), rng.uniform(0.28, 0.34)
    if rng.random() < 0.5:
        hx, hy = hy, hx
    z = rng.uniform(0.7, 0.76)
    mat = _wood(rng)
    inst = b.new_instance("desk", OBJECT, room, (x - hx, y - hy, 0), (x + hx, y + hy, z))
    leg = 0.025
    for dx in (-hx + leg, hx - leg):
        for dy in (-hy + leg, hy - leg):
            b.add_box(
                (x + dx - leg, y + dy - leg, 0.0),
                (x + dx + leg, y + dy + leg, z - 0.03),
                semantic=OBJECT,
                material=Material((0.3, 0.3, 0.32)),
                room=room,
                instance=inst,
            )
    b.add_box(
        (x - hx, y - hy, z - 0.03),
        (x + hx, y + hy, z),
        semantic=OBJECT,
        material=mat,
        room=room,
        instance=inst,
    )
    return Rect(x - hx, y - hy, x + hx, y + hy)


def crate(b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float) -> Rect:
    """A cardboard or plastic box, 0.25-0.6 m."""
    hx, hy = rng.uniform(0.13, 0.3, 2)
    hz = rng.uniform(0.25, 0.6)
    mat = Material(_CARDBOARD, GRAIN, 0.4) if rng.random() < 0.5 else _vivid(rng)
    mat = _maybe_no_depth(rng, mat)
    inst = b.new_instance(
        "box", OBJECT, room, (x - hx, y - hy, 0), (x + hx, y + hy, hz), no_depth=mat.no_depth
    )
    b.add_box(
        (x - hx, y - hy, 0.0),
        (x + hx, y + hy, hz),
        semantic=OBJECT,
        material=mat,
        room=room,
        instance=inst,
    )
    return Rect(x - hx, y - hy, x + hx, y + hy)


def bin_(b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float) -> Rect:
    """A waste bin: cylinder of radius 0.13-0.22 m, height 0.3-0.6 m."""
    r = rng.uniform(0.13, 0.22)
    hz = rng.uniform(0.3, 0.6)
    mat = _maybe_no_depth(rng, _vivid(rng, STRIPES, 0.05))
    inst = b.new_instance(
        "bin", OBJECT, room, (x - r, y - r, 0), (x + r, y + r, hz), no_depth=mat.no_depth
    )
    b.add_cylinder((x, y), 0.0, hz, r, semantic=OBJECT, material=mat, room=room, instance=inst)
    return Rect(x - r, y - r, x + r, y + r)


def cabinet(b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float) -> Rect:
    """A free-standing cabinet, 0.6-0.8 x 0.4-0.5 x 0.8-1.1 m."""
    hx, hy = rng.uniform(0.3, 0.4), rng.uniform(0.2, 0.25)
    if rng.random() < 0.5:
        hx, hy = hy, hx
    hz = rng.uniform(0.8, 1.1)
    mat = Material((0.72, 0.74, 0.78), STRIPES, 0.3) if rng.random() < 0.5 else _wood(rng)
    inst = b.new_instance("cabinet", OBJECT, room, (x - hx, y - hy, 0), (x + hx, y + hy, hz))
    b.add_box(
        (x - hx, y - hy, 0.0),
        (x + hx, y + hy, hz),
        semantic=OBJECT,
        material=mat,
        room=room,
        instance=inst,
    )
    return Rect(x - hx, y - hy, x + hx, y + hy)


def plant(b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float) -> Rect:
    """A potted plant: terracotta pot and a green crown, about 1 m high."""
    r = rng.uniform(0.12, 0.17)
    pot = rng.uniform(0.25, 0.35)
    crown = rng.uniform(0.2, 0.3)
    top = pot + rng.uniform(0.4, 0.7)
    inst = b.new_instance(
        "plant", OBJECT, room, (x - crown, y - crown, 0), (x + crown, y + crown, top)
    )
    b.add_cylinder(
        (x, y),
        0.0,
        pot,
        r,
        semantic=OBJECT,
        material=Material((0.7, 0.35, 0.2)),
        room=room,
        instance=inst,
    )
    b.add_cylinder(
        (x, y),
        pot,
        top,
        crown,
        semantic=OBJECT,
        material=Material((0.2, 0.55, 0.2), GRAIN, 0.15),
        room=room,
        instance=inst,
    )
    return Rect(x - crown, y - crown, x + crown, y + crown)


#: Floor objects with their relative frequency in robot rooms.
FLOOR_OBJECTS: tuple[tuple[FloorMaker, float], ...] = (
    (chair, 3.0),
    (desk, 1.5),
    (crate, 3.0),
    (bin_, 2.0),
    (cabinet, 1.0),
    (plant, 1.0),
)


# -- tables and tabletop objects ---------------------------------------------


def table(b: SceneBuilder, rng: np.random.Generator, room: int, rect: Rect, z: float) -> None:
    """A table whose top (the major plane of a room scene) covers ``rect`` at height z (m)."""
    mat = _wood(rng) if rng.random() < 0.6 else Material((0.85, 0.85, 0.82), CHECKER, 0.6)
    inst = b.new_instance("table", TABLE, room, (rect.x0, rect.y0, z - 0.04), (rect.x1, rect.y1, z))
    b.add_box(
        (rect.x0, rect.y0, z - 0.04),
        (rect.x1, rect.y1, z),
        semantic=TABLE,
        material=mat,
        room=room,
        instance=inst,
    )
    leg = 0.03
    frame = Material((0.3, 0.3, 0.32))
    for lx in (rect.x0 + 0.05, rect.x1 - 0.05 - 2 * leg):
        for ly in (rect.y0 + 0.05, rect.y1 - 0.05 - 2 * leg):
            b.add_box(
                (lx, ly, 0.0),
                (lx + 2 * leg, ly + 2 * leg, z - 0.04),
                semantic=SUPPORT,
                material=frame,
                room=room,
                instance=inst,
            )


TableMaker = Callable[[SceneBuilder, np.random.Generator, int, float, float, float], Rect]


def _cyl_obj(label: str, r: tuple[float, float], h: tuple[float, float]) -> TableMaker:
    def make(
        b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float, z: float
    ) -> Rect:
        rad, hz = rng.uniform(*r), rng.uniform(*h)
        mat = _maybe_no_depth(rng, _vivid(rng, STRIPES if rng.random() < 0.4 else PLAIN, 0.03))
        handle = 0.025 if label == "coffee_mug" else 0.0
        inst = b.new_instance(
            label,
            OBJECT,
            room,
            (x - rad, y - rad, z),
            (x + rad + handle, y + rad, z + hz),
            no_depth=mat.no_depth,
        )
        b.add_cylinder(
            (x, y), z, z + hz, rad, semantic=OBJECT, material=mat, room=room, instance=inst
        )
        if label == "coffee_mug":
            b.add_box(
                (x + rad, y - 0.006, z + 0.2 * hz),
                (x + rad + handle, y + 0.006, z + 0.8 * hz),
                semantic=OBJECT,
                material=mat,
                room=room,
                instance=inst,
            )
        return Rect(x - rad - 0.03, y - rad, x + rad + 0.03, y + rad)

    return make


def _box_obj(label: str, size: tuple[tuple[float, float], ...]) -> TableMaker:
    def make(
        b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float, z: float
    ) -> Rect:
        hx, hy, hz = (rng.uniform(lo, hi) for lo, hi in size)
        hx, hy = hx / 2, hy / 2
        if rng.random() < 0.5:
            hx, hy = hy, hx
        mat = _maybe_no_depth(rng, _vivid(rng, CHECKER if rng.random() < 0.5 else PLAIN, 0.04))
        inst = b.new_instance(
            label,
            OBJECT,
            room,
            (x - hx, y - hy, z),
            (x + hx, y + hy, z + hz),
            no_depth=mat.no_depth,
        )
        b.add_box(
            (x - hx, y - hy, z),
            (x + hx, y + hy, z + hz),
            semantic=OBJECT,
            material=mat,
            room=room,
            instance=inst,
        )
        return Rect(x - hx, y - hy, x + hx, y + hy)

    return make


#: Tabletop objects (Washington RGB-D Scenes classes) and their frequency.
TABLE_OBJECTS: tuple[tuple[TableMaker, float], ...] = (
    (_cyl_obj("bowl", (0.06, 0.09), (0.05, 0.08)), 1.0),
    (_box_obj("cap", ((0.16, 0.2), (0.13, 0.16), (0.08, 0.11))), 1.0),
    (_box_obj("cereal_box", ((0.17, 0.22), (0.06, 0.08), (0.24, 0.32))), 1.0),
    (_cyl_obj("coffee_mug", (0.038, 0.046), (0.085, 0.11)), 1.0),
    (_box_obj("flashlight", ((0.16, 0.22), (0.04, 0.05), (0.04, 0.05))), 0.6),
    (_cyl_obj("soda_can", (0.032, 0.034), (0.115, 0.125)), 1.0),
)


# -- wall distractors -----------------------------------------------------------


def wall_box(
    rect: Rect,
    side: int,
    along: float,
    z0: float,
    width: float,
    height: float,
    thickness: float = 0.01,
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Corners (lo, hi) (m) of a flat box on the inner face of wall ``side`` of ``rect``.

    ``side``: 0 west, 1 east, 2 south, 3 north; ``along``: centre along the wall (m).
    """
    t = thickness
    lo_a, hi_a = along - width / 2, along + width / 2
    if side == 0:
        return (rect.x0, lo_a, z0), (rect.x0 + t, hi_a, z0 + height)
    if side == 1:
        return (rect.x1 - t, lo_a, z0), (rect.x1, hi_a, z0 + height)
    if side == 2:
        return (lo_a, rect.y0, z0), (hi_a, rect.y0 + t, z0 + height)
    return (lo_a, rect.y1 - t, z0), (hi_a, rect.y1, z0 + height)


def poster_material(rng: np.random.Generator) -> Material:
    """Blocks of saturated colour."""
    return Material((1.0, 1.0, 1.0), POSTER, float(rng.uniform(0.08, 0.2)))


SOCKET = Material((0.85, 0.08, 0.06))
WINDOW_GLASS = Material((1.0, 1.0, 1.0), WINDOW, 0.5, emissive=True)


__all__ = [
    "FLOOR_OBJECTS",
    "NO_DEPTH_SHARE",
    "SOCKET",
    "TABLE_OBJECTS",
    "WINDOW_GLASS",
    "bin_",
    "cabinet",
    "chair",
    "crate",
    "desk",
    "plant",
    "poster_material",
    "table",
    "wall_box",
]
