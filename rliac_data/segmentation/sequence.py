"""Segmentation of frames from several sequences: one plane tracker per sequence.

Every consumer of the depth segmentation (the ``segment`` command, ISL,
the exploration benchmark, the reference-folder writer) segments frames of
several sequences, in stamp order or in the random order of an exploration.
:class:`SequenceSegmenter` keeps the tracked major plane of each sequence
apart, so the result of a frame depends only on the frames of its own
sequence seen before it. A frame's sequence is the part of its name before
the last ``/`` (``desk_1/desk_1_17`` -> ``desk_1``).
"""

from __future__ import annotations

from rliac_data.camera import Camera
from rliac_data.frame import Frame
from rliac_data.segmentation.params import SegmentationParams
from rliac_data.segmentation.plane import Plane
from rliac_data.segmentation.segmenter import SegmentationResult, Segmenter, up_from_pose


def sequence_of(name: str) -> str:
    """The sequence of frame ``name``: the part before its last ``/`` ('' if none)."""
    return name.rpartition("/")[0]


class SequenceSegmenter:
    """Segments frames in any order, tracking the major plane along each sequence.

    Args:
        camera: intrinsics of the registered depth images (px).
        params: parameters; default the ``floor`` profile.

    The camera pose of a frame, when it has one, gives the map's up axis that
    guides the first plane detection of a sequence (:func:`up_from_pose`).
    """

    def __init__(self, camera: Camera, params: SegmentationParams | None = None) -> None:
        self.segmenter = Segmenter(camera, params)
        self._planes: dict[str, Plane | None] = {}

    @property
    def camera(self) -> Camera:
        """Intrinsics the segmenter was built for."""
        return self.segmenter.camera

    @property
    def params(self) -> SegmentationParams:
        """The parameters in use."""
        return self.segmenter.params

    def __call__(self, frame: Frame) -> SegmentationResult:
        """Segment ``frame``, continuing the plane tracking of its sequence.

        Raises:
            DatasetError: the frame has no depth.
            SegmentationError: the depth does not fit the camera.
        """
        depth_mm = frame.need("depth_mm")
        sequence = sequence_of(frame.name)
        self.segmenter.resume(self._planes.get(sequence))
        pose = frame.pose_map_camera
        up = None if pose is None else up_from_pose(pose)
        result = self.segmenter(depth_mm, up_camera=up)
        self._planes[sequence] = self.segmenter.plane_
        return result

    def reset(self) -> None:
        """Forget every sequence's plane."""
        self._planes.clear()
        self.segmenter.reset()


__all__ = ["SequenceSegmenter", "sequence_of"]
