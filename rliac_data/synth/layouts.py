"""The four building templates: plan, furniture, lights and recording specs.

Each template draws its dimensions, door positions, furniture and
distractors from a numpy Generator seeded by (seed, building), so a seed
gives one building and nothing depends on global state.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from rliac_data.synth import clutter as cl
from rliac_data.synth import furniture as fu
from rliac_data.synth import lab
from rliac_data.synth.labels import CEILING, FLOOR, WALL
from rliac_data.synth.lights import Lights, ceiling_lights
from rliac_data.synth.placement import place_floor_objects
from rliac_data.synth.plans import FloorPlan, Rect, Room, snap
from rliac_data.synth.render import Lighting
from rliac_data.synth.scene import CHECKER, GRAIN, PLAIN, Material, SceneBuilder
from rliac_data.synth.trajectory import mount

#: Robot mount: Kinect 1 m above the floor, tilted 20 degrees down.
ROBOT_MOUNT = mount(1.0, np.deg2rad(20.0))
#: A person carrying the camera along a corridor: 1.4 m, 30 degrees down.
WALK_MOUNT = mount(1.4, np.deg2rad(30.0), forward_m=0.0)
#: Proto-region size (m).
REGION_SIZE_M = 5.0

#: Room sequences are named after the 8 scenes of the Washington RGB-D Scenes v1 release, in
#: its order (a test keeps them equal to ``rliac_data.converters.washington.V1_SCENES``; the
#: core does not import the converters).
ROOM_SEQUENCE_NAMES: tuple[str, ...] = (
    "desk_1",
    "desk_2",
    "desk_3",
    "kitchen_small_1",
    "meeting_small_1",
    "table_1",
    "table_small_1",
    "table_small_2",
)


@dataclass(frozen=True)
class Orbit:
    """Hand-held arc around the tables of a room (m, rad)."""

    center_xy: tuple[float, float]
    target_z: float
    radius_m: float
    height_m: float
    arc_rad: float
    start_rad: float


@dataclass(frozen=True)
class SequenceSpec:
    """One recording of a building.

    Attributes:
        name: sequence name (frame names are ``<name>/<name>_<n>``).
        kind: "robot" (mounted Kinect on a polyline), "walk" (hand-held
            along a corridor) or "handheld" (orbit around tables).
        room: room index for walk / handheld, -1 for a robot tour.
        default_frames: frame count of the default building.
        min_frames: fewest frames that still give every region a frame.
        waypoints: Nx2 path (m) for robot / walk.
        orbit: arc for handheld.
        subsequences: regions the sequence is cut into (handheld), 0 otherwise.
        support_z: height of the major plane (floor 0 or table top) (m).
    """

    name: str
    kind: str
    room: int
    default_frames: int
    min_frames: int
    waypoints: np.ndarray | None = None
    orbit: Orbit | None = None
    subsequences: int = 0
    support_z: float = 0.0


@dataclass
class Layout:
    """Everything a building is made of, before any rendering."""

    building: str
    plan: FloorPlan
    builder: SceneBuilder
    sequences: list[SequenceSpec]
    profile: str
    lighting: Lighting
    obstacles: list[Rect] = field(default_factory=list)
    #: Lamps of the lab look (None in the plain look).
    lights: Lights | None = None


def _dress(
    decor: np.random.Generator | None,
    b: SceneBuilder,
    plan: FloorPlan,
    taken: list[Rect],
    **where: object,
) -> Lights | None:
    """The lab look (:func:`rliac_data.synth.lab.dress`) and its lamps; nothing when ``decor`` is None."""
    if decor is None:
        return None
    lab.dress(b, plan, decor, taken, **where)  # type: ignore[arg-type]
    return ceiling_lights(plan, taken, decor)


def _orbit_path(o: Orbit) -> np.ndarray:
    """The hand-held camera's arc as a 64-point polyline (m)."""
    a = o.start_rad + np.linspace(0.0, o.arc_rad, 64)
    return np.column_stack(
        [o.center_xy[0] + o.radius_m * np.cos(a), o.center_xy[1] + o.radius_m * np.sin(a)]
    )


# -- helpers -----------------------------------------------------------------


