"""Pixelwise ROC: pooled over frames (the paper's curve) and mean per frame."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_eval.metrics.counts import (
    PooledCounts,
    auc_from_counts,
    code_values,
    cumulative,
    histogram_of,
    totals,
)


@dataclass(frozen=True, eq=False)
class RocCurve:
    """A ROC curve from (0, 0) to (1, 1).

    Attributes:
        fpr: false positive rate per point, increasing.
        tpr: true positive rate per point, increasing.
        thresholds: map value in [0, 1] of each point (``pred >= t`` is
            salient); the first point, (0, 0), has threshold +inf.
        auc: area under the curve (trapezoid rule).
    """

    fpr: np.ndarray
    tpr: np.ndarray
    thresholds: np.ndarray
    auc: float


def roc_from_counts(counts: np.ndarray) -> RocCurve:
    """Exact ROC curve of a confusion histogram, one point per map value seen.

    Raises:
        EvaluationError: when the target has no positive or no negative pixel.
    """
    n_pos, n_neg = totals(counts)
    if n_pos == 0 or n_neg == 0:
        msg = (
            "Expected both salient and not-salient ground-truth pixels for a ROC curve, "
            f"but got {n_pos} salient and {n_neg} not salient"
        )
        raise EvaluationError(msg)
    tp, fp, codes = cumulative(counts)
    tpr = np.concatenate([[0.0], tp / n_pos])
    fpr = np.concatenate([[0.0], fp / n_neg])
    thresholds = np.concatenate([[np.inf], code_values(codes, counts.shape[1])])
    return RocCurve(fpr=fpr, tpr=tpr, thresholds=thresholds, auc=float(np.trapezoid(tpr, fpr)))


def roc_curve(pred: np.ndarray, target: np.ndarray, mask: np.ndarray | None = None) -> RocCurve:
    """ROC curve of one map (or stacked maps) against a binary target.

    Args:
        pred: uint8, uint16 or float map in [0, 1] (see ``to_codes``).
        target: bool or 0/1, same shape (1 = salient).
        mask: optional bool, True where the pixel counts.
    """
    return roc_from_counts(histogram_of(pred, target, mask))


def roc_auc(pred: np.ndarray, target: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Area under the ROC curve of one map; see :func:`roc_curve`."""
    return roc_curve(pred, target, mask).auc


class ROC(PooledCounts):
    """Streaming pooled ROC: every pixel of every frame in one curve.

    Example:
        >>> roc = ROC()
        >>> for pred, gt in pairs: roc.update(pred, gt)
        >>> roc.compute().auc
    """

    def compute(self) -> RocCurve:
        """The ROC curve of all pixels added so far."""
        return roc_from_counts(self._require_counts())


class FrameAUC:
    """Streaming mean of the per-frame AUC.

    Frames whose target has a single class have no AUC; they are counted in
    ``skipped`` and left out of the mean. State: ``total``, ``frames``,
    ``skipped``.
    """

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget every update."""
        self.total = 0.0
        self.frames = 0
        self.skipped = 0

    def update(self, pred: np.ndarray, target: np.ndarray, mask: np.ndarray | None = None) -> None:
        """Add the AUC of one frame."""
        self.update_counts(histogram_of(pred, target, mask))

    def update_counts(self, counts: np.ndarray) -> None:
        """Add the AUC of one frame's confusion histogram."""
        auc = auc_from_counts(counts)
        if math.isnan(auc):
            self.skipped += 1
        else:
            self.total += auc
            self.frames += 1

    def merge(self, other: FrameAUC) -> None:
        """Add the state of ``other``."""
        self.total += other.total
        self.frames += other.frames
        self.skipped += other.skipped

    def compute(self) -> float:
        """Mean AUC over the frames with both classes (NaN when none)."""
        return self.total / self.frames if self.frames else float("nan")


__all__ = ["ROC", "FrameAUC", "RocCurve", "roc_auc", "roc_curve", "roc_from_counts"]
