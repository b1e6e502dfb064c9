"""OpenCV's static saliency (contrib ``saliency`` module) as registered methods."""

from __future__ import annotations

from typing import Any

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_data.frame import Frame
from rliac_data.opencv import contrib
from rliac_eval.methods.registry import METHODS, SaliencyMethod, as_unit_float


def _compute(factory_name: str, rgb: np.ndarray) -> np.ndarray:
    import cv2

    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        msg = f"Expected an HxWx3 uint8 RGB image, but got {rgb.shape} {rgb.dtype}"
        raise EvaluationError(msg)
    factory: Any = getattr(contrib("saliency", error=EvaluationError), factory_name)
    ok, smap = factory().computeSaliency(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        msg = f"OpenCV {factory_name} failed on an image of {rgb.shape[1]}x{rgb.shape[0]}"
        raise EvaluationError(msg)
    smap = np.asarray(smap, dtype=np.float32)
    if smap.shape != rgb.shape[:2]:
        smap = cv2.resize(smap, (rgb.shape[1], rgb.shape[0]), interpolation=cv2.INTER_LINEAR)
    return as_unit_float(smap)


@METHODS.register("spectral")
class SpectralResidual(SaliencyMethod):
    """Spectral residual saliency (Hou & Zhang 2007), OpenCV's implementation.

    The map (computed by OpenCV at 64x64 and resized) is min-max normalised
    to float32 [0, 1] per frame.
    """

    fields = ("rgb",)

    def predict(self, frame: Frame) -> np.ndarray:
        """Saliency of ``frame.rgb`` as HxW float32 in [0, 1]."""
        return _compute("StaticSaliencySpectralResidual_create", frame.need("rgb"))


@METHODS.register("finegrained")
class FineGrained(SaliencyMethod):
    """Fine-grained static saliency (Montabone & Soto 2010), OpenCV's implementation.

    Min-max normalised to float32 [0, 1] per frame.
    """

    fields = ("rgb",)

    def predict(self, frame: Frame) -> np.ndarray:
        """Saliency of ``frame.rgb`` as HxW float32 in [0, 1]."""
        return _compute("StaticSaliencyFineGrained_create", frame.need("rgb"))


__all__ = ["FineGrained", "SpectralResidual"]
