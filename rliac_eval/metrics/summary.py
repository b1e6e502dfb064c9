"""Every saliency metric of the benchmark from one histogram per frame."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rliac_eval.metrics.counts import histogram_of, totals
from rliac_eval.metrics.frames import FrameCounts, frame_auc, frame_mae
from rliac_eval.metrics.pr import (
    DEFAULT_BETA2,
    FMeasure,
    PrCurve,
    f_measure_from_counts,
    pr_from_counts,
)
from rliac_eval.metrics.roc import RocCurve, roc_from_counts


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
    """Pooled ROC and PR, mean frame AUC and MAE, all from one state: a histogram per frame.

    The state is :attr:`frames_state` (:class:`~rliac_eval.metrics.frames.FrameCounts`):
    the pooled curves come from the sum of the frames' histograms, the mean
    frame AUC and the MAE from each frame's, and the frame bootstrap of
    :mod:`rliac_eval.stats` from the same counts. Memory grows by 2 KiB a
    frame of 8-bit maps, 512 KiB a frame of 16-bit maps; :meth:`merge`
    appends shards evaluated elsewhere.
    """

    def __init__(self, beta2: float = DEFAULT_BETA2) -> None:
        self.beta2 = beta2
        self.reset()

    def reset(self) -> None:
        """Forget every update."""
        self.frames_state = FrameCounts()

    @property
    def frames(self) -> int:
        """Frames added."""
        return len(self.frames_state)

    def update(
        self,
        pred: np.ndarray,
        target: np.ndarray,
        mask: np.ndarray | None = None,
        *,
        frame: str | None = None,
    ) -> None:
        """Add one frame: a map against its binary target (mask: pixels that count)."""
        self.update_counts(histogram_of(pred, target, mask), frame=frame)

    def update_counts(self, counts: np.ndarray, *, frame: str | None = None) -> None:
        """Add one frame's confusion histogram (``frame``: its name, to pair methods)."""
        self.frames_state.update_counts(counts, frame=frame)

    def merge(self, other: SaliencyMetrics) -> None:
        """Add the frames of ``other``."""
        self.frames_state.merge(other.frames_state)

    def compute(self) -> SaliencyScores:
        """All scores of the frames added so far.

        Raises:
            EvaluationError: no frame was added, or the pooled target has one class.
        """
        pooled = self.frames_state.pooled()
        stacked = self.frames_state.stacked()
        roc = roc_from_counts(pooled)
        aucs = frame_auc(stacked)
        two_class = ~np.isnan(aucs)
        maes = frame_mae(stacked)
        maes = maes[~np.isnan(maes)]
        n_pos, n_neg = totals(pooled)
        return SaliencyScores(
            auc=roc.auc,
            mean_frame_auc=float(aucs[two_class].mean()) if two_class.any() else math.nan,
            f_measure=f_measure_from_counts(pooled, self.beta2),
            mae=float(maes.mean()) if maes.size else math.nan,
            roc=roc,
            pr=pr_from_counts(pooled),
            frames=self.frames,
            frames_single_class=int(np.count_nonzero(~two_class)),
            positives=n_pos,
            negatives=n_neg,
        )


__all__ = ["SaliencyMetrics", "SaliencyScores"]
