"""Depth-based object segmentation (the learning signal of RL-IAC) and SegBoxes.

Typical use::

    from rliac_data.segmentation import Segmenter, SegmentationParams
    seg = Segmenter(camera, SegmentationParams.profile("floor"))
    for frame in frames:                      # one sequence, in order
        result = seg(frame.depth_mm)
        result.mask, result.boxes, result.plane_camera

    seq = SequenceSegmenter(camera)           # frames of several sequences, any order
    seq(frame).mask                           # one plane tracker per sequence

See docs/segmentation.md for the steps, the parameters and the deviations
from the paper.
"""

from __future__ import annotations

from rliac_data.segmentation.clusters import FILTERS, LABEL_OBJECT, Candidate
from rliac_data.segmentation.params import PROFILES, SegmentationParams
from rliac_data.segmentation.plane import Plane
from rliac_data.segmentation.segmenter import (
    SegmentationResult,
    Segmenter,
    segment,
    up_from_pose,
)
from rliac_data.segmentation.sequence import SequenceSegmenter, sequence_of
from rliac_data.segmentation.walls import Wall

__all__ = [
    "FILTERS",
    "LABEL_OBJECT",
    "PROFILES",
    "Candidate",
    "Plane",
    "SegmentationParams",
    "SegmentationResult",
    "Segmenter",
    "SequenceSegmenter",
    "Wall",
    "segment",
    "sequence_of",
    "up_from_pose",
]
