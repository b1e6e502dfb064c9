"""The report's figures, drawn with matplotlib (Agg) and returned as inline SVG text.

Each function takes leaderboard entries (one method on one dataset over its
seeds) and draws what the results JSON holds: ROC and PR curves (saliency),
detection rate against the number of proposals (boxes), error against
simulated time with a band (the 95 % t interval of the mean over runs) and the share of time per area
(exploration). Several seeds of a method are averaged on a common grid:
ROC vertically (mean TPR at each FPR, Fawcett 2006), PR as mean precision
at each recall, detection rates at each N; the band is the 95 % Student's t
interval of the mean over seeds (:data:`BAND`).
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from rliac_eval.leaderboard import Entry
from rliac_eval.leaderboard.stats import pool
from rliac_eval.plotting import pyplot
from rliac_eval.stats.seeds import t_half_width

#: Grid of the averaged curves (FPR, recall), in [0, 1].
GRID = np.linspace(0.0, 1.0, 201)
#: What the band around a line over seeds is (named on every figure that has one).
BAND = "95% t interval of the mean over seeds"


def svg(fig: Any) -> str:
    """The figure as standalone SVG text (glyphs as paths, no external reference)."""
    import matplotlib

    plt = pyplot()
    buf = io.StringIO()
    with matplotlib.rc_context({"svg.fonttype": "path", "svg.hashsalt": "rliac"}):
        fig.savefig(buf, format="svg", metadata={"Date": None})
    plt.close(fig)
    text = buf.getvalue()
    return text[text.index("<svg") :]


def _column(curve: Any, name: str) -> np.ndarray:
    values = curve.get(name) if isinstance(curve, dict) else None
    return np.asarray([math.nan if v is None else v for v in (values or [])], dtype=float)


def averaged(
    entry: Entry, curve: str, x: str, y: str, grid: np.ndarray
) -> tuple[np.ndarray, np.ndarray, int] | None:
    """Mean and sample std of ``y`` at ``grid`` over the entry's seeds (np.interp on ``x``)."""
    rows = []
    for r in entry.results:
        c = r.curves.get(curve)
        if not c:
            continue
        xs, ys = _column(c, x), _column(c, y)
        keep = np.isfinite(xs) & np.isfinite(ys)
        if keep.sum() < 2:
            continue
        order = np.argsort(xs[keep], kind="stable")
        rows.append(np.interp(grid, xs[keep][order], ys[keep][order]))
    if not rows:
        return None
    stack = np.vstack(rows)
    std = stack.std(axis=0, ddof=1) if len(rows) > 1 else np.zeros(len(grid))
    return stack.mean(axis=0), std, len(rows)


def _line_figure(
    entries: Sequence[Entry],
    series: Callable[[Entry], tuple[np.ndarray, np.ndarray, np.ndarray, int] | None],
    score: Callable[[Entry], float],
    *,
    title: str,
    xlabel: str,
    ylabel: str,
    legend: str,
    square: bool = False,
    diagonal: bool = False,
    logx: bool = False,
    higher: bool = True,
) -> str | None:
    plt = pyplot()
    drawn = [(e, s) for e in entries if (s := series(e)) is not None]
    if not drawn:
        return None
    drawn.sort(key=lambda es: -score(es[0]) if higher else score(es[0]))
    fig, ax = plt.subplots(figsize=(4.6, 4.6 if square else 3.6), dpi=100)
    if diagonal:
        ax.plot([0, 1], [0, 1], color="0.6", linestyle="--", linewidth=0.8)
    # one colour per method, the same in every figure of these entries (ROC and PR alike)
    names = sorted({e.method for e in entries})
    cmap = plt.get_cmap("tab10")
    banded = False
    for e, (xs, mean, std, n) in drawn:
        label = f"{e.method} ({score(e):.3f})" + (f", n={n}" if n > 1 else "")
        colour = cmap(names.index(e.method) % 10)
        (line,) = ax.plot(xs, mean, linewidth=1.5, label=label, color=colour)
        if n > 1 and np.any(std > 0):
            half = t_half_width(std, n)  # the band is the 95 % t interval of the mean, not one std
            banded = True
            ax.fill_between(
                xs, mean - half, mean + half, color=line.get_color(), alpha=0.18, linewidth=0
            )
    if logx:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, linewidth=0.4, alpha=0.5)
    title_text = legend + (f"; band: {BAND}" if banded else "")
    ax.legend(fontsize=7, title=title_text, title_fontsize=7, loc="best")
    if square:
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_aspect("equal")
    fig.tight_layout()
    return svg(fig)


def _mean(entry: Entry, metric: str) -> float:
    s = entry.metrics.get(metric)
    return s.mean if s is not None and math.isfinite(s.mean) else -math.inf


