"""Placement of floor objects off a path, shared by the plain and the lab looks."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rliac_data.synth import furniture as fu
from rliac_data.synth.furniture import FloorMaker
from rliac_data.synth.plans import FloorPlan, Rect
from rliac_data.synth.scene import SceneBuilder


def dist_to_polyline(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance (m) of Nx2 points to an Mx2 polyline."""
    if poly is None or len(poly) < 2:
        return np.full(len(pts), np.inf)
    a, b = poly[:-1], poly[1:]
    ab = b - a
    denom = np.maximum((ab**2).sum(1), 1e-12)
    t = np.clip(((pts[:, None, :] - a[None]) * ab[None]).sum(2) / denom[None], 0, 1)
    proj = a[None] + t[..., None] * ab[None]
    return np.sqrt(((pts[:, None, :] - proj) ** 2).sum(2)).min(1)


def place_floor_objects(
    b: SceneBuilder,
    plan: FloorPlan,
    room: int,
    rng: np.random.Generator,
    count: int,
    path: np.ndarray,
    taken: list[Rect],
    *,
    path_clear_m: float = 0.45,
    max_path_m: float = 1.7,
    makers: Sequence[tuple[FloorMaker, float]] = fu.FLOOR_OBJECTS,
) -> int:
    """Stand ``count`` floor objects in ``room``, off the path and the walls.

    Objects keep ``path_clear_m`` (m) from the polyline ``path`` and their
    centre within ``max_path_m`` of it, 0.2 m from the walls, 1.4 m from the
    room's doors and 0.25 m from every footprint in ``taken`` (which grows).
    ``makers``: (maker, relative frequency). Returns how many were placed.
    """
    rect = plan.rooms[room].rect
    doors = [np.array(d.inside_xy) for d in plan.doors if d.room == room]
    kinds = [m for m, _ in makers]
    weights = np.array([w for _, w in makers])
    weights /= weights.sum()
    placed = 0
    for _ in range(count * 40):
        if placed >= count:
            break
        x = rng.uniform(rect.x0 + 0.5, rect.x1 - 0.5)
        y = rng.uniform(rect.y0 + 0.5, rect.y1 - 0.5)
        pt = np.array([[x, y]])
        d_path = float(dist_to_polyline(pt, path)[0])
        if d_path < path_clear_m + 0.1 or d_path > max_path_m:
            continue
        if any(np.linalg.norm(pt[0] - d) < 1.4 for d in doors):
            continue
        # Build on a scratch builder first to learn the footprint.
        scratch = SceneBuilder()
        k = int(rng.choice(len(kinds), p=weights))
        state = rng.bit_generator.state
        fp = kinds[k](scratch, rng, room, x, y)
        grown = Rect(fp.x0 - 0.25, fp.y0 - 0.25, fp.x1 + 0.25, fp.y1 + 0.25)
        ok = (
            fp.x0 >= rect.x0 + 0.2
            and fp.x1 <= rect.x1 - 0.2
            and fp.y0 >= rect.y0 + 0.2
            and fp.y1 <= rect.y1 - 0.2
            and not any(
                grown.x0 < t.x1 and t.x0 < grown.x1 and grown.y0 < t.y1 and t.y0 < grown.y1
                for t in taken
            )
        )
        cx, cy = fp.center
        corners = np.array(
            [
                [fp.x0, fp.y0],
                [fp.x1, fp.y0],
                [fp.x1, fp.y1],
                [fp.x0, fp.y1],
                [cx, fp.y0],
                [cx, fp.y1],
                [fp.x0, cy],
                [fp.x1, cy],
            ]
        )
        if ok and dist_to_polyline(corners, path).min() < path_clear_m:
            ok = False
        if not ok:
            continue
        rng.bit_generator.state = state
        kinds[k](b, rng, room, x, y)
        taken.append(fp)
        placed += 1
    return placed


__all__ = ["dist_to_polyline", "place_floor_objects"]
