"""What ``rliac-eval saliency`` writes: results JSON per method, the ROC points as CSV, one ROC plot."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rliac_eval.plotting import line_figure
from rliac_eval.results import results_filename
from rliac_eval.saliency.job import MethodEvaluation


def write_roc_csv(evaluations: Sequence[MethodEvaluation], path: Path) -> Path:
    """Long-format CSV: method, fpr, tpr, threshold (one row per curve point)."""
    import pandas as pd

    frames = []
    for ev in evaluations:
        roc = ev.results.curves["roc"]
        frames.append(
            pd.DataFrame(
                {
                    "method": ev.source.name,
                    "fpr": roc["fpr"],
                    "tpr": roc["tpr"],
                    "threshold": roc["thresholds"],
                }
            )
        )
    pd.concat(frames, ignore_index=True).to_csv(path, index=False)
    return path


def plot_roc(evaluations: Sequence[MethodEvaluation], path: Path, *, title: str = "") -> Path:
    """All ROC curves on one plot with the AUC in the legend (PNG, matplotlib Agg)."""
    ranked = sorted(evaluations, key=lambda e: -np.nan_to_num(e.scores.auc, nan=-1.0))
    lines = [
        (ev.scores.roc.fpr, ev.scores.roc.tpr, f"{ev.source.name} ({ev.scores.auc:.3f})")
        for ev in ranked
    ]
    return line_figure(
        path,
        lines,
        xlabel="False positive rate",
        ylabel="True positive rate",
        legend_title="method (AUC)",
        title=title,
        chance=True,
    )


def write_outputs(evaluations: Sequence[MethodEvaluation], out_dir: Path) -> list[Path]:
    """Results JSON per method, ``roc.csv`` and ``roc.png`` in ``out_dir`` (created)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written = [ev.results.save(out_dir / results_filename(ev.results)) for ev in evaluations]
    written.append(write_roc_csv(evaluations, out_dir / "roc.csv"))
    title = evaluations[0].results.dataset if evaluations else ""
    written.append(plot_roc(evaluations, out_dir / "roc.png", title=title))
    return written


def summary_table(evaluations: Sequence[MethodEvaluation]) -> Any:
    """pandas DataFrame of the headline scores, best pooled AUC first."""
    import pandas as pd

    rows = [
        {
            "method": ev.source.name,
            "AUC": ev.scores.auc,
            "mean frame AUC": ev.scores.mean_frame_auc,
            "max F": ev.scores.f_measure.value,
            "F threshold": ev.scores.f_measure.threshold,
            "MAE": ev.scores.mae,
            "frames": ev.frames_used,
            "missing": ev.frames_missing,
        }
        for ev in evaluations
    ]
    table = pd.DataFrame(rows)
    return table.sort_values("AUC", ascending=False, ignore_index=True)


__all__ = ["plot_roc", "summary_table", "write_outputs", "write_roc_csv"]