def _loop(
    rect: Rect, inset: float, start: tuple[float, float], clockwise: bool = False
) -> np.ndarray:
    """Closed loop (m) on ``rect`` inset, from the corner nearest ``start``."""
    r = rect.inset(inset)
    corners = np.array([[r.x0, r.y0], [r.x1, r.y0], [r.x1, r.y1], [r.x0, r.y1]])
    if clockwise:
        corners = corners[::-1]
    k = int(np.argmin(np.linalg.norm(corners - np.asarray(start), axis=1)))
    order = np.roll(corners, -k, axis=0)
    return np.vstack([order, order[:1]])


def _lighting(rng: np.random.Generator, rooms: int) -> Lighting:
    direction = np.column_stack(
        [rng.uniform(-0.5, 0.5, rooms), rng.uniform(-0.5, 0.5, rooms), -np.ones(rooms)]
    )
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    gain = rng.uniform(0.72, 1.12, (rooms, 1)) * rng.uniform(0.93, 1.07, (rooms, 3))
    return Lighting(direction.astype(np.float32), gain.astype(np.float32))


_FLOORS = {
    "corridor": lambda rng: Material((0.55, 0.55, 0.52), CHECKER, 0.3),
    "lab": lambda rng: Material((0.7, 0.7, 0.68), CHECKER, 0.5),
    "hall": lambda rng: Material((0.78, 0.7, 0.58), CHECKER, 0.6),
    "office": lambda rng: Material((0.3, 0.35, 0.45), GRAIN, 0.3),
}
_WALLS = [(0.86, 0.85, 0.8), (0.8, 0.82, 0.85), (0.9, 0.86, 0.76), (0.78, 0.8, 0.74)]


def _floor_material(rng: np.random.Generator, room: Room) -> Material:
    make = _FLOORS.get(room.area)
    if make is not None:
        return make(rng)
    if rng.random() < 0.5:
        r, g, b = (float(v) for v in rng.uniform(0.35, 0.65, 3))
        return Material((r, g, b), GRAIN, 0.3)
    return Material(fu._WOOD[int(rng.integers(len(fu._WOOD)))], GRAIN, 0.8)


def _structure(b: SceneBuilder, plan: FloorPlan, rng: np.random.Generator) -> None:
    """Floors, ceilings, walls and door lintels."""
    h = plan.height_m
    for i, room in enumerate(plan.rooms):
        r = room.rect
        b.add_box(
            (r.x0, r.y0, -0.05),
            (r.x1, r.y1, 0.0),
            semantic=FLOOR,
            material=_floor_material(rng, room),
            room=i,
        )
        b.add_box(
            (r.x0, r.y0, h),
            (r.x1, r.y1, h + 0.05),
            semantic=CEILING,
            material=Material((0.93, 0.93, 0.9)),
            room=i,
        )
    for d in plan.doors:
        r = d.rect
        b.add_box(
            (r.x0, r.y0, -0.05),
            (r.x1, r.y1, 0.0),
            semantic=FLOOR,
            material=Material((0.5, 0.5, 0.5)),
            room=d.room,
        )
        b.add_box(
            (r.x0, r.y0, 2.05),
            (r.x1, r.y1, h + 0.05),
            semantic=WALL,
            material=Material((0.75, 0.72, 0.65)),
            room=d.room,
        )
    wall_color = [_WALLS[int(rng.integers(len(_WALLS)))] for _ in plan.rooms]
    stripes = [rng.random() < 0.3 for _ in plan.rooms]
    for w in plan.wall_rects():
        owner = int(plan.room_at(np.array([w.center]))[0])
        mat = Material(wall_color[owner], 1 if stripes[owner] else PLAIN, 0.6)
        b.add_box(
            (w.x0, w.y0, -0.05), (w.x1, w.y1, h + 0.05), semantic=WALL, material=mat, room=owner
        )


def _doors_on(plan: FloorPlan, room: int) -> list[Rect]:
    return [d.rect for d in plan.doors if d.room == room or d.corridor == room]


