"""One plane tracker per sequence, whatever the order of the frames."""

from __future__ import annotations

import numpy as np
import pytest
from segmentation.seg_scenes import Scene

from rliac_data.camera import Camera
from rliac_data.errors import DatasetError
from rliac_data.frame import Frame
from rliac_data.segmentation import SegmentationParams, SequenceSegmenter, sequence_of

CAMERA = Camera.kinect(160, 120)
PARAMS = SegmentationParams.profile("floor")


def _frames(seq: str, scene: Scene, n: int, *, pose: bool) -> list[Frame]:
    depth, _ = scene.render(CAMERA)
    p = scene.pose_map_camera() if pose else None
    return [Frame(f"{seq}/{seq}_{i}", i, None, depth, p) for i in range(n)]


def test_interleaved_sequences_equal_each_sequence_alone() -> None:
    low = _frames(
        "low",
        Scene(height_m=0.8, tilt_deg=25, boxes=((-0.3, 1.5, 0, 0.2, 1.9, 0.4),)),
        3,
        pose=True,
    )
    high = _frames("high", Scene(height_m=1.2, tilt_deg=15, walls_y_m=(4.0,)), 3, pose=False)
    alone = [SequenceSegmenter(CAMERA, PARAMS) for _ in range(2)]
    expected = {f.name: alone[0](f) for f in low} | {f.name: alone[1](f) for f in high}
    mixed = SequenceSegmenter(CAMERA, PARAMS)
    for frame in [x for pair in zip(low, high, strict=True) for x in pair]:
        got = mixed(frame)
        want = expected[frame.name]
        assert np.array_equal(got.mask, want.mask), frame.name
        assert got.plane_camera == want.plane_camera


def test_sequence_of_and_missing_depth() -> None:
    assert sequence_of("desk_1/desk_1_17") == "desk_1" and sequence_of("img7") == ""
    frame = Frame("a/a_0", 0, np.zeros((120, 160, 3), np.uint8))
    with pytest.raises(DatasetError, match="no depth_mm"):
        SequenceSegmenter(CAMERA, PARAMS)(frame)
