"""Per-pixel classes of the synthetic scenes and how they map to ground truth.

``SyntheticView.semantic`` holds one of these codes per pixel; the
ground-truth saliency mask follows the paper's definition (objects standing
on the floor or on a table are salient, everything else is not), with
:data:`GT_IGNORE` where neither answer is right.
"""

from __future__ import annotations

import numpy as np

from rliac_data.schema import GT_IGNORE, GT_NOT_SALIENT, GT_SALIENT

#: No surface hit (never happens inside a closed building).
NONE = 0
#: Floor of a room, corridor or doorway.
FLOOR = 1
#: Walls, door lintels.
WALL = 2
#: Ceiling.
CEILING = 3
#: Top of a table that carries tabletop objects (the major plane of a room scene).
TABLE = 4
#: Legs and frame under a tabletop (neither plane nor object: ignored).
SUPPORT = 5
#: An object standing on the floor or on a table: salient.
OBJECT = 6
#: Flat, visually striking things on walls (sockets, posters, windows): not salient.
DISTRACTOR = 7

#: Code -> name, for docs and debugging.
SEMANTIC_NAMES: dict[int, str] = {
    NONE: "none",
    FLOOR: "floor",
    WALL: "wall",
    CEILING: "ceiling",
    TABLE: "table",
    SUPPORT: "support",
    OBJECT: "object",
    DISTRACTOR: "distractor",
}

#: Codes whose pixels carry instance id 0.
STRUCTURE = (FLOOR, WALL, CEILING)

#: Lookup table semantic code -> ground-truth saliency value.
GT_OF_SEMANTIC = np.full(256, GT_IGNORE, dtype=np.uint8)
GT_OF_SEMANTIC[[FLOOR, WALL, CEILING, TABLE, DISTRACTOR]] = GT_NOT_SALIENT
GT_OF_SEMANTIC[OBJECT] = GT_SALIENT

__all__ = [
    "CEILING",
    "DISTRACTOR",
    "FLOOR",
    "GT_IGNORE",
    "GT_NOT_SALIENT",
    "GT_OF_SEMANTIC",
    "GT_SALIENT",
    "NONE",
    "OBJECT",
    "SEMANTIC_NAMES",
    "STRUCTURE",
    "SUPPORT",
    "TABLE",
    "WALL",
]
