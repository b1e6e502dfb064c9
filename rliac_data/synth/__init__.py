"""Synthetic RGB-D buildings: the default dataset and every format fixture.

Typical use::

    from rliac_data.synth import BUILDINGS, generate
    b = generate("office", frames=200, seed=0, size=(640, 480))  # cheap
    for view in b.views():                                       # rendered lazily
        view.frame.rgb, view.frame.depth_mm, view.instance_id

See docs/synth.md for the buildings, the rendering and the ground truth.
"""

from __future__ import annotations

from rliac_data.synth.building import (
    BUILDINGS,
    DEFAULT_STYLE,
    FRAME_PERIOD_NS,
    GENERATOR_VERSION,
    START_NS,
    STYLES,
    SyntheticBuilding,
    SyntheticSequence,
    SyntheticView,
    generate,
)
from rliac_data.synth.fingerprint import generator_fingerprint
from rliac_data.synth.kinect import MAX_DEPTH_M, MIN_DEPTH_M, KinectModel
from rliac_data.synth.labels import (
    CEILING,
    DISTRACTOR,
    FLOOR,
    NONE,
    OBJECT,
    SEMANTIC_NAMES,
    SUPPORT,
    TABLE,
    WALL,
)
from rliac_data.synth.scene import SceneObject

__all__ = [
    "BUILDINGS",
    "CEILING",
    "DEFAULT_STYLE",
    "DISTRACTOR",
    "FLOOR",
    "FRAME_PERIOD_NS",
    "GENERATOR_VERSION",
    "MAX_DEPTH_M",
    "MIN_DEPTH_M",
    "NONE",
    "OBJECT",
    "SEMANTIC_NAMES",
    "START_NS",
    "STYLES",
    "SUPPORT",
    "TABLE",
    "WALL",
    "KinectModel",
    "SceneObject",
    "SyntheticBuilding",
    "SyntheticSequence",
    "SyntheticView",
    "generate",
    "generator_fingerprint",
]
