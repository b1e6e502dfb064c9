"""Saliency maps against pixelwise ground truth (PAPER.md section 4): the job, what it writes, predict.

:func:`evaluate_saliency` scores the maps of several methods (PNG folders,
``/saliency/<name>`` layer topics, registered methods run on the fly) as a
pooled ROC, PR and F-measure (:mod:`rliac_eval.saliency.job`);
:func:`write_outputs` writes results JSON, ``roc.csv`` and ``roc.png``
(:mod:`rliac_eval.saliency.outputs`); :func:`predict_maps` writes a
registered method's maps as PNG files (:mod:`rliac_eval.saliency.predict`).
All three run on the shard skeleton of :mod:`rliac_eval.shards`. See
docs/evaluation.md.
"""

from __future__ import annotations

from rliac_eval.saliency.job import (
    MethodEvaluation,
    SaliencyWarning,
    evaluate_saliency,
    gt_labels,
    is_constant,
    load_annotations,
    saliency_results,
    thin_curve,
)
from rliac_eval.saliency.outputs import plot_roc, summary_table, write_outputs, write_roc_csv
from rliac_eval.saliency.predict import predict_maps

__all__ = [
    "MethodEvaluation",
    "SaliencyWarning",
    "evaluate_saliency",
    "gt_labels",
    "is_constant",
    "load_annotations",
    "plot_roc",
    "predict_maps",
    "saliency_results",
    "summary_table",
    "thin_curve",
    "write_outputs",
    "write_roc_csv",
]
