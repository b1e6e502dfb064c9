"""Precision-recall curve and F-measure (beta^2 = 0.3 by default), pooled."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_eval.metrics.counts import PooledCounts, code_values, cumulative, histogram_of, totals

#: beta^2 of the F-measure used by salient-object benchmarks (precision weighted).
DEFAULT_BETA2 = 0.3


@dataclass(frozen=True, eq=False)
class PrCurve:
    """A precision-recall curve, highest threshold first.

    Attributes:
        precision: tp / (tp + fp) per threshold.
        recall: tp / positives per threshold, increasing.
        thresholds: map value in [0, 1] of each point (``pred >= t`` is salient).
    """

    precision: np.ndarray
    recall: np.ndarray
    thresholds: np.ndarray


@dataclass(frozen=True)
class FMeasure:
    """The best F-measure over thresholds.

    Attributes:
        value: max over thresholds of (1 + b2) P R / (b2 P + R).
        threshold: map value in [0, 1] where it is reached (``pred >= t``).
        beta2: the beta^2 used.
    """

    value: float
    threshold: float
    beta2: float


def pr_from_counts(counts: np.ndarray) -> PrCurve:
    """Exact precision-recall curve of a confusion histogram.

    Raises:
        EvaluationError: when the target has no positive pixel.
    """
    n_pos, _ = totals(counts)
    if n_pos == 0:
        msg = "Expected salient ground-truth pixels for a precision-recall curve, but got none"
        raise EvaluationError(msg)
    tp, fp, codes = cumulative(counts)
    precision = tp / (tp + fp)  # every kept code holds a pixel, so tp + fp > 0
    return PrCurve(
        precision=precision, recall=tp / n_pos, thresholds=code_values(codes, counts.shape[1])
    )


def f_measure_from_counts(counts: np.ndarray, beta2: float = DEFAULT_BETA2) -> FMeasure:
    """Best F-measure of a confusion histogram and its threshold."""
    curve = pr_from_counts(counts)
    p, r = curve.precision, curve.recall
    denom = beta2 * p + r
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(denom > 0, (1.0 + beta2) * p * r / np.where(denom > 0, denom, 1.0), 0.0)
    best = int(np.argmax(f))
    return FMeasure(value=float(f[best]), threshold=float(curve.thresholds[best]), beta2=beta2)


def pr_curve(pred: np.ndarray, target: np.ndarray, mask: np.ndarray | None = None) -> PrCurve:
    """Precision-recall curve of one map against a binary target."""
    return pr_from_counts(histogram_of(pred, target, mask))


def max_f_measure(
    pred: np.ndarray,
    target: np.ndarray,
    mask: np.ndarray | None = None,
    *,
    beta2: float = DEFAULT_BETA2,
) -> FMeasure:
    """Best F-measure of one map over all thresholds."""
    return f_measure_from_counts(histogram_of(pred, target, mask), beta2)


class PrecisionRecall(PooledCounts):
    """Streaming pooled precision-recall curve and max F-measure."""

    def __init__(self, beta2: float = DEFAULT_BETA2) -> None:
        super().__init__()
        self.beta2 = beta2

    def compute(self) -> PrCurve:
        """The precision-recall curve of all pixels added so far."""
        return pr_from_counts(self._require_counts())

    def compute_f_measure(self) -> FMeasure:
        """The best F-measure of all pixels added so far."""
        return f_measure_from_counts(self._require_counts(), self.beta2)


__all__ = [
    "DEFAULT_BETA2",
    "FMeasure",
    "PrCurve",
    "PrecisionRecall",
    "f_measure_from_counts",
    "max_f_measure",
    "pr_curve",
    "pr_from_counts",
]
