"""Mean absolute error between a map in [0, 1] and the binary target."""

from __future__ import annotations

import math

import numpy as np

from rliac_eval.metrics.counts import histogram_of, mae_from_counts


def mae(pred: np.ndarray, target: np.ndarray, mask: np.ndarray | None = None) -> float:
    """MAE of one map: mean |pred - target| over the counted pixels.

    8-bit maps are read as v / 255, 16-bit as v / 65535; floats are quantised
    to 16 bits first (error <= 7.6e-6). NaN when no pixel counts.
    """
    return mae_from_counts(histogram_of(pred, target, mask))


class MAE:
    """Streaming mean over frames of the per-frame MAE (the usual convention).

    State: ``total`` (sum of per-frame MAE), ``frames``.
    """

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget every update."""
        self.total = 0.0
        self.frames = 0

    def update(self, pred: np.ndarray, target: np.ndarray, mask: np.ndarray | None = None) -> None:
        """Add the MAE of one frame."""
        self.update_counts(histogram_of(pred, target, mask))

    def update_counts(self, counts: np.ndarray) -> None:
        """Add the MAE of one frame's confusion histogram (frames with no pixel skipped)."""
        value = mae_from_counts(counts)
        if not math.isnan(value):
            self.total += value
            self.frames += 1

    def merge(self, other: MAE) -> None:
        """Add the state of ``other``."""
        self.total += other.total
        self.frames += other.frames

    def compute(self) -> float:
        """Mean per-frame MAE (NaN before any frame)."""
        return self.total / self.frames if self.frames else float("nan")


__all__ = ["MAE", "mae"]
