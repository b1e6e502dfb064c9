"""The ``lab`` look: a building of the plain look, dressed to look like a real lab.

:func:`dress` runs after a template has built its plain building, from a
generator of its own (so the plan, the trajectories and every plain object
stay where the plain look puts them). It

1. adds clutter: objects on the desks of the office and on the tables of
   the rooms (monitors, laptops, books, bottles, lamps, keyboards beside
   the Washington classes), chairs pulled up to desks (they hide part of
   them), and floor objects (bags, stools, printers, fire extinguishers,
   tool boxes, traffic cones) off the robot's path or the hand-held orbit;
2. adds flat distractors: posters, safety signs, notices (scanned text), socket
   plates, whiteboards and wall screens showing photographs, rugs and floor
   tape (never in a corridor of the artificial buildings: their corridors
   hold nothing to learn, and no object at all);
3. gives every plain part a lab material (:func:`restyle`): tiles with
   grout and wear, carpet, parquet, stained plaster, fabric, brushed metal,
   cardboard, foliage, photographs on posters and printed boxes, blown-out
   windows; colour and tile vary per instance.

The ground truth follows the paper's definition as in the plain look:
everything standing on the floor or on a table or desk is an OBJECT, flat
things on walls and floors are DISTRACTORs.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from rliac_data.synth import clutter as cl
from rliac_data.synth import furniture as fu
from rliac_data.synth import textures as tx
from rliac_data.synth.labels import CEILING, DISTRACTOR, FLOOR, OBJECT, SUPPORT, TABLE, WALL
from rliac_data.synth.placement import dist_to_polyline, place_floor_objects
from rliac_data.synth.plans import FloorPlan, Rect
from rliac_data.synth.scene import (
    CHECKER,
    GRAIN,
    PLAIN,
    POSTER,
    STRIPES,
    WINDOW,
    Material,
    Part,
    SceneBuilder,
)

#: Extra floor objects per area of the office.
FLOOR_COUNTS = {"lab": 6, "office": 2, "hall": 10}
#: Wall and floor distractors per area (corridors: per 10 m).
DISTRACTOR_COUNTS: dict[str, dict[str, int]] = {
    "corridor": {"poster": 2, "sign": 3, "notice": 3, "plate": 4, "tape": 2, "cable": 1},
    "lab": {
        "poster": 2, "sign": 2, "notice": 3, "plate": 3, "whiteboard": 1, "screen": 1,
        "rug": 1, "tape": 3, "cable": 3,
    },
    "office": {"poster": 1, "sign": 1, "notice": 2, "plate": 2, "rug": 1, "cable": 2},
    "hall": {
        "poster": 4, "sign": 3, "notice": 4, "plate": 4, "whiteboard": 1, "screen": 2,
        "rug": 3, "tape": 3, "cable": 2,
    },
    "table": {
        "poster": 1, "sign": 1, "notice": 2, "plate": 2, "whiteboard": 1, "screen": 1,
        "rug": 1, "tape": 1, "cable": 1,
    },
}  # fmt: skip
#: Wall items, in the order they are placed.
WALL_KINDS = ("poster", "sign", "notice", "plate", "whiteboard", "screen")


def dress(
    b: SceneBuilder,
    plan: FloorPlan,
    rng: np.random.Generator,
    taken: list[Rect],
    *,
    path: np.ndarray | None = None,
    orbits: dict[int, np.ndarray] | None = None,
    corridor_objects: bool = True,
) -> None:
    """Dress the plain building in ``b`` in the lab look (see the module docstring).

    Args:
        b: the builder holding the plain building.
        plan: its floor plan.
        rng: the look's own generator.
        taken: floor footprints (m); the new floor objects are added.
        path: the robot's tour (office), to keep floor objects off it.
        orbits: room index -> Nx2 polyline of the hand-held camera (table rooms).
        corridor_objects: False keeps corridors free of floor tape too (the
            artificial buildings' corridors show nothing but their walls' items).
    """
    plain_parts = len(b.parts)
    desks = [o for o in b.objects if o.label in ("desk", "table") and o.semantic in (OBJECT, TABLE)]
    for o in desks:
        _clutter_top(b, rng, o.room, o.center_m, o.size_m, 3)
    chairs_from = len(b.parts)
    if path is not None:
        for o in [d for d in desks if d.label == "desk"]:
            if rng.random() < 0.7:
                _chair_at(b, plan, rng, o.room, o.center_m, o.size_m, path, taken)
    restyle(b, plan, rng, chairs_from, len(b.parts))
    for i, room in enumerate(plan.rooms):
        if room.kind == "corridor":
            continue
        if path is not None:
            count = FLOOR_COUNTS.get(room.area, 0)
            place_floor_objects(b, plan, i, rng, count, path, taken, makers=cl.FLOOR_CLUTTER)
        elif orbits is not None and i in orbits:
            place_floor_objects(
                b, plan, i, rng, int(rng.integers(1, 4)), orbits[i], taken,
                path_clear_m=0.6, max_path_m=1.6, makers=cl.FLOOR_CLUTTER,
            )  # fmt: skip
    for i, room in enumerate(plan.rooms):
        counts = dict(DISTRACTOR_COUNTS.get(room.area, DISTRACTOR_COUNTS["table"]))
        if room.kind == "corridor" and not corridor_objects:
            counts["tape"] = counts["cable"] = 0
        _wall_items(b, plan, i, rng, counts)
        _floor_items(b, plan, i, rng, counts)
    restyle(b, plan, rng, 0, plain_parts)


def _clutter_top(
    b: SceneBuilder,
    rng: np.random.Generator,
    room: int,
    center: tuple[float, float, float],
    size: tuple[float, float, float],
    count: int,
) -> None:
    """Up to ``count`` tabletop objects on the top of a desk or table, apart from each other."""
    x0, y0 = center[0] - size[0] / 2, center[1] - size[1] / 2
    x1, y1 = center[0] + size[0] / 2, center[1] + size[1] / 2
    z = center[2] + size[2] / 2
    on_top = [
        (o.center_m[0] - o.size_m[0] / 2, o.center_m[1] - o.size_m[1] / 2,
         o.center_m[0] + o.size_m[0] / 2, o.center_m[1] + o.size_m[1] / 2)
        for o in b.objects
        if o.semantic == OBJECT and abs(o.center_m[2] - o.size_m[2] / 2 - z) < 1e-6
        and x0 <= o.center_m[0] <= x1 and y0 <= o.center_m[1] <= y1
    ]  # fmt: skip
    feet = [Rect(*f) for f in on_top]
    makers = [m for m, _ in cl.TABLE_CLUTTER] + [m for m, _ in fu.TABLE_OBJECTS]
    weights = np.array([w for _, w in cl.TABLE_CLUTTER] + [0.5 * w for _, w in fu.TABLE_OBJECTS])
    weights /= weights.sum()
    placed = 0
    for _ in range(count * 30):
        if placed >= count:
            break
        x, y = rng.uniform(x0 + 0.1, x1 - 0.1), rng.uniform(y0 + 0.1, y1 - 0.1)
        k = int(rng.choice(len(makers), p=weights))
        state = rng.bit_generator.state
        fp = makers[k](SceneBuilder(), rng, room, x, y, z)
        grown = Rect(fp.x0 - 0.04, fp.y0 - 0.04, fp.x1 + 0.04, fp.y1 + 0.04)
        if fp.x0 < x0 + 0.01 or fp.x1 > x1 - 0.01 or fp.y0 < y0 + 0.01 or fp.y1 > y1 - 0.01:
            continue
        if any(_overlap(grown, f) for f in feet):
            continue
        rng.bit_generator.state = state
        start = len(b.parts)
        makers[k](b, rng, room, x, y, z)
        restyle_new = k >= len(cl.TABLE_CLUTTER)  # the plain makers' parts get lab materials
        if restyle_new:
            _restyle_range(b, None, rng, start, len(b.parts), {})
        feet.append(fp)
        placed += 1


def _chair_at(
    b: SceneBuilder,
    plan: FloorPlan,
    rng: np.random.Generator,
    room: int,
    center: tuple[float, float, float],
    size: tuple[float, float, float],
    path: np.ndarray,
    taken: list[Rect],
) -> None:
    """A chair pulled up to a long side of a desk, where it fits (it hides part of the desk)."""
    rect = plan.rooms[room].rect
    sides = [0, 1] if size[1] >= size[0] else [2, 3]
    for side in rng.permutation(sides):
        x, y = center[0], center[1]
        if side == 0:
            y = center[1] - size[1] / 2 - 0.3
        elif side == 1:
            y = center[1] + size[1] / 2 + 0.3
        elif side == 2:
            x = center[0] - size[0] / 2 - 0.3
        else:
            x = center[0] + size[0] / 2 + 0.3
        fp = Rect(x - 0.25, y - 0.25, x + 0.25, y + 0.25)
        inside = (
            fp.x0 >= rect.x0 + 0.2 and fp.x1 <= rect.x1 - 0.2
            and fp.y0 >= rect.y0 + 0.2 and fp.y1 <= rect.y1 - 0.2
        )  # fmt: skip
        corners = np.array([[fp.x0, fp.y0], [fp.x1, fp.y0], [fp.x1, fp.y1], [fp.x0, fp.y1]])
        if not inside or dist_to_polyline(corners, path).min() < 0.45:
            continue
        desk_fp = Rect(
            center[0] - size[0] / 2, center[1] - size[1] / 2,
            center[0] + size[0] / 2, center[1] + size[1] / 2,
        )  # fmt: skip
        if any(_overlap(fp, t) for t in taken if t != desk_fp):
            continue
        taken.append(fu.chair(b, rng, room, x, y))
        return


def _overlap(a: Rect, c: Rect) -> bool:
    return a.x0 < c.x1 and c.x0 < a.x1 and a.y0 < c.y1 and c.y0 < a.y1


def _wall_items(
    b: SceneBuilder,
    plan: FloorPlan,
    room: int,
    rng: np.random.Generator,
    counts: dict[str, int],
) -> None:
    """Posters, signs, notices, socket plates, whiteboards and screens on the walls of ``room``."""
    rect = plan.rooms[room].rect
    scale = _per_10m(plan, room)
    kinds = [k for k in WALL_KINDS for _ in range(round(counts.get(k, 0) * scale))]
    for kind in kinds:
        if kind == "poster":  # a photograph in its own proportions
            w = float(rng.uniform(0.5, 1.0))
            h = w * float(rng.uniform(0.7, 1.4))
            z0 = float(rng.uniform(0.9, 1.3))
            mat = Material(
                (1.0, 1.0, 1.0), tx.PHOTO, 1.0, variant=int(rng.integers(1, 2**31)),
                image=tx.PHOTOS[int(rng.integers(len(tx.PHOTOS)))],
            )  # fmt: skip
            picture = True
        elif kind == "sign":
            w = h = float(rng.uniform(0.2, 0.34))
            z0 = float(rng.uniform(1.5, 1.85))
            mat = cl.lab_material(rng, (1, 1, 1), tx.SIGN, 1.0, jitter=0.0)
            picture = True
        elif kind == "notice":
            w, h = 0.21, 0.297
            z0 = float(rng.uniform(1.15, 1.6))
            mat = cl.lab_material(rng, (1, 1, 1), tx.PAPER, 1.0, jitter=0.05)
            picture = True
        elif kind == "plate":
            w = h = 0.085
            z0 = float(rng.choice([0.3, 1.1]))
            white = rng.random() < 0.7
            mat = cl.lab_material(
                rng, (0.88, 0.88, 0.84) if white else (0.85, 0.08, 0.06), tx.PLATE, 1.0
            )
            picture = True
        elif kind == "whiteboard":
            w, h = float(rng.uniform(1.2, 1.8)), float(rng.uniform(0.9, 1.2))
            z0 = 0.9
            mat = cl.lab_material(rng, (0.92, 0.92, 0.9), tx.WHITEBOARD, 1.0, jitter=0.02)
            picture = True
        else:
            w = float(rng.uniform(0.8, 1.2))
            h = w * 0.5625
            z0 = float(rng.uniform(1.2, 1.5))
            mat = Material(
                (1.0, 1.0, 1.0), tx.PHOTO, 1.0, emissive=True,
                variant=int(rng.integers(1, 2**31)), emission=float(rng.uniform(1.0, 1.8)),
                image=tx.PHOTOS[int(rng.integers(len(tx.PHOTOS)))],
            )  # fmt: skip
            picture = True
        spot = _wall_spot(b, plan, room, rng, w, h, z0)
        if spot is None:
            continue
        side, along = spot
        cl.wall_panel(
            b, room, rect, side, along, z0, w, h, "screen" if kind == "screen" else kind, mat,
            picture=picture, thickness=0.02 if kind in ("whiteboard", "screen") else 0.01,
        )  # fmt: skip


def _wall_spot(
    b: SceneBuilder,
    plan: FloorPlan,
    room: int,
    rng: np.random.Generator,
    width: float,
    height: float,
    z0: float,
) -> tuple[int, float] | None:
    """A free place (side, centre along the wall) for a wall item, clear of doors and items.

    The place must have a wall behind it (``FloorPlan.wall_behind``).
    """
    rect = plan.rooms[room].rect
    doors = [d.rect for d in plan.doors if d.room == room or d.corridor == room]
    items = [o for o in b.objects if o.semantic == DISTRACTOR and o.room == room]
    for _ in range(30):
        side = int(rng.integers(4))
        length = rect.depth if side < 2 else rect.width
        start = rect.y0 if side < 2 else rect.x0
        if length < width + 0.6:
            continue
        along = start + float(rng.uniform(0.3 + width / 2, length - 0.3 - width / 2))
        lo, hi = fu.wall_box(rect, side, along, z0, width, height)
        lo_g = np.array(lo) - 0.08
        hi_g = np.array(hi) + 0.08
        # a wall behind it: not the open side of a corridor onto another one
        clash = not plan.wall_behind(rect, side, along - width / 2, along + width / 2)
        for d in doors:
            door = np.array([d.x0, d.y0, 0.0]), np.array([d.x1, d.y1, 2.1])
            if (lo_g - 0.3 < door[1]).all() and (door[0] < hi_g + 0.3).all():
                clash = True
        for o in items:
            c, s = np.array(o.center_m), np.array(o.size_m) / 2
            if (lo_g < c + s).all() and (c - s < hi_g).all():
                clash = True
        if not clash:
            return side, along
    return None


def _per_10m(plan: FloorPlan, room: int) -> float:
    """Corridor counts are per 10 m of corridor; room counts per room."""
    rect = plan.rooms[room].rect
    if plan.rooms[room].kind != "corridor":
        return 1.0
    return max(1.0, max(rect.width, rect.depth) / 10.0)


def _floor_items(
    b: SceneBuilder, plan: FloorPlan, room: int, rng: np.random.Generator, counts: dict[str, int]
) -> None:
    """Rugs, floor tape and cables in ``room`` (flat distractors, 2-8 mm high)."""
    rect = plan.rooms[room].rect
    scale = _per_10m(plan, room)
    for _ in range(round(counts.get("rug", 0) * scale)):
        w, d = float(rng.uniform(1.0, 2.0)), float(rng.uniform(0.7, 1.4))
        if rect.width < w + 0.8 or rect.depth < d + 0.8:
            continue
        x = float(rng.uniform(rect.x0 + 0.4, rect.x1 - 0.4 - w))
        y = float(rng.uniform(rect.y0 + 0.4, rect.y1 - 0.4 - d))
        mat = cl.lab_material(rng, cl.bright(rng), tx.RUG, float(max(w, d)))
        mat = replace(mat, uv_rect=(x, y, x + w, y + d))
        cl.floor_patch(b, room, (x, y), (x + w, y + d), "rug", mat, 0.006)
    for _ in range(round(counts.get("cable", 0) * scale)):
        # a cable across the floor: dark, 1.5 cm wide, 8 mm high
        length = float(rng.uniform(1.0, 3.0))
        along_x = bool(rng.random() < 0.5)
        span = rect.width if along_x else rect.depth
        if span < length + 0.6:
            continue
        if along_x:
            x = float(rng.uniform(rect.x0 + 0.3, rect.x1 - 0.3 - length))
            y = float(rng.uniform(rect.y0 + 0.3, rect.y1 - 0.3))
            lo, hi = (x, y), (x + length, y + 0.015)
        else:
            x = float(rng.uniform(rect.x0 + 0.3, rect.x1 - 0.3))
            y = float(rng.uniform(rect.y0 + 0.3, rect.y1 - 0.3 - length))
            lo, hi = (x, y), (x + 0.015, y + length)
        color = cl.NEUTRAL[int(rng.integers(2))] if rng.random() < 0.8 else cl.bright(rng)
        mat = cl.lab_material(rng, color, tx.PLASTIC, 0.1, jitter=0.1)
        cl.floor_patch(b, room, lo, hi, "cable", mat, 0.008)
    for _ in range(round(counts.get("tape", 0) * scale)):
        along_x = rect.width >= rect.depth if rng.random() < 0.7 else rect.width < rect.depth
        length = float(rng.uniform(1.5, 4.0))
        span = rect.width if along_x else rect.depth
        if span < length + 0.6:
            continue
        off = float(rng.uniform(0.3, 0.8))
        if along_x:
            x = float(rng.uniform(rect.x0 + 0.3, rect.x1 - 0.3 - length))
            y = rect.y0 + off if rng.random() < 0.5 else rect.y1 - off - 0.05
            lo, hi = (x, y), (x + length, y + 0.05)
        else:
            y = float(rng.uniform(rect.y0 + 0.3, rect.y1 - 0.3 - length))
            x = rect.x0 + off if rng.random() < 0.5 else rect.x1 - off - 0.05
            lo, hi = (x, y), (x + 0.05, y + length)
        color = (0.9, 0.72, 0.02) if rng.random() < 0.7 else (0.85, 0.85, 0.82)
        mat = cl.lab_material(rng, color, tx.MARKING, 0.5, jitter=0.05)
        cl.floor_patch(b, room, lo, hi, "floor_tape", mat, 0.002)


def restyle(
    b: SceneBuilder, plan: FloorPlan, rng: np.random.Generator, start: int, stop: int
) -> None:
    """Give parts ``start:stop`` of ``b`` lab materials (one per instance and plain material)."""
    _restyle_range(b, plan, rng, start, stop, {})


def _restyle_range(
    b: SceneBuilder,
    plan: FloorPlan | None,
    rng: np.random.Generator,
    start: int,
    stop: int,
    cache: dict[tuple[int, int, Material], Material],
) -> None:
    labels = {o.instance: o.label for o in b.objects}
    # Most real furniture is black, grey, white or beige: a neutral colour per instance.
    neutral: dict[int, tuple[float, float, float] | None] = {}
    for i in range(start, stop):
        part = b.parts[i]
        mat = part.material
        if mat.texture >= tx.FIRST_CODE or mat.variant:
            continue  # already a lab material
        key = (part.instance, part.room if part.instance == 0 else -1, mat)
        if key not in cache:
            label = labels.get(part.instance, "")
            if part.semantic == OBJECT and part.instance not in neutral:
                pick = rng.random() < cl.NEUTRAL_SHARE
                neutral[part.instance] = (
                    cl.NEUTRAL[int(rng.integers(len(cl.NEUTRAL)))] if pick else None
                )
            colour = neutral.get(part.instance) if label not in _KEEP_COLOUR else None
            frame = mat.texture == PLAIN and max(mat.color) < 0.35  # legs and frames stay metal
            natural = tuple(mat.color) in _WOOD_COLORS or tuple(mat.color) == fu._CARDBOARD
            if colour is not None and not (frame or natural or mat.no_depth):
                part = replace(part, material=replace(mat, color=colour))
            cache[key] = _lab_material(part, label, rng, plan)
        new = cache[key]
        if new.uv_rect is None and mat.texture in (POSTER, WINDOW):
            new = replace(new, uv_rect=_picture_uv(part.vertices, plan, part.room))
        b.parts[i] = replace(part, material=new)


def _picture_uv(
    vertices: np.ndarray, plan: FloorPlan | None, room: int
) -> tuple[float, float, float, float]:
    """uv_rect of a flat wall item from its box, upright as seen from the room."""
    lo, hi = vertices.min(0).astype(float), vertices.max(0).astype(float)
    thin = int(np.argmin(hi - lo))
    centre = plan.rooms[room].rect.center if plan is not None else (0.0, 0.0)
    mid = (lo + hi) / 2
    if thin == 0:
        normal = "+x" if centre[0] > mid[0] else "-x"
    else:
        normal = "+y" if centre[1] > mid[1] else "-y"
    return cl.face_uv(normal, lo, hi)


_WOOD_COLORS = {tuple(c) for c in fu._WOOD}
#: Objects whose plain colour stays (plants are green, cardboard is brown, wood is wood).
_KEEP_COLOUR = ("plant", "desk", "table")


def _lab_material(
    part: Part, label: str, rng: np.random.Generator, plan: FloorPlan | None
) -> Material:
    """The lab material of one plain part (by class, label and plain material)."""
    mat, semantic, room = part.material, part.semantic, part.room
    c = mat.color
    lm = cl.lab_material
    if semantic == FLOOR:
        area = plan.rooms[room].area if plan is not None else ""
        if mat.texture == CHECKER:
            tile = float(rng.uniform(0.3, 0.6))
            return lm(rng, c, tx.TILES, 4 * tile, jitter=0.05)
        if mat.texture == GRAIN and tuple(c) in _WOOD_COLORS:
            return lm(rng, c, tx.WOOD, float(rng.uniform(0.8, 1.4)), jitter=0.05)
        if mat.texture == GRAIN or area == "office":
            return lm(rng, c, tx.CARPET, 0.64, jitter=0.05)
        return lm(rng, c, tx.TILES, 1.2, jitter=0.05)  # door thresholds
    if semantic == WALL:
        return lm(rng, c, tx.PLASTER, float(rng.uniform(1.2, 2.0)), jitter=0.03)
    if semantic == CEILING:
        return lm(rng, c, tx.TILES, 2.4, jitter=0.02)
    if semantic == DISTRACTOR:
        if mat.texture == POSTER:
            image = tx.PHOTOS[int(rng.integers(len(tx.PHOTOS)))]
            return Material(
                (1.0, 1.0, 1.0), tx.PHOTO, 1.0, variant=int(rng.integers(1, 2**31)), image=image
            )
        if mat.texture == WINDOW:
            return Material(
                (1.0, 1.0, 1.0), tx.GLASS, 1.0, emissive=True,
                variant=int(rng.integers(1, 2**31)), emission=float(rng.uniform(6.0, 12.0)),
            )  # fmt: skip
        white = rng.random() < 0.6
        return lm(rng, (0.88, 0.88, 0.84) if white else c, tx.PLATE, 1.0)
    if mat.no_depth:  # black plastic or chrome
        code = tx.METAL if mat.texture == STRIPES else tx.PLASTIC
        return lm(rng, c, code, 0.1, no_depth=True)
    dark = max(c) < 0.35 and mat.texture not in (GRAIN, STRIPES, CHECKER)
    if semantic == SUPPORT or (dark and label in ("chair", "desk", "table")):
        return lm(rng, (0.5, 0.51, 0.54) if rng.random() < 0.5 else c, tx.METAL, 0.3)
    if label == "chair":
        return lm(rng, c, tx.FABRIC, 0.12)
    if label in ("desk", "table") or semantic == TABLE:
        if mat.texture == GRAIN:
            return lm(rng, c, tx.WOOD, float(rng.uniform(0.8, 1.4)), jitter=0.06)
        return lm(rng, c, tx.PLASTIC, 0.5, jitter=0.03)
    if label == "box":
        if mat.texture == GRAIN:
            return lm(rng, c, tx.CARDBOARD, 0.5, jitter=0.06)
        return lm(rng, c, tx.PLASTIC, 0.3)
    if label == "cabinet":
        return lm(rng, c, tx.WOOD if mat.texture == GRAIN else tx.METAL, 0.6, jitter=0.05)
    if label == "plant":
        return lm(rng, c, tx.FOLIAGE if mat.texture == GRAIN else tx.PLASTIC, 0.25)
    if label == "cereal_box":
        image = tx.PHOTOS[int(rng.integers(len(tx.PHOTOS)))]
        return Material(
            (1.0, 1.0, 1.0), tx.PHOTO, 0.3, variant=int(rng.integers(1, 2**31)), image=image
        )
    if label in ("soda_can", "flashlight"):
        return lm(rng, c, tx.METAL, 0.1)
    if label == "cap":
        return lm(rng, c, tx.FABRIC, 0.06)
    return lm(rng, c, tx.PLASTIC, 0.2)


__all__ = ["DISTRACTOR_COUNTS", "FLOOR_COUNTS", "dress", "restyle"]
