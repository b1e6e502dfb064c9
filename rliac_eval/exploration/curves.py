"""Error curves over simulated time, their summary figures and time allocation.

Runs of one strategy are resampled (linear interpolation) on a common time
grid from 0 to the horizon (by default the shortest run of the exploring
strategies, so no run is extrapolated), then averaged; the spread is the
standard deviation over runs. The area under the error curve is reported
normalised by the horizon, i.e. as the time-averaged error (the lower, the
faster the learning). The time to reach an error is the first grid time at
which the mean curve is at or below it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_eval.exploration.simulator import StepRecord


@dataclass(frozen=True, eq=False)
class Curve:
    """Mean error curve of one strategy.

    Attributes:
        strategy: strategy (or imported log) name.
        time_s: common time grid (s).
        runs: RxT resampled errors of each run.
        constant: True for a constant line (the offline model).
    """

    strategy: str
    time_s: np.ndarray
    runs: np.ndarray
    constant: bool = False

    @property
    def mean(self) -> np.ndarray:
        """Mean error over runs at each grid time."""
        return np.asarray(self.runs.mean(axis=0))

    @property
    def std(self) -> np.ndarray:
        """Standard deviation over runs at each grid time (0 for one run)."""
        return np.asarray(self.runs.std(axis=0))

    def areas(self) -> np.ndarray:
        """Normalised area under each run's curve (time-averaged error)."""
        span = float(self.time_s[-1] - self.time_s[0])
        if span <= 0:
            return np.asarray(self.runs[:, 0])
        return np.trapezoid(self.runs, self.time_s, axis=1) / span

    def time_to(self, error: float) -> float:
        """First time (s) at which the mean error is <= ``error``; NaN if never."""
        hit = np.flatnonzero(self.mean <= error)
        return float(self.time_s[hit[0]]) if hit.size else math.nan


def horizon_of(runs: Mapping[str, Sequence[Sequence[StepRecord]]], constant: set[str]) -> float:
    """The shortest final time over the runs of non-constant strategies (s)."""
    ends = [
        run[-1].time_s for name, rs in runs.items() if name not in constant for run in rs if run
    ]
    if not ends:
        ends = [run[-1].time_s for rs in runs.values() for run in rs if run]
    if not ends:
        msg = "Expected at least one run with records to draw curves"
        raise EvaluationError(msg)
    return float(min(ends))


def error_curves(
    runs: Mapping[str, Sequence[Sequence[StepRecord]]],
    *,
    constant: set[str] | None = None,
    horizon_s: float | None = None,
    points: int = 400,
) -> dict[str, Curve]:
    """Mean curves of each strategy on one common grid.

    Args:
        runs: strategy -> its runs' records.
        constant: strategies drawn as a constant line (their last error).
        horizon_s: end of the grid (s); default :func:`horizon_of`.
        points: grid points.
    """
    constant = constant or set()
    end = horizon_of(runs, constant) if horizon_s is None else horizon_s
    grid = np.linspace(0.0, end, points)
    out = {}
    for name, rs in runs.items():
        rows = []
        for run in rs:
            t = np.array([r.time_s for r in run])
            e = np.array([r.error for r in run])
            if name in constant:
                rows.append(np.full(grid.size, e[-1]))
            else:
                rows.append(np.interp(grid, t, e))
        if rows:
            out[name] = Curve(name, grid, np.stack(rows), constant=name in constant)
    return out


