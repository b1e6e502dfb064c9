"""Hand-crafted Make3D-like features: texture energies and colour context.

For an RGB image the extractor computes, on the image reduced by ``stride``
(area averaging) and converted to YCrCb scaled to [0, 1]:

1. **Filter energies** (Make3D, Saxena et al.): 17 filters - the local
   average (Laws L3L3) of Y, Cr and Cb; the 8 other 3x3 Laws masks
   (outer products of L3 = [1, 2, 1], E3 = [-1, 0, 1], S3 = [-1, 2, -1]) on Y;
   6 oriented edge filters on Y (first derivative of a Gaussian, sigma 1 cell,
   at 0, 30, ..., 150 degrees; Make3D uses Nevatia-Babu masks). Each
   absolute response is averaged over square windows of 1, 3 and 9 cells
   (three scales): 51 values.
2. **Colour context** (the reference code's 39-dim extractor): Y, Cr and Cb
   averaged over 3x3 cells, read at the left, right, up and down neighbours
   at distances of 50, 100 and 200 px of a 640-px-wide image (scaled with the
   width; edges replicated): 36 values.

Total 87 features per cell, float32; the map stride is ``stride`` px.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rliac_eval.isl.features.base import FEATURES, FeatureExtractor, FeatureMap, check_rgb

_L3 = np.array([1.0, 2.0, 1.0], dtype=np.float32) / 4.0
_E3 = np.array([-1.0, 0.0, 1.0], dtype=np.float32) / 2.0
_S3 = np.array([-1.0, 2.0, -1.0], dtype=np.float32) / 4.0
_ORIENTATIONS_DEG = (0.0, 30.0, 60.0, 90.0, 120.0, 150.0)
_WINDOWS = (1, 3, 9)
_CONTEXT_PX_AT_640 = (50.0, 100.0, 200.0)


def _laws_masks() -> list[np.ndarray]:
    bases = (_L3, _E3, _S3)
    return [np.outer(a, b) for a in bases for b in bases][1:]  # L3L3 is done on colour


def _edge_masks(sigma: float = 1.0) -> list[np.ndarray]:
    r = int(np.ceil(3 * sigma))
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1].astype(np.float32)
    g = np.exp(-(xx**2 + yy**2) / (2 * sigma**2))
    gx, gy = -xx * g, -yy * g
    norm = np.abs(gx).sum()
    out = []
    for deg in _ORIENTATIONS_DEG:
        t = np.deg2rad(deg)
        out.append(((np.cos(t) * gx + np.sin(t) * gy) / norm).astype(np.float32))
    return out


@FEATURES.register("make3d")
class Make3DFeatures(FeatureExtractor):
    """Make3D-like texture and colour-context features (87 per cell).

    Args:
        stride: image pixels per feature cell (px); 4 gives 160x120 cells
            for a 640x480 image.
    """

    N_FEATURES = 87

    def __init__(self, stride: int = 4) -> None:
        self.stride = stride
        self._laws = _laws_masks()
        self._edges = _edge_masks()

    def get_params(self) -> dict[str, Any]:
        """Hyperparameters by name."""
        return {"stride": self.stride}

    def extract(self, rgb: np.ndarray) -> FeatureMap:
        """87 features per ``stride`` x ``stride`` cell of an HxWx3 uint8 RGB image."""
        import cv2

        check_rgb(rgb)
        s = int(self.stride)
        h, w = rgb.shape[:2]
        hc, wc = max(1, h // s), max(1, w // s)
        small = cv2.resize(rgb, (wc, hc), interpolation=cv2.INTER_AREA) if s > 1 else rgb
        ycc = cv2.cvtColor(small, cv2.COLOR_RGB2YCrCb).astype(np.float32) / np.float32(255.0)
        y = ycc[:, :, 0]
        border = cv2.BORDER_REFLECT101
        responses = [
            cv2.sepFilter2D(ycc[:, :, c], -1, _L3, _L3, borderType=border) for c in range(3)
        ]
        responses += [cv2.filter2D(y, -1, k, borderType=border) for k in self._laws]
        responses += [cv2.filter2D(y, -1, k, borderType=border) for k in self._edges]
        out = np.empty((hc, wc, self.N_FEATURES), dtype=np.float32)
        i = 0
        for r in responses:
            energy = np.abs(r)
            for win in _WINDOWS:
                out[:, :, i] = (
                    energy if win == 1 else cv2.blur(energy, (win, win), borderType=border)
                )
                i += 1
        colour = cv2.blur(ycc, (3, 3), borderType=border)
        for d_px in _CONTEXT_PX_AT_640:
            d = max(1, round(d_px * w / 640.0 / s))
            padded = cv2.copyMakeBorder(colour, d, d, d, d, cv2.BORDER_REPLICATE)
            for dy, dx in ((0, -d), (0, d), (-d, 0), (d, 0)):  # left, right, up, down
                out[:, :, i : i + 3] = padded[d + dy : d + dy + hc, d + dx : d + dx + wc]
                i += 3
        return FeatureMap(values=out, stride=s)


__all__ = ["Make3DFeatures"]
