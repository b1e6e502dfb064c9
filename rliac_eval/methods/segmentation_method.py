"""The depth segmentation itself as a saliency method (PAPER.md section 10).

The paper scores the segmentation mask as a binary map: salient (255) stays
salient, and undetermined (125) and unavailable (75) count as not salient,
like the planes and walls (0).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rliac_data import schema
from rliac_data.camera import Camera
from rliac_data.errors import EvaluationError
from rliac_data.frame import Frame
from rliac_eval.methods.registry import METHODS, SaliencyMethod


def mask_to_saliency(mask: np.ndarray) -> np.ndarray:
    """uint8 map: 255 where the segmentation says salient, 0 everywhere else."""
    return np.where(np.asarray(mask) == schema.SALIENT, 255, 0).astype(np.uint8)


@METHODS.register("segmentation")
class DepthSegmentation(SaliencyMethod):
    """Depth segmentation with unknown / unavailable counted as not salient.

    Args:
        camera: intrinsics of the depth image (px); set from the dataset by
            :meth:`for_dataset`.
        profile: segmentation profile (``floor`` or ``tabletop``); None takes
            the dataset's ``segmentation_profile``, else ``floor``.
        use_stored: use the frame's ``/segmentation/mask`` layer when present
            instead of segmenting again.

    A segmenter tracks the major plane across the frames it sees, so maps may
    depend on the order of frames; each worker process has its own.
    """

    fields = ("depth_mm", "segmentation")

    def __init__(
        self, camera: Camera | None = None, profile: str | None = None, use_stored: bool = True
    ) -> None:
        self.camera = camera
        self.profile = profile
        self.use_stored = use_stored

    @classmethod
    def for_dataset(cls, dataset: Any, **params: Any) -> SaliencyMethod:
        """An instance with the dataset's camera and segmentation profile.

        Raises:
            EvaluationError: the dataset's depth is not metric and not every
                frame has a stored segmentation to use instead.
        """
        stored = schema.SEG_MASK.name if params.get("use_stored", True) else None
        dataset.need_metric_depth(
            "the segmentation method", unless_topic=stored, error=EvaluationError
        )
        params.setdefault("camera", dataset.camera)
        if params.get("profile") is None:
            from rliac_data.segmentation.dataset import choose_profile

            params["profile"] = choose_profile(None, dataset.info.segmentation_profile)
        return cls.create(**params)

    def get_params(self) -> dict[str, Any]:
        """Parameters for provenance (the camera as its size)."""
        cam = self.camera
        return {
            "camera": None if cam is None else f"{cam.width}x{cam.height}",
            "profile": self.profile or "floor",
            "use_stored": self.use_stored,
        }

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state.pop("_segmenter", None)  # rebuilt in each process
        return state

    def predict(self, frame: Frame) -> np.ndarray:
        """uint8 0/255 map of ``frame`` from its stored or recomputed segmentation."""
        if self.use_stored and frame.segmentation is not None:
            return mask_to_saliency(frame.segmentation)
        if frame.depth_mm is None:
            msg = f"frame {frame.name}: no depth image to segment"
            raise EvaluationError(msg)
        return mask_to_saliency(self._segment(frame.depth_mm))

    def _segment(self, depth_mm: np.ndarray) -> np.ndarray:
        segmenter = self.__dict__.get("_segmenter")
        if segmenter is None:
            from rliac_data.segmentation import SegmentationParams, Segmenter

            camera = self.camera or Camera.kinect(depth_mm.shape[1], depth_mm.shape[0])
            segmenter = Segmenter(camera, SegmentationParams.profile(self.profile or "floor"))
            self.__dict__["_segmenter"] = segmenter
        return np.asarray(segmenter(depth_mm).mask)


__all__ = ["DepthSegmentation", "mask_to_saliency"]