def _distractors(
    b: SceneBuilder,
    plan: FloorPlan,
    room: int,
    rng: np.random.Generator,
    posters: int,
    sockets: int,
    windows: int,
) -> None:
    """Flat distractors on the walls of ``room``, clear of its doorways.

    A distractor needs a wall behind it: where two corridors meet, the side of
    one that opens onto the other has none (a socket there would hang in the
    air, an object to any depth segmentation).
    """
    rect = plan.rooms[room].rect
    doors = _doors_on(plan, room)
    kinds = ["poster"] * posters + ["socket"] * sockets + ["window"] * windows
    placed: list[tuple[int, float, float, float, float]] = []
    for kind in kinds:
        for _ in range(30):
            side = int(rng.integers(4))
            length = rect.depth if side < 2 else rect.width
            start = rect.y0 if side < 2 else rect.x0
            if kind == "poster":
                width, height = rng.uniform(0.5, 0.9), rng.uniform(0.6, 1.0)
                z0, mat = rng.uniform(0.9, 1.3), fu.poster_material(rng)
            elif kind == "socket":
                width, height, z0, mat = 0.08, 0.08, rng.uniform(0.25, 0.35), fu.SOCKET
            else:
                width, height = rng.uniform(1.0, 1.6), rng.uniform(0.9, 1.2)
                z0, mat = 0.95, fu.WINDOW_GLASS
            if length < width + 0.6:
                continue
            along = start + rng.uniform(0.3 + width / 2, length - 0.3 - width / 2)
            lo_a, hi_a = along - width / 2 - 0.2, along + width / 2 + 0.2
            clash = not plan.wall_behind(rect, side, along - width / 2, along + width / 2)
            for d in doors:
                d_lo, d_hi = (d.y0, d.y1) if side < 2 else (d.x0, d.x1)
                on_side = (
                    (side == 0 and d.x1 <= rect.x0 + 0.01)
                    or (side == 1 and d.x0 >= rect.x1 - 0.01)
                    or (side == 2 and d.y1 <= rect.y0 + 0.01)
                    or (side == 3 and d.y0 >= rect.y1 - 0.01)
                )
                if on_side and lo_a < d_hi and d_lo < hi_a:
                    clash = True
            for p_side, p_lo, p_hi, p_z0, p_z1 in placed:
                if (
                    p_side == side
                    and lo_a < p_hi
                    and p_lo < hi_a
                    and z0 < p_z1
                    and p_z0 < z0 + height
                ):
                    clash = True
            if not clash:
                cl.wall_panel(b, room, rect, side, along, z0, width, height, kind, mat)
                placed.append((side, lo_a, hi_a, z0, z0 + height))
                break


# -- office (ENSTA-like) -----------------------------------------------------


