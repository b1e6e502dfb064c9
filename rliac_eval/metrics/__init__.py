"""Saliency, proposal and exploration metrics: streaming objects and one-shot functions.

Streaming objects follow torchmetrics: ``update(pred, target, mask)``,
``compute()``, ``reset()``, plus ``merge(other)`` for shards. Maps are scored
exactly through 256-bin (8-bit) or 65536-bin (16-bit, and quantised float)
confusion histograms; :class:`SaliencyMetrics` keeps one per frame
(:class:`FrameCounts`), the one state behind its curves, its per-frame means
and the frame bootstrap of :mod:`rliac_eval.stats`.
"""

from __future__ import annotations

from rliac_eval.metrics.detection import (
    ProposalMetrics,
    ProposalScores,
    box_iou,
    detection_rate,
)
from rliac_eval.metrics.f1 import f1_error
from rliac_eval.metrics.frames import FrameCounts
from rliac_eval.metrics.mae import MAE, mae
from rliac_eval.metrics.pr import (
    FMeasure,
    PrCurve,
    PrecisionRecall,
    max_f_measure,
    pr_curve,
)
from rliac_eval.metrics.roc import ROC, FrameAUC, RocCurve, roc_auc, roc_curve
from rliac_eval.metrics.summary import SaliencyMetrics, SaliencyScores

__all__ = [
    "MAE",
    "ROC",
    "FMeasure",
    "FrameAUC",
    "FrameCounts",
    "PrCurve",
    "PrecisionRecall",
    "ProposalMetrics",
    "ProposalScores",
    "RocCurve",
    "SaliencyMetrics",
    "SaliencyScores",
    "box_iou",
    "detection_rate",
    "f1_error",
    "mae",
    "max_f_measure",
    "pr_curve",
    "roc_auc",
    "roc_curve",
]
