"""Every saliency metric of the benchmark from one histogram per frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rliac_eval.metrics.counts import PooledCounts, histogram_of, totals
from rliac_eval.metrics.mae import MAE
from rliac_eval.metrics.pr import (
    DEFAULT_BETA2,
    FMeasure,
    PrCurve,
    f_measure_from_counts,
    pr_from_counts,
)
from rliac_eval.metrics.roc import FrameAUC, RocCurve, roc_from_counts


@dataclass(frozen=True, eq=False)
class SaliencyScores:
    """What :class:`SaliencyMetrics` computes.

    Attributes:
        auc: AUC of the pooled ROC (all pixels of all frames).
        mean_frame_auc: mean of the per-frame AUC (frames with one class left out).
        f_measure: best pooled F-measure and its threshold.
        mae: mean over frames of the per-frame mean absolute error.
        roc: pooled ROC curve.
        pr: pooled precision-recall curve.
        frames: frames added.
        frames_single_class: frames left out of ``mean_frame_auc``.
        positives, negatives: pixels counted (ignore pixels excluded).
    """

    auc: float
    mean_frame_auc: float
    f_measure: FMeasure
    mae: float
    roc: RocCurve
    pr: PrCurve
    frames: int
    frames_single_class: int
    positives: int
    negatives: int


class SaliencyMetrics:
    """Pooled ROC and PR, mean frame AUC and MAE, sharing one histogram per frame.

    The pooled state is one (2, n_bins) histogram (``pooled``, at most 65536
    bins), whatever the number of frames: the ROC, the PR curve and the
    F-measure are all computed from it; :meth:`merge` combines shards
    evaluated elsewhere.
    """

    def __init__(self, beta2: float = DEFAULT_BETA2) -> None:
        self.beta2 = beta2
        self.reset()

    def reset(self) -> None:
        """Forget every update."""
        self.pooled = PooledCounts()
        self.frame_auc = FrameAUC()
        self.mae = MAE()
        self.frames = 0

    def update(self, pred: np.ndarray, target: np.ndarray, mask: np.ndarray | None = None) -> None:
        """Add one frame: a map against its binary target (mask: pixels that count)."""
        self.update_counts(histogram_of(pred, target, mask))

    def update_counts(self, counts: np.ndarray) -> None:
        """Add one frame's confusion histogram."""
        self.pooled.update_counts(counts)
        self.frame_auc.update_counts(counts)
        self.mae.update_counts(counts)
        self.frames += 1

    def merge(self, other: SaliencyMetrics) -> None:
        """Add the state of ``other``."""
        self.pooled.merge(other.pooled)
        self.frame_auc.merge(other.frame_auc)
        self.mae.merge(other.mae)
        self.frames += other.frames

    def compute(self) -> SaliencyScores:
        """All scores of the frames added so far."""
        counts = self.pooled._require_counts()
        roc = roc_from_counts(counts)
        n_pos, n_neg = totals(counts)
        return SaliencyScores(
            auc=roc.auc,
            mean_frame_auc=self.frame_auc.compute(),
            f_measure=f_measure_from_counts(counts, self.beta2),
            mae=self.mae.compute(),
            roc=roc,
            pr=pr_from_counts(counts),
            frames=self.frames,
            frames_single_class=self.frame_auc.skipped,
            positives=n_pos,
            negatives=n_neg,
        )


__all__ = ["SaliencyMetrics", "SaliencyScores"]