def office(rng: np.random.Generator, decor: np.random.Generator | None = None) -> Layout:
    """Labs, offices and a hall along a long empty corridor; one robot tour.

    ``decor``: the lab look's generator (None: the plain look), as for every template.
    """
    cw = snap(rng.uniform(1.9, 2.3))
    rooms: list[Room] = []
    corridor_idx = 0
    north = [("lab_1", "lab", (9.0, 11.0), (7.0, 8.0))]
    north += [(f"office_{k}", "office", (3.8, 4.5), (4.2, 4.8)) for k in (1, 2, 3)]
    north += [("lab_2", "lab", (8.5, 10.0), (6.5, 7.5))]
    south = [(f"office_{k}", "office", (3.8, 4.5), (4.0, 4.6)) for k in (4, 5)]
    south += [("hall", "hall", (19.0, 22.0), (12.0, 14.0))]
    placed: list[tuple[str, str, Rect]] = []
    x = 0.0
    for name, area, wr, dr in north:
        w, d = snap(rng.uniform(*wr)), snap(rng.uniform(*dr))
        placed.append((name, area, Rect(x, cw + 0.1, snap(x + w), snap(cw + 0.1 + d))))
        x = snap(x + w + 0.1)
    x_north = x - 0.1
    x = 0.0
    for name, area, wr, dr in south:
        w, d = snap(rng.uniform(*wr)), snap(rng.uniform(*dr))
        if name == "hall":
            x = snap(max(x, x_north - w))
        placed.append((name, area, Rect(x, snap(-0.1 - d), snap(x + w), -0.1)))
        x = snap(x + w + 0.1)
    length = snap(max(x - 0.1, x_north))
    rooms.append(Room("corridor", "corridor", Rect(0.0, 0.0, length, cw), "corridor"))
    rooms += [Room(n, a, r, "robot") for n, a, r in placed]
    plan = FloorPlan(rooms, height_m=2.6)
    for i in range(1, len(rooms)):
        r = rooms[i].rect
        plan.add_door(i, corridor_idx, rng.uniform(r.x0 + 0.9, r.x1 - 0.9), 1.0)

    # Robot tour: along the corridor, into every room for a loop, and back
    # past the labs and the hall on the return leg.
    mid = cw / 2
    doors = sorted(plan.doors, key=lambda d: d.rect.center[0])

    def visit(door_list: list, insets: dict[str, list[float]], clockwise: bool) -> list[np.ndarray]:
        pts: list[np.ndarray] = []
        for d in door_list:
            room = rooms[d.room]
            loops = insets.get(room.area, [])
            if not loops:
                continue
            pts += [np.array([[d.outside_xy[0], mid], d.outside_xy, d.inside_xy])]
            for inset in loops:
                pts.append(
                    _loop(
                        room.rect,
                        min(inset, room.rect.width / 2.6, room.rect.depth / 2.6),
                        d.inside_xy,
                        clockwise,
                    )
                )
                pts.append(np.array([d.inside_xy]))
            pts.append(np.array([d.outside_xy, [d.outside_xy[0], mid]]))
        return pts

    # Objects stand between and inside these loops; the return leg drives the
    # same loops the other way round, so the camera sees their other side.
    loops = {"lab": [1.3], "office": [1.0], "hall": [1.3, 4.2]}
    out = visit(doors, loops, False)
    back = visit(doors[::-1], {"lab": [1.3], "hall": [4.2]}, True)
    tour = np.vstack(
        [
            np.array([[0.7, mid]]),
            *out,
            np.array([[length - 0.7, mid]]),
            *back,
            np.array([[0.7, mid]]),
        ]
    )
    b = SceneBuilder()
    _structure(b, plan, rng)
    taken: list[Rect] = []
    counts = {"lab": 14, "office": 4, "hall": 34}
    for i, room in enumerate(rooms):
        if room.area == "corridor":
            _distractors(b, plan, i, rng, posters=0, sockets=8, windows=1)
            continue
        place_floor_objects(b, plan, i, rng, counts[room.area], tour, taken)
        if room.area == "hall":
            _distractors(b, plan, i, rng, posters=9, sockets=6, windows=5)
        elif room.area == "lab":
            _distractors(b, plan, i, rng, posters=3, sockets=4, windows=2)
        else:
            _distractors(b, plan, i, rng, posters=1, sockets=2, windows=1)
    seq = SequenceSpec("ensta", "robot", -1, 4000, 20, waypoints=tour)
    lighting = _lighting(rng, len(rooms))
    lights = _dress(decor, b, plan, taken, path=tour)
    return Layout("office", plan, b, [seq], "floor", lighting, taken, lights)


# -- table rooms and artificial buildings -----------------------------------


