"""Boolean Map Saliency (Zhang & Sclaroff, ICCV 2013), salient-object setting.

Written from the paper: the image in CIE Lab is thresholded channel by
channel every ``step`` grey levels; each Boolean map and its complement is
cleaned by a morphological opening; the *surrounded* regions (connected
components, 8-connectivity, that do not touch the image border) form an
attention map, which is dilated, normalised and averaged over all maps.

Parameters are those of the authors' salient-object setting, the one the
RL-IAC reference code uses: step 8, opening 13 (iterations of a 3x3
structuring element), one 3x3 dilation, min-max normalisation of each
attention map, no blur. Deviations: the reference code applies a closing
(dilate then erode) where the paper says opening (``variant="reference"``
reproduces it) and jitters its border flood fills at random; ours is
deterministic.
"""

from __future__ import annotations

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_data.frame import Frame
from rliac_eval.methods.registry import METHODS, SaliencyMethod

_KERNEL = np.ones((3, 3), dtype=np.uint8)


def _surrounded(boolean_map: np.ndarray) -> np.ndarray:
    """uint8 0/1: True pixels whose 8-connected component avoids the image border."""
    import cv2

    n, found = cv2.connectedComponents(boolean_map, connectivity=8)
    labels = np.asarray(found, dtype=np.int32)  # component index per pixel, 0 = background
    if n <= 1:
        return np.zeros_like(boolean_map)
    touching = np.zeros(n, dtype=bool)
    for edge in (labels[0], labels[-1], labels[:, 0], labels[:, -1]):
        touching[edge] = True
    touching[0] = True  # background of the Boolean map
    return (~touching[labels]).astype(np.uint8)


@METHODS.register("bms")
class BMS(SaliencyMethod):
    """Boolean Map Saliency on the RGB image.

    Args:
        step: threshold step (grey levels of the 8-bit Lab channels).
        opening: iterations of the 3x3 opening applied to each Boolean map (0 = none).
        dilation: iterations of the 3x3 dilation of each attention map (0 = none).
        max_side: resize so that the longer side is at most this (px) before
            computing, then back; None keeps the frame size.
        variant: ``paper`` (opening) or ``reference`` (closing, as the C++ code).
    """

    fields = ("rgb",)

    def __init__(
        self,
        step: int = 8,
        opening: int = 13,
        dilation: int = 1,
        max_side: int | None = None,
        variant: str = "paper",
    ) -> None:
        self.step = step
        self.opening = opening
        self.dilation = dilation
        self.max_side = max_side
        self.variant = variant

    def predict(self, frame: Frame) -> np.ndarray:
        """Saliency of ``frame.rgb`` as HxW float32 in [0, 1]."""
        return self.predict_rgb(frame.need("rgb"))

    def predict_rgb(self, rgb: np.ndarray) -> np.ndarray:
        """Saliency of an HxWx3 uint8 RGB image as HxW float32 in [0, 1]."""
        import cv2

        if self.variant not in ("paper", "reference"):
            msg = f"Expected BMS variant 'paper' or 'reference', but got {self.variant!r}"
            raise EvaluationError(msg)
        if self.step < 1:
            msg = f"Expected a BMS step >= 1, but got {self.step}"
            raise EvaluationError(msg)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            msg = f"Expected an HxWx3 uint8 RGB image, but got {rgb.shape} {rgb.dtype}"
            raise EvaluationError(msg)
        h, w = rgb.shape[:2]
        image = rgb
        if self.max_side is not None and max(h, w) > self.max_side:
            scale = self.max_side / max(h, w)
            size = (max(1, round(w * scale)), max(1, round(h * scale)))
            image = cv2.resize(rgb, size, interpolation=cv2.INTER_AREA)
        lab = cv2.cvtColor(image, cv2.COLOR_RGB2Lab)
        morph = cv2.MORPH_OPEN if self.variant == "paper" else cv2.MORPH_CLOSE
        total = np.zeros(lab.shape[:2], dtype=np.float64)
        for c in range(3):
            channel = lab[:, :, c]
            lo, hi = int(channel.min()), int(channel.max())
            for thresh in range(lo, hi, self.step):
                above = (channel > thresh).astype(np.uint8)
                below = (channel <= thresh).astype(np.uint8)
                for raw in (above, below):
                    boolean_map: np.ndarray = raw
                    if self.opening > 0:
                        boolean_map = cv2.morphologyEx(raw, morph, _KERNEL, iterations=self.opening)
                    attention = _surrounded(boolean_map)
                    if self.dilation > 0:
                        attention = cv2.dilate(attention, _KERNEL, iterations=self.dilation)
                    # min-max normalisation of a 0/1 map leaves it unchanged (or empty).
                    total += attention
        peak = total.max()
        out = (total / peak).astype(np.float32) if peak > 0 else np.zeros_like(total, np.float32)
        if out.shape != (h, w):
            out = np.clip(cv2.resize(out, (w, h), interpolation=cv2.INTER_LINEAR), 0.0, 1.0)
        return out


__all__ = ["BMS"]