def _averaged_figure(
    entries: Sequence[Entry],
    curve: tuple[str, str, str],
    metric: str,
    *,
    grid_of: Callable[[Entry], np.ndarray | None],
    **style: Any,
) -> str | None:
    """Curve ``curve`` = (name, x, y) of each entry averaged over seeds on ``grid_of(entry)``."""

    def series(e: Entry) -> tuple[np.ndarray, np.ndarray, np.ndarray, int] | None:
        grid = grid_of(e)
        avg = None if grid is None else averaged(e, *curve, grid)
        return None if avg is None or grid is None else (grid, *avg)

    return _line_figure(entries, series, lambda e: _mean(e, metric), **style)


def _unit_grid(_entry: Entry) -> np.ndarray:
    return GRID


def _first_n(entry: Entry) -> np.ndarray | None:
    first = entry.results[0].curves.get("detection_rate")
    return _column(first, "n") if first else None


def roc_figure(entries: Sequence[Entry], title: str) -> str | None:
    """Pooled ROC curves of the saliency entries of one dataset, AUC in the legend."""
    return _averaged_figure(
        entries, ("roc", "fpr", "tpr"), "auc", grid_of=_unit_grid, title=title,
        xlabel="False positive rate", ylabel="True positive rate", legend="method (AUC)",
        square=True, diagonal=True,
    )  # fmt: skip


def pr_figure(entries: Sequence[Entry], title: str) -> str | None:
    """Pooled precision-recall curves, the best F-measure in the legend."""
    return _averaged_figure(
        entries, ("pr", "recall", "precision"), "max_f", grid_of=_unit_grid, title=title,
        xlabel="Recall", ylabel="Precision", legend="method (max F)", square=True,
    )  # fmt: skip


def detection_figure(entries: Sequence[Entry], title: str) -> str | None:
    """Detection rate (IoU > 0.5) against the number of proposals, DR@100 in the legend."""
    return _averaged_figure(
        entries, ("detection_rate", "n", "detection_rate"), "dr_100", grid_of=_first_n,
        title=title, xlabel="Number of proposals", ylabel="Detection rate (IoU > 0.5)",
        legend="set (DR@100)",
    )  # fmt: skip


def error_series(entry: Entry) -> tuple[np.ndarray, np.ndarray, np.ndarray, int] | None:
    """Error against simulated time (s): mean and std pooled over the entry's files and runs.

    Each file holds the mean and (population) std of its runs at each time;
    files are interpolated onto the first one's times and pooled exactly.
    """
    first = entry.results[0].curves.get("error")
    if not first:
        return None
    grid = _column(first, "time_s")
    parts = []
    for r in entry.results:
        c = r.curves.get("error")
        if not c:
            continue
        t, m, s = _column(c, "time_s"), _column(c, "mean"), _column(c, "std")
        runs = r.metrics.get("runs")
        n = int(runs) if isinstance(runs, int | float) and runs else 1
        parts.append((np.interp(grid, t, m), np.interp(grid, t, s), n))
    if not parts:
        return None
    pooled = [
        pool([(m[i], s[i], n) for m, s, n in parts], interval=False) for i in range(len(grid))
    ]
    mean = np.array([p.mean for p in pooled])
    std = np.array([p.std if math.isfinite(p.std) else 0.0 for p in pooled])
    return grid, mean, std, pooled[0].n if pooled else 0


def error_figure(entries: Sequence[Entry], title: str) -> str | None:
    """Overall error against simulated time, one line per strategy, a 95 % t interval band."""
    return _line_figure(
        entries,
        error_series,
        lambda e: e.metrics["auc_mean"].mean if "auc_mean" in e.metrics else math.inf,
        title=title,
        xlabel="Simulated time (s)",
        ylabel="Error (1 - F1)",
        legend="strategy (mean error)",
        higher=False,
    )


def area_figure(entries: Sequence[Entry], title: str) -> str | None:
    """Share of the frames each strategy spent in each area (stacked bars), from ``share_<area>``."""
    plt = pyplot()
    rows = [e for e in entries if any(m.startswith("share_") for m in e.metrics)]
    if not rows:
        return None
    areas: list[str] = []
    for e in rows:
        areas += [m for m in e.metrics if m.startswith("share_") and m not in areas]
    fig, ax = plt.subplots(figsize=(6.0, 0.55 * len(rows) + 1.4), dpi=100)
    left = np.zeros(len(rows))
    cmap = plt.get_cmap("tab20")
    for k, area in enumerate(areas):
        widths = np.array([e.metrics[area].mean if area in e.metrics else 0.0 for e in rows])
        widths = np.nan_to_num(widths)
        ax.barh(
            [e.method for e in rows],
            widths,
            left=left,
            color=cmap(k % 20),
            label=area[len("share_") :],
        )
        left += widths
    ax.set_xlim(0, max(1.0, float(left.max())))
    ax.invert_yaxis()
    ax.set_xlabel("Share of the frames (time) spent in each area")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.25), frameon=False)
    fig.tight_layout()
    return svg(fig)


__all__ = [
    "GRID",
    "area_figure",
    "averaged",
    "detection_figure",
    "error_figure",
    "error_series",
    "pr_figure",
    "roc_figure",
    "svg",
]