def _table_room(
    b: SceneBuilder, plan: FloorPlan, room: int, rng: np.random.Generator, taken: list[Rect]
) -> tuple[Orbit, float]:
    """Furnish a hand-held scene room: tables, tabletop objects, chairs, distractors."""
    rect = plan.rooms[room].rect
    cx, cy = rect.center
    z = float(rng.uniform(0.72, 0.78))
    tw, td = rng.uniform(1.0, 1.4), rng.uniform(0.6, 0.8)
    if rng.random() < 0.5:
        tw, td = td, tw
    tables = [Rect(cx - tw / 2, cy - td / 2, cx + tw / 2, cy + td / 2)]
    if rng.random() < 0.35:  # a second small table beside the first
        t0 = tables[0]
        tables.append(Rect(t0.x1 + 0.35, cy - 0.3, t0.x1 + 0.95, cy + 0.3))
    for t in tables:
        fu.table(b, rng, room, t, z)
        taken.append(t)
        makers = [m for m, _ in fu.TABLE_OBJECTS]
        weights = np.array([w for _, w in fu.TABLE_OBJECTS])
        weights /= weights.sum()
        count = int(rng.integers(4, 8)) if t is tables[0] else int(rng.integers(1, 3))
        feet: list[Rect] = []
        for _ in range(count * 40):
            if len(feet) >= count:
                break
            x = rng.uniform(t.x0 + 0.08, t.x1 - 0.08)
            y = rng.uniform(t.y0 + 0.08, t.y1 - 0.08)
            k = int(rng.choice(len(makers), p=weights))
            state = rng.bit_generator.state
            fp = makers[k](SceneBuilder(), rng, room, x, y, z)
            g = Rect(fp.x0 - 0.06, fp.y0 - 0.06, fp.x1 + 0.06, fp.y1 + 0.06)
            if (
                fp.x0 < t.x0 + 0.02
                or fp.x1 > t.x1 - 0.02
                or fp.y0 < t.y0 + 0.02
                or fp.y1 > t.y1 - 0.02
            ):
                continue
            if any(g.x0 < f.x1 and f.x0 < g.x1 and g.y0 < f.y1 and f.y0 < g.y1 for f in feet):
                continue
            rng.bit_generator.state = state
            makers[k](b, rng, room, x, y, z)
            feet.append(fp)
    # Sometimes a chair pulled up to the main table (salient, but below the
    # tabletop plane: kept rare so that chairs do not dominate the masks).
    t0 = tables[0]
    for side in rng.permutation(4)[: int(rng.random() < 0.4)]:
        x, y = t0.center
        if side == 0:
            x = t0.x0 - 0.45
        elif side == 1:
            x = t0.x1 + 0.45
        elif side == 2:
            y = t0.y0 - 0.45
        else:
            y = t0.y1 + 0.45
        fp = fu.chair(b, rng, room, x, y)
        taken.append(fp)
    _distractors(
        b,
        plan,
        room,
        rng,
        posters=int(rng.integers(1, 4)),
        sockets=3,
        windows=int(rng.integers(0, 2)),
    )
    ux = (min(rect.width, rect.depth) / 2) - 0.45
    orbit = Orbit(
        center_xy=(cx, cy),
        target_z=z,
        radius_m=float(np.clip(ux, 1.2, 2.0)),
        height_m=float(rng.uniform(1.35, 1.6)),
        arc_rad=float(rng.uniform(1.4, 1.9) * np.pi),
        start_rad=float(rng.uniform(0, 2 * np.pi)),
    )
    return orbit, z


def _room_spec(
    plan: FloorPlan,
    idx: int,
    b: SceneBuilder,
    rng: np.random.Generator,
    taken: list[Rect],
    default_frames: int,
) -> SequenceSpec:
    orbit, z = _table_room(b, plan, idx, rng, taken)
    k = int(rng.integers(5, 7))
    return SequenceSpec(
        plan.rooms[idx].name,
        "handheld",
        idx,
        default_frames,
        k,
        orbit=orbit,
        subsequences=k,
        support_z=z,
    )


def room(rng: np.random.Generator, decor: np.random.Generator | None = None) -> Layout:
    """One room with a tabletop scene, filmed hand-held."""
    w, d = snap(rng.uniform(4.6, 5.4)), snap(rng.uniform(4.2, 5.0))
    plan = FloorPlan([Room("desk_1", "desk_1", Rect(0.0, 0.0, w, d), "table")], height_m=2.5)
    b = SceneBuilder()
    _structure(b, plan, rng)
    taken: list[Rect] = []
    spec = _room_spec(plan, 0, b, rng, taken, 300)
    lighting = _lighting(rng, 1)
    assert spec.orbit is not None
    lights = _dress(decor, b, plan, taken, orbits={0: _orbit_path(spec.orbit)})
    return Layout("room", plan, b, [spec], "tabletop", lighting, taken, lights)


def _corridor_walk(plan: FloorPlan, idx: int, default_frames: int) -> SequenceSpec:
    r = plan.rooms[idx].rect
    if r.width >= r.depth:
        pts = np.array([[r.x0 + 0.5, r.center[1]], [r.x1 - 0.5, r.center[1]]])
        length = r.width
    else:
        pts = np.array([[r.center[0], r.y0 + 0.5], [r.center[0], r.y1 - 0.5]])
        length = r.depth
    segments = max(1, round(length / REGION_SIZE_M))
    return SequenceSpec(
        plan.rooms[idx].name,
        "walk",
        idx,
        default_frames,
        segments,
        waypoints=pts,
        subsequences=segments,
    )