def time_allocation(
    runs: Sequence[Sequence[StepRecord]],
    areas: Sequence[str],
    *,
    window_s: float = 500.0,
    horizon_s: float | None = None,
    points: int = 200,
) -> tuple[np.ndarray, np.ndarray]:
    """Share of grabbed frames per area in sliding windows, averaged over runs.

    Args:
        runs: the runs of one strategy.
        areas: area names (columns of the result).
        window_s: window length (s); a window ending at t covers [t - w, t).
        horizon_s: last window end (s); default the shortest run.
        points: window ends.

    Returns:
        (window ends (s), PxA shares in [0, 1]; NaN where a window holds no frame).
    """
    end = min(run[-1].time_s for run in runs) if horizon_s is None else horizon_s
    ends = np.linspace(min(window_s, end), end, points)
    shares = np.zeros((len(runs), points, len(areas)))
    for k, run in enumerate(runs):
        rec = [r for r in run if r.step > 0 and r.region >= 0]
        t = np.array([r.time_s for r in rec])
        a = np.array([areas.index(r.area) if r.area in areas else -1 for r in rec])
        for j, _area in enumerate(areas):
            cum = np.concatenate([[0], np.cumsum(a == j)])
            hi = np.searchsorted(t, ends, side="left")
            lo = np.searchsorted(t, ends - window_s, side="left")
            shares[k, :, j] = cum[hi] - cum[lo]
    totals = shares.sum(axis=2, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(totals > 0, shares / totals, np.nan)
    return ends, np.nanmean(frac, axis=0) if len(runs) > 1 else frac[0]


def area_share(runs: Sequence[Sequence[StepRecord]], area: str) -> float:
    """Share of all grabbed frames of the runs that lie in ``area``."""
    rec = [r for run in runs for r in run if r.step > 0 and r.region >= 0]
    if not rec:
        return math.nan
    return sum(r.area == area for r in rec) / len(rec)


def summary_table(
    curves: Mapping[str, Curve],
    runs: Mapping[str, Sequence[Sequence[StepRecord]]],
    *,
    target_error: float,
    areas: Sequence[str] = (),
) -> list[dict[str, float | str | int]]:
    """One row per strategy: AUC (mean, std over runs), final error, time to target, area shares."""
    rows: list[dict[str, float | str | int]] = []
    for name, curve in curves.items():
        auc = curve.areas()
        row: dict[str, float | str | int] = {
            "strategy": name,
            "runs": int(curve.runs.shape[0]),
            "auc_mean": float(auc.mean()),
            "auc_std": float(auc.std()),
            "final_error": float(curve.mean[-1]),
            "time_to_target_s": curve.time_to(target_error),
        }
        for area in areas:
            row[f"share_{area}"] = area_share(runs.get(name, ()), area)
        rows.append(row)
    return rows


@dataclass(frozen=True)
class Lead:
    """Whether one strategy's mean curve is the lowest at the end, and since when.

    Attributes:
        strategy: the strategy.
        rival: the other exploring strategy with the lowest final mean error.
        final: the strategy's final mean error.
        rival_final: the rival's.
        since_s: start of the stretch, ending at the horizon, over which the
            strategy's mean is strictly below every other's (s); None when it
            does not lead at the end.
        since_step: the step its runs were at then (median over runs), or None.
    """

    strategy: str
    rival: str
    final: float
    rival_final: float
    since_s: float | None
    since_step: int | None

    @property
    def leads(self) -> bool:
        """True when the strategy has the lowest mean error at the end."""
        return self.since_s is not None

    def line(self) -> str:
        """One sentence for a report."""
        name = self.strategy
        if not self.leads:
            return (
                f"{name} does not lead at the end: {self.rival} is lower "
                f"({self.rival_final:.4f} against {self.final:.4f})."
            )
        return (
            f"{name} leads at the end ({self.final:.4f} against {self.rival_final:.4f} for "
            f"{self.rival}) and from step {self.since_step} on (t = {self.since_s:.0f} s)."
        )


def lead(
    curves: Mapping[str, Curve],
    runs: Mapping[str, Sequence[Sequence[StepRecord]]],
    strategy: str = "rliac",
) -> Lead | None:
    """Where ``strategy`` leads the other exploring (non-constant) curves; None without rivals."""
    mine = curves.get(strategy)
    rivals = {k: c for k, c in curves.items() if k != strategy and not c.constant}
    if mine is None or mine.constant or not rivals:
        return None
    others = np.stack([c.mean for c in rivals.values()])
    rival = min(rivals, key=lambda k: float(rivals[k].mean[-1]))
    ahead = mine.mean < others.min(axis=0)
    since_s: float | None = None
    since_step: int | None = None
    if ahead[-1]:
        behind = np.flatnonzero(~ahead)
        since_s = float(mine.time_s[behind[-1] + 1] if behind.size else mine.time_s[0])
        steps = []
        for run in runs.get(strategy, ()):
            t = np.array([r.time_s for r in run])
            k = min(int(np.searchsorted(t, since_s, side="left")), len(run) - 1)
            steps.append(run[k].step)
        since_step = int(np.median(steps)) if steps else None
    return Lead(
        strategy, rival, float(mine.mean[-1]), float(rivals[rival].mean[-1]), since_s, since_step
    )


def format_table(rows: Sequence[Mapping[str, float | str | int]], target_error: float) -> str:
    """A Markdown table of :func:`summary_table` rows."""
    if not rows:
        return ""
    keys = list(rows[0])
    head = [k if k != "time_to_target_s" else f"time_to_{target_error:g}_s" for k in keys]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(keys)]
    for row in rows:
        cells = []
        for k in keys:
            v = row[k]
            cells.append(f"{v:.4g}" if isinstance(v, float) else str(v))
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


__all__ = [
    "Curve",
    "Lead",
    "area_share",
    "error_curves",
    "format_table",
    "horizon_of",
    "lead",
    "summary_table",
    "time_allocation",
]
