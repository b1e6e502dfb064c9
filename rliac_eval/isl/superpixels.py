"""Full-resolution saliency from a low-resolution map by SEEDS superpixels (PAPER.md section 4).

Every superpixel takes one value: with ``rule="centroid"`` (paper) the value
of the map cell nearest to the superpixel's centroid; with ``rule="mean"``
(reference code) the mean of the map over the superpixel's pixels, i.e. the
mean of the cells it overlaps weighted by the overlap area. Map cell (i, j)
covers image pixels ``[i*stride, (i+1)*stride) x [j*stride, (j+1)*stride)``
and its centre is at ``(i*stride + (stride-1)/2, j*stride + (stride-1)/2)`` px;
pixels beyond the last cell (image size not a multiple of the stride) belong
to the last cell.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_data.opencv import seeds_labels

Rule = Literal["centroid", "mean"]

#: Superpixels the paper uses for a 640x480 image; other sizes scale with the area.
PAPER_SUPERPIXELS = 350
PAPER_AREA_PX = 640 * 480


def superpixel_count(width: int, height: int, n_at_640x480: int = PAPER_SUPERPIXELS) -> int:
    """Number of superpixels for an image of ``width`` x ``height`` px (at least 1)."""
    return max(1, round(n_at_640x480 * width * height / PAPER_AREA_PX))


def centroid_cells(labels: np.ndarray, stride: int, map_shape: tuple[int, int]) -> np.ndarray:
    """Map cell nearest to each superpixel's centroid.

    Args:
        labels: HxW int superpixel labels 0..n-1 (some may be unused).
        stride: image px per map cell.
        map_shape: (H', W') of the low-resolution map.

    Returns:
        n x 2 int64 (row, col) cell indices; rows of unused labels are 0.
    """
    h, w = labels.shape
    n = int(labels.max()) + 1
    flat = labels.ravel()
    area = np.bincount(flat, minlength=n).astype(np.float64)
    ys, xs = np.divmod(np.arange(flat.size), w)
    with np.errstate(invalid="ignore", divide="ignore"):
        cy = np.bincount(flat, weights=ys, minlength=n) / area
        cx = np.bincount(flat, weights=xs, minlength=n) / area
    cy, cx = np.nan_to_num(cy), np.nan_to_num(cx)
    half = (stride - 1) / 2.0
    rows = np.clip(np.rint((cy - half) / stride), 0, map_shape[0] - 1).astype(np.int64)
    cols = np.clip(np.rint((cx - half) / stride), 0, map_shape[1] - 1).astype(np.int64)
    del h
    return np.stack([rows, cols], axis=1)


def pixel_cells(
    shape: tuple[int, int], stride: int, map_shape: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray]:
    """Map cell (row index H, col index W) of every image pixel of an image ``shape`` (H, W)."""
    r = np.minimum(np.arange(shape[0]) // stride, map_shape[0] - 1)
    c = np.minimum(np.arange(shape[1]) // stride, map_shape[1] - 1)
    return r, c


def superpixel_values(
    lowres: np.ndarray, labels: np.ndarray, stride: int, rule: Rule = "centroid"
) -> np.ndarray:
    """One value per superpixel label from a low-resolution map ``lowres`` (H' x W')."""
    if rule == "centroid":
        cells = centroid_cells(labels, stride, lowres.shape[:2])
        return lowres[cells[:, 0], cells[:, 1]].astype(np.float32)
    if rule == "mean":
        r, c = pixel_cells(labels.shape, stride, lowres.shape[:2])
        full = lowres[r[:, None], c[None, :]].astype(np.float64)
        n = int(labels.max()) + 1
        area = np.bincount(labels.ravel(), minlength=n)
        total = np.bincount(labels.ravel(), weights=full.ravel(), minlength=n)
        return (total / np.maximum(area, 1)).astype(np.float32)
    msg = f"Expected rule 'centroid' or 'mean', but got {rule!r}"
    raise EvaluationError(msg)


def upsample(
    lowres: np.ndarray, labels: np.ndarray, stride: int, rule: Rule = "centroid"
) -> np.ndarray:
    """HxW float32 map: each superpixel of ``labels`` painted with its value from ``lowres``."""
    return superpixel_values(lowres, labels, stride, rule)[labels]


class Superpixels:
    """SEEDS superpixels (OpenCV ximgproc) and the upsampling rule.

    Args:
        n_superpixels: superpixels for a 640x480 image; scaled with the area.
        rule: "centroid" (paper) or "mean" (reference code).
        num_levels: SEEDS block levels.
        prior: SEEDS shape smoothing prior (0..5).
        histogram_bins: SEEDS colour histogram bins.
        iterations: SEEDS iterations.
    """

    def __init__(
        self,
        n_superpixels: int = PAPER_SUPERPIXELS,
        rule: Rule = "centroid",
        num_levels: int = 4,
        prior: int = 2,
        histogram_bins: int = 5,
        iterations: int = 4,
    ) -> None:
        self.n_superpixels = n_superpixels
        self.rule = rule
        self.num_levels = num_levels
        self.prior = prior
        self.histogram_bins = histogram_bins
        self.iterations = iterations

    def get_params(self) -> dict[str, Any]:
        """Hyperparameters by name."""
        return {
            "n_superpixels": self.n_superpixels,
            "rule": self.rule,
            "num_levels": self.num_levels,
            "prior": self.prior,
            "histogram_bins": self.histogram_bins,
            "iterations": self.iterations,
        }

    def segment(self, rgb: np.ndarray) -> np.ndarray:
        """HxW int32 SEEDS labels of an HxWx3 uint8 RGB image (computed in Lab)."""
        h, w = rgb.shape[:2]
        return seeds_labels(
            rgb,
            superpixel_count(w, h, self.n_superpixels),
            levels=self.num_levels,
            prior=self.prior,
            histogram_bins=self.histogram_bins,
            iterations=self.iterations,
        )

    def upsample(self, lowres: np.ndarray, labels: np.ndarray, stride: int) -> np.ndarray:
        """HxW float32 map from ``lowres`` by this object's rule."""
        return upsample(lowres, labels, stride, self.rule)


__all__ = [
    "PAPER_AREA_PX",
    "PAPER_SUPERPIXELS",
    "Superpixels",
    "centroid_cells",
    "pixel_cells",
    "superpixel_count",
    "superpixel_values",
    "upsample",
]