def _artificial(
    rng: np.random.Generator,
    building: str,
    corridors: list[Rect],
    rooms_at: list[tuple[int, int, str]],
    decor: np.random.Generator | None = None,
) -> Layout:
    """Table rooms attached to corridors.

    Args:
        corridors: corridor rectangles (m).
        rooms_at: (corridor index, 5 m segment, side "n"/"s"/"e"/"w") per room.
    """
    rooms = [Room(f"corridor_{k + 1}", "corridor", c, "corridor") for k, c in enumerate(corridors)]
    for k, (ci, seg, side) in enumerate(rooms_at):
        c = corridors[ci]
        w = snap(rng.uniform(4.4, 4.8))
        d = snap(rng.uniform(4.2, 4.8))
        if side in "ns":
            x0 = snap(c.x0 + seg * REGION_SIZE_M + 0.1)
            y0 = snap(c.y1 + 0.1) if side == "n" else snap(c.y0 - 0.1 - d)
            rect = Rect(x0, y0, snap(x0 + w), snap(y0 + d))
        else:
            y0 = snap(c.y0 + seg * REGION_SIZE_M + 0.1)
            x0 = snap(c.x1 + 0.1) if side == "e" else snap(c.x0 - 0.1 - d)
            rect = Rect(x0, y0, snap(x0 + d), snap(y0 + w))
        name = ROOM_SEQUENCE_NAMES[k]
        rooms.append(Room(name, name, rect, "table"))
    plan = FloorPlan(rooms, height_m=2.5)
    for k, (ci, _, side) in enumerate(rooms_at):
        r = rooms[len(corridors) + k].rect
        lo, hi = (r.x0, r.x1) if side in "ns" else (r.y0, r.y1)
        plan.add_door(len(corridors) + k, ci, rng.uniform(lo + 0.9, hi - 0.9), 1.0)
    b = SceneBuilder()
    _structure(b, plan, rng)
    taken: list[Rect] = []
    specs: list[SequenceSpec] = []
    for i in range(len(corridors)):
        _distractors(
            b, plan, i, rng, posters=0, sockets=max(2, round(rooms[i].rect.width / 6)), windows=0
        )
    for i in range(len(corridors), len(rooms)):
        specs.append(_room_spec(plan, i, b, rng, taken, 190))
    for i in range(len(corridors)):
        walk = _corridor_walk(plan, i, 0)
        specs.append(
            SequenceSpec(
                walk.name,
                walk.kind,
                walk.room,
                35 * walk.subsequences,
                walk.min_frames,
                waypoints=walk.waypoints,
                subsequences=walk.subsequences,
            )
        )
    lighting = _lighting(rng, len(rooms))
    orbits = {s.room: _orbit_path(s.orbit) for s in specs if s.orbit is not None}
    lights = _dress(decor, b, plan, taken, orbits=orbits, corridor_objects=False)
    return Layout(building, plan, b, specs, "tabletop", lighting, taken, lights)


def short_corridor(rng: np.random.Generator, decor: np.random.Generator | None = None) -> Layout:
    """Five table rooms on a 15 m corridor (3 regions)."""
    cw = snap(rng.uniform(1.8, 2.2))
    corridor = Rect(0.0, 0.0, 15.0, cw)
    rooms_at = [(0, 0, "n"), (0, 1, "n"), (0, 2, "n"), (0, 0, "s"), (0, 2, "s")]
    return _artificial(rng, "short-corridor", [corridor], rooms_at, decor)


def long_corridor(rng: np.random.Generator, decor: np.random.Generator | None = None) -> Layout:
    """Eight table rooms on three 60 m corridors (about half the regions)."""
    cw = snap(rng.uniform(1.8, 2.2))
    a = Rect(0.0, 0.0, 60.0, cw)
    bb = Rect(60.0 - cw, cw, 60.0, 60.0 + 2 * cw)
    c = Rect(0.0, 60.0 + cw, 60.0 - cw, 60.0 + 2 * cw)
    rooms_at = [
        (0, 1, "s"),
        (0, 5, "s"),
        (0, 9, "s"),
        (1, 3, "e"),
        (1, 8, "e"),
        (2, 2, "n"),
        (2, 6, "n"),
        (2, 10, "n"),
    ]
    return _artificial(rng, "long-corridor", [a, bb, c], rooms_at, decor)


#: Building name -> template.
TEMPLATES: dict[str, Callable[[np.random.Generator, np.random.Generator | None], Layout]] = {
    "room": room,
    "office": office,
    "short-corridor": short_corridor,
    "long-corridor": long_corridor,
}

__all__ = [
    "REGION_SIZE_M",
    "ROBOT_MOUNT",
    "TEMPLATES",
    "WALK_MOUNT",
    "Layout",
    "Orbit",
    "SequenceSpec",
]
