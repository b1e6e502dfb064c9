"""Objects and distractors of the ``lab`` look, built from boxes and cylinders.

Tabletop makers ``f(builder, rng, room, x, y, z) -> footprint`` stand an
object on a support whose top is at height z (desks, tables); floor makers
``f(builder, rng, room, x, y) -> footprint`` stand one on the floor, as the
plain look's makers in :mod:`rliac_data.synth.furniture` (sizes inside the
tabletop profile, 0.08-0.8 m, and the floor profile, 0.2-1.5 m). Every part
gets a lab material of its own (:func:`lab_material`: colour jitter and a
texture tile per instance). Wall and floor items are flat distractors.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rliac_data.synth import textures as tx
from rliac_data.synth.furniture import NO_DEPTH_SHARE, TableMaker, wall_box
from rliac_data.synth.labels import DISTRACTOR, OBJECT
from rliac_data.synth.plans import Rect
from rliac_data.synth.scene import PLAIN, Material, SceneBuilder

_BRIGHT = [
    (0.75, 0.08, 0.06),
    (0.06, 0.2, 0.65),
    (0.85, 0.6, 0.04),
    (0.05, 0.45, 0.15),
    (0.45, 0.08, 0.5),
    (0.85, 0.3, 0.03),
    (0.04, 0.45, 0.5),
    (0.8, 0.8, 0.78),
    (0.1, 0.1, 0.12),
]
_DARK = (0.035, 0.035, 0.04)
#: Colours of most real furniture and equipment: black, greys, off-white, beige, navy.
NEUTRAL = [
    (0.035, 0.035, 0.04),
    (0.11, 0.11, 0.12),
    (0.3, 0.3, 0.31),
    (0.55, 0.55, 0.54),
    (0.78, 0.77, 0.73),
    (0.5, 0.41, 0.3),
    (0.12, 0.16, 0.28),
]
#: Share of objects in a neutral colour (the others are saturated).
NEUTRAL_SHARE = 0.55


def lab_material(
    rng: np.random.Generator,
    color: Sequence[float],
    texture: int = PLAIN,
    scale_m: float = 0.2,
    *,
    jitter: float = 0.1,
    **extra: object,
) -> Material:
    """A lab material: ``color`` jittered by +-``jitter`` per channel, its own tile variant."""
    c = np.clip(np.asarray(color, float) * rng.uniform(1 - jitter, 1 + jitter, 3), 0.0, 1.0)
    rgb = (float(c[0]), float(c[1]), float(c[2]))
    return Material(rgb, texture, scale_m, variant=int(rng.integers(1, 2**31)), **extra)  # type: ignore[arg-type]


def bright(rng: np.random.Generator) -> tuple[float, float, float]:
    """A colour of packaging, plastics and fabrics: neutral (55 %) or saturated."""
    if rng.random() < NEUTRAL_SHARE:
        return NEUTRAL[int(rng.integers(len(NEUTRAL)))]
    return _BRIGHT[int(rng.integers(len(_BRIGHT)))]


def face_uv(
    normal: str, lo: Sequence[float], hi: Sequence[float]
) -> tuple[float, float, float, float]:
    """``uv_rect`` showing a picture upright and unmirrored on the face of box lo..hi
    whose outward normal is ``normal`` (``+x``, ``-x``, ``+y`` or ``-y``), seen from outside."""
    if normal == "+x":
        return (lo[1], hi[2], hi[1], lo[2])
    if normal == "-x":
        return (hi[1], hi[2], lo[1], lo[2])
    if normal == "+y":
        return (hi[0], hi[2], lo[0], lo[2])
    return (lo[0], hi[2], hi[0], lo[2])


def _xyz(a: np.ndarray) -> tuple[float, float, float]:
    return (float(a[0]), float(a[1]), float(a[2]))


def _no_depth(rng: np.random.Generator) -> bool:
    return bool(rng.random() < NO_DEPTH_SHARE)


def _screen_box(
    x: float, y: float, z0: float, width: float, height: float, depth: float, facing: str
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    hw, hd = width / 2, depth / 2
    if facing in "+x-x":
        return (x - hd, y - hw, z0), (x + hd, y + hw, z0 + height)
    return (x - hw, y - hd, z0), (x + hw, y + hd, z0 + height)


def _screen(
    b: SceneBuilder,
    rng: np.random.Generator,
    room: int,
    inst: int,
    housing: tuple[tuple[float, float, float], tuple[float, float, float]],
    facing: str,
    bezel: float,
) -> None:
    """A photograph on the front face of ``housing`` (2 mm proud of it), lit from within."""
    lo, hi = np.array(housing[0]), np.array(housing[1])
    axis = 0 if facing in "+x-x" else 1
    front = hi[axis] if facing[0] == "+" else lo[axis]
    slo, shi = lo.copy(), hi.copy()
    other = 1 - axis
    slo[other] += bezel
    shi[other] -= bezel
    slo[2] += bezel
    shi[2] -= bezel
    if facing[0] == "+":
        slo[axis], shi[axis] = front, front + 0.002
    else:
        slo[axis], shi[axis] = front - 0.002, front
    photo = tx.PHOTOS[int(rng.integers(len(tx.PHOTOS)))]
    mat = Material(
        (1.0, 1.0, 1.0),
        tx.PHOTO,
        1.0,
        emissive=True,
        variant=int(rng.integers(1, 2**31)),
        emission=float(rng.uniform(0.9, 1.6)),
        image=photo,
        uv_rect=face_uv(facing, _xyz(slo), _xyz(shi)),
    )
    b.add_box(_xyz(slo), _xyz(shi), semantic=OBJECT, material=mat, room=room, instance=inst)


def _facing(rng: np.random.Generator) -> str:
    return ("+x", "-x", "+y", "-y")[int(rng.integers(4))]


# -- tabletop objects: f(builder, rng, room, x, y, z) -> footprint ---------------


def bottle(
    b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float, z: float
) -> Rect:
    """A plastic or glass bottle with neck and cap (0.18-0.33 m)."""
    r, h = rng.uniform(0.03, 0.045), rng.uniform(0.16, 0.26)
    glass = rng.random() < 0.4
    no_depth = glass and rng.random() < 0.5  # clear glass returns nothing
    color = [(0.2, 0.45, 0.2), (0.45, 0.28, 0.1), (0.75, 0.8, 0.8)][int(rng.integers(3))]
    body = lab_material(rng, color if glass else bright(rng), tx.PLASTIC, 0.1, no_depth=no_depth)
    neck_h = rng.uniform(0.04, 0.07)
    inst = b.new_instance(
        "bottle", OBJECT, room, (x - r, y - r, z), (x + r, y + r, z + h + neck_h), no_depth=no_depth
    )
    b.add_cylinder((x, y), z, z + h, r, semantic=OBJECT, material=body, room=room, instance=inst)
    cap = lab_material(rng, bright(rng), tx.PLASTIC, 0.05, no_depth=no_depth)
    b.add_cylinder(
        (x, y),
        z + h,
        z + h + neck_h,
        0.4 * r,
        semantic=OBJECT,
        material=cap,
        room=room,
        instance=inst,
    )
    return Rect(x - r, y - r, x + r, y + r)


def books(
    b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float, z: float
) -> Rect:
    """A stack of one to four books."""
    n = int(rng.integers(1, 5))
    hx, hy = rng.uniform(0.075, 0.12), rng.uniform(0.1, 0.15)
    if rng.random() < 0.5:
        hx, hy = hy, hx
    top = z
    boxes = []
    for _ in range(n):
        dx, dy = rng.uniform(-0.015, 0.015, 2)
        t = rng.uniform(0.02, 0.05)
        boxes.append(((x + dx - hx, y + dy - hy, top), (x + dx + hx, y + dy + hy, top + t)))
        top += t
    lo = np.min([bx[0] for bx in boxes], axis=0)
    hi = np.max([bx[1] for bx in boxes], axis=0)
    inst = b.new_instance("books", OBJECT, room, _xyz(lo), _xyz(hi))
    for blo, bhi in boxes:
        mat = lab_material(rng, bright(rng), tx.BOOKS, float(rng.uniform(0.1, 0.3)))
        b.add_box(blo, bhi, semantic=OBJECT, material=mat, room=room, instance=inst)
    return Rect(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


def monitor(
    b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float, z: float
) -> Rect:
    """A flat screen on a stand, showing a photograph."""
    facing = _facing(rng)
    w, h = rng.uniform(0.4, 0.52), rng.uniform(0.26, 0.33)
    lift = rng.uniform(0.08, 0.12)
    dark = lab_material(rng, _DARK, tx.PLASTIC, 0.1, jitter=0.3)
    base = _screen_box(x, y, z, 0.22, 0.015, 0.17, facing)
    neck = _screen_box(x, y, z + 0.015, 0.05, lift, 0.03, facing)
    housing = _screen_box(x, y, z + lift, w, h, 0.035, facing)
    lo = np.minimum(base[0], housing[0])
    hi = np.maximum(base[1], housing[1])
    inst = b.new_instance("monitor", OBJECT, room, _xyz(lo), _xyz(hi))
    for blo, bhi in (base, neck, housing):
        b.add_box(blo, bhi, semantic=OBJECT, material=dark, room=room, instance=inst)
    _screen(b, rng, room, inst, housing, facing, 0.012)
    return Rect(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


def laptop(
    b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float, z: float
) -> Rect:
    """An open laptop: base and an upright lid with its screen."""
    facing = _facing(rng)
    w, d = rng.uniform(0.3, 0.36), rng.uniform(0.21, 0.25)
    shell = lab_material(rng, [(0.6, 0.62, 0.65), _DARK][int(rng.integers(2))], tx.METAL, 0.3)
    base = _screen_box(x, y, z, w, 0.02, d, facing)
    # The lid stands on the back edge of the base (opposite to where it faces).
    sign = 1.0 if facing[0] == "+" else -1.0
    bx, by = (x - sign * d / 2, y) if facing in "+x-x" else (x, y - sign * d / 2)
    lid = _screen_box(bx, by, z + 0.02, w, rng.uniform(0.19, 0.23), 0.012, facing)
    lo, hi = np.minimum(base[0], lid[0]), np.maximum(base[1], lid[1])
    inst = b.new_instance("laptop", OBJECT, room, _xyz(lo), _xyz(hi))
    b.add_box(*base, semantic=OBJECT, material=shell, room=room, instance=inst)
    b.add_box(*lid, semantic=OBJECT, material=shell, room=room, instance=inst)
    _screen(b, rng, room, inst, lid, facing, 0.01)
    return Rect(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


def desk_lamp(
    b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float, z: float
) -> Rect:
    """A lamp: round foot, pole and head."""
    pole = rng.uniform(0.28, 0.4)
    chrome = _no_depth(rng)
    mat = lab_material(
        rng, bright(rng) if not chrome else (0.7, 0.72, 0.75), tx.METAL, 0.1, no_depth=chrome
    )
    dx = rng.uniform(0.04, 0.08)
    lo = (x - 0.07, y - 0.07, z)
    hi = (x + 0.07 + dx, y + 0.07, z + pole + 0.07)
    inst = b.new_instance("desk_lamp", OBJECT, room, lo, hi, no_depth=chrome)
    b.add_cylinder(
        (x, y), z, z + 0.02, 0.07, semantic=OBJECT, material=mat, room=room, instance=inst
    )
    b.add_cylinder(
        (x, y), z + 0.02, z + pole, 0.011, semantic=OBJECT, material=mat, room=room, instance=inst
    )
    b.add_box(
        (x - 0.04, y - 0.045, z + pole),
        (x + 0.07 + dx, y + 0.045, z + pole + 0.07),
        semantic=OBJECT,
        material=mat,
        room=room,
        instance=inst,
    )
    return Rect(lo[0], lo[1], hi[0], hi[1])


def keyboard(
    b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float, z: float
) -> Rect:
    """A keyboard (0.42 x 0.14 x 0.03 m)."""
    hx, hy = 0.21, 0.07
    if rng.random() < 0.5:
        hx, hy = hy, hx
    mat = lab_material(
        rng, [(0.85, 0.85, 0.83), (0.25, 0.25, 0.27)][int(rng.integers(2))], tx.KEYS, 0.12
    )
    lo, hi = (x - hx, y - hy, z), (x + hx, y + hy, z + 0.03)
    inst = b.new_instance("keyboard", OBJECT, room, lo, hi)
    b.add_box(lo, hi, semantic=OBJECT, material=mat, room=room, instance=inst)
    return Rect(lo[0], lo[1], hi[0], hi[1])


#: Tabletop objects of the lab look and their frequency.
TABLE_CLUTTER: tuple[tuple[TableMaker, float], ...] = (
    (bottle, 1.5),
    (books, 1.5),
    (monitor, 1.0),
    (laptop, 1.0),
    (desk_lamp, 0.6),
    (keyboard, 0.8),
)


# -- floor objects: f(builder, rng, room, x, y) -> footprint -------------------------


def backpack(b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float) -> Rect:
    """A bag standing on the floor: body, rounded top and a front pocket."""
    hx, hy, h = rng.uniform(0.14, 0.17), rng.uniform(0.08, 0.1), rng.uniform(0.36, 0.45)
    if rng.random() < 0.5:
        hx, hy = hy, hx
    mat = lab_material(rng, bright(rng), tx.FABRIC, 0.08)
    lo, hi = (x - hx, y - hy, 0.0), (x + hx, y + hy, h + 0.04)
    inst = b.new_instance("backpack", OBJECT, room, lo, hi)
    b.add_box(
        (x - hx, y - hy, 0.0),
        (x + hx, y + hy, h),
        semantic=OBJECT,
        material=mat,
        room=room,
        instance=inst,
    )
    b.add_box(
        (x - 0.7 * hx, y - 0.7 * hy, h),
        (x + 0.7 * hx, y + 0.7 * hy, h + 0.04),
        semantic=OBJECT,
        material=mat,
        room=room,
        instance=inst,
    )
    return Rect(x - hx, y - hy, x + hx, y + hy)


def printer(b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float) -> Rect:
    """A floor-standing copier: light body, dark scanner lid, paper trays."""
    hx, hy, h = rng.uniform(0.27, 0.32), rng.uniform(0.25, 0.3), rng.uniform(0.9, 1.05)
    body = lab_material(rng, (0.82, 0.82, 0.8), tx.PLASTIC, 0.3, jitter=0.04)
    dark = lab_material(rng, (0.12, 0.12, 0.13), tx.PLASTIC, 0.3)
    inst = b.new_instance("printer", OBJECT, room, (x - hx, y - hy, 0.0), (x + hx, y + hy, h))
    b.add_box(
        (x - hx, y - hy, 0.0),
        (x + hx, y + hy, h - 0.06),
        semantic=OBJECT,
        material=body,
        room=room,
        instance=inst,
    )
    b.add_box(
        (x - hx + 0.02, y - hy + 0.02, h - 0.06),
        (x + hx - 0.02, y + hy - 0.02, h),
        semantic=OBJECT,
        material=dark,
        room=room,
        instance=inst,
    )
    return Rect(x - hx, y - hy, x + hx, y + hy)


def fire_extinguisher(
    b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float
) -> Rect:
    """A red cylinder with a black head (0.45-0.65 m)."""
    r, h = rng.uniform(0.07, 0.09), rng.uniform(0.42, 0.56)
    red = lab_material(rng, (0.72, 0.03, 0.02), tx.PLASTIC, 0.2, jitter=0.05)
    head = lab_material(rng, _DARK, tx.METAL, 0.05)
    inst = b.new_instance(
        "fire_extinguisher", OBJECT, room, (x - r, y - r, 0.0), (x + r, y + r, h + 0.08)
    )
    b.add_cylinder((x, y), 0.0, h, r, semantic=OBJECT, material=red, room=room, instance=inst)
    b.add_cylinder(
        (x, y), h, h + 0.08, 0.3 * r, semantic=OBJECT, material=head, room=room, instance=inst
    )
    return Rect(x - r, y - r, x + r, y + r)


def stool(b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float) -> Rect:
    """A lab stool: round seat on a pole and a round foot."""
    r, h = rng.uniform(0.16, 0.2), rng.uniform(0.45, 0.65)
    seat = lab_material(rng, bright(rng), tx.FABRIC, 0.1)
    steel = lab_material(rng, (0.55, 0.56, 0.58), tx.METAL, 0.2)
    inst = b.new_instance(
        "stool", OBJECT, room, (x - 0.22, y - 0.22, 0.0), (x + 0.22, y + 0.22, h + 0.05)
    )
    b.add_cylinder(
        (x, y), 0.0, 0.03, 0.22, semantic=OBJECT, material=steel, room=room, instance=inst
    )
    b.add_cylinder(
        (x, y), 0.03, h, 0.025, semantic=OBJECT, material=steel, room=room, instance=inst
    )
    b.add_cylinder((x, y), h, h + 0.05, r, semantic=OBJECT, material=seat, room=room, instance=inst)
    return Rect(x - 0.22, y - 0.22, x + 0.22, y + 0.22)


def toolbox(b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float) -> Rect:
    """A metal tool box with a handle."""
    hx, hy, h = rng.uniform(0.2, 0.25), rng.uniform(0.1, 0.125), rng.uniform(0.2, 0.26)
    if rng.random() < 0.5:
        hx, hy = hy, hx
    mat = lab_material(
        rng, [(0.7, 0.05, 0.03), (0.05, 0.15, 0.6)][int(rng.integers(2))], tx.METAL, 0.2
    )
    inst = b.new_instance(
        "toolbox", OBJECT, room, (x - hx, y - hy, 0.0), (x + hx, y + hy, h + 0.05)
    )
    b.add_box(
        (x - hx, y - hy, 0.0),
        (x + hx, y + hy, h),
        semantic=OBJECT,
        material=mat,
        room=room,
        instance=inst,
    )
    b.add_box(
        (x - 0.5 * hx, y - 0.15 * hy, h),
        (x + 0.5 * hx, y + 0.15 * hy, h + 0.05),
        semantic=OBJECT,
        material=lab_material(rng, _DARK, tx.PLASTIC, 0.1),
        room=room,
        instance=inst,
    )
    return Rect(x - hx, y - hy, x + hx, y + hy)


def traffic_cone(b: SceneBuilder, rng: np.random.Generator, room: int, x: float, y: float) -> Rect:
    """An orange cone with a white band, on a square foot."""
    h = rng.uniform(0.45, 0.55)
    orange = lab_material(rng, (0.9, 0.25, 0.02), tx.PLASTIC, 0.1, jitter=0.05)
    white = lab_material(rng, (0.9, 0.9, 0.88), tx.PLASTIC, 0.1, jitter=0.03)
    inst = b.new_instance(
        "traffic_cone", OBJECT, room, (x - 0.17, y - 0.17, 0.0), (x + 0.17, y + 0.17, h)
    )
    b.add_box(
        (x - 0.17, y - 0.17, 0.0),
        (x + 0.17, y + 0.17, 0.03),
        semantic=OBJECT,
        material=orange,
        room=room,
        instance=inst,
    )
    steps = 5
    for k in range(steps):
        z0 = 0.03 + k * (h - 0.03) / steps
        z1 = 0.03 + (k + 1) * (h - 0.03) / steps
        r = 0.13 - 0.1 * k / (steps - 1)
        mat = white if k == 3 else orange
        b.add_cylinder((x, y), z0, z1, r, semantic=OBJECT, material=mat, room=room, instance=inst)
    return Rect(x - 0.17, y - 0.17, x + 0.17, y + 0.17)


#: Floor objects of the lab look and their frequency.
FLOOR_CLUTTER = (
    (backpack, 2.0),
    (printer, 0.8),
    (fire_extinguisher, 1.0),
    (stool, 1.5),
    (toolbox, 1.0),
    (traffic_cone, 0.7),
)


# -- flat distractors ---------------------------------------------------------------------

#: Wall normal (pointing into the room) of each wall side 0 west, 1 east, 2 south, 3 north.
WALL_NORMAL = ("+x", "-x", "+y", "-y")


def wall_panel(
    b: SceneBuilder,
    room: int,
    rect: Rect,
    side: int,
    along: float,
    z0: float,
    width: float,
    height: float,
    label: str,
    material: Material,
    *,
    picture: bool = False,
    thickness: float = 0.01,
) -> None:
    """A flat distractor on wall ``side`` of ``rect``; ``picture`` maps its tile once, upright."""
    from dataclasses import replace

    lo, hi = wall_box(rect, side, along, z0, width, height, thickness)
    if picture:
        material = replace(material, uv_rect=face_uv(WALL_NORMAL[side], lo, hi))
    inst = b.new_instance(label, DISTRACTOR, room, lo, hi)
    b.add_box(lo, hi, semantic=DISTRACTOR, material=material, room=room, instance=inst)


def floor_patch(
    b: SceneBuilder,
    room: int,
    lo_xy: Sequence[float],
    hi_xy: Sequence[float],
    label: str,
    material: Material,
    thickness: float,
) -> None:
    """A flat distractor lying on the floor (rug, tape): ``thickness`` (m) high."""
    lo, hi = (lo_xy[0], lo_xy[1], 0.0), (hi_xy[0], hi_xy[1], thickness)
    inst = b.new_instance(label, DISTRACTOR, room, lo, hi)
    b.add_box(lo, hi, semantic=DISTRACTOR, material=material, room=room, instance=inst)


__all__ = [
    "FLOOR_CLUTTER",
    "NEUTRAL",
    "NEUTRAL_SHARE",
    "TABLE_CLUTTER",
    "WALL_NORMAL",
    "backpack",
    "books",
    "bottle",
    "bright",
    "desk_lamp",
    "face_uv",
    "fire_extinguisher",
    "floor_patch",
    "keyboard",
    "lab_material",
    "laptop",
    "monitor",
    "printer",
    "stool",
    "toolbox",
    "traffic_cone",
    "wall_panel",
]
