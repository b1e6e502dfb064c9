"""Strategies compared over their runs: intervals of the error area and pairwise tests.

Each run of a strategy (one seed) gives one area under its error curve
(:meth:`~rliac_eval.exploration.curves.Curve.areas`, lower is better). Over
the runs: the mean with Student's t interval (95 %), and for every pair of
exploring strategies the exact two-sample permutation test of the means
(:func:`rliac_eval.stats.permutation_test`), Holm-corrected over the pairs
of the table. The permutation test rather than Welch's t: it assumes no
normal distribution of the areas, which a few runs cannot check, and its
smallest reachable p-value (``p_min``, 2/252 for 5 runs against 5) says how
much a given number of runs can show. Runs of two strategies are treated
as independent samples, not paired by seed: a seed fixes a run's draws, not
a common condition that two strategies would share.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from rliac_eval.exploration.curves import Curve
from rliac_eval.stats import PairTest, holm, permutation_test
from rliac_eval.stats.seeds import mean_interval


@dataclass(frozen=True)
class Gap:
    """Mean area of a minus mean area of b over their runs, with its 95 % Welch t interval.

    Attributes:
        difference: mean(a) - mean(b) (negative: a's error falls faster).
        se: standard error of the difference, sqrt(var_a / n_a + var_b / n_b) (ddof 1).
        low, high: Welch's t interval (Welch-Satterthwaite degrees of freedom;
            NaN with fewer than 2 runs on a side).
        p: two-sided exact permutation test of the means (:func:`permutation_test`).
        p_min: the smallest p that test can give at these n.
    """

    difference: float
    se: float
    low: float
    high: float
    p: float
    p_min: float


def welch_contrast(
    groups: Sequence[np.ndarray], weights: Sequence[float], level: float = 0.95
) -> tuple[float, float, float, float, float]:
    """A linear contrast of the means of independent groups with its Welch t interval.

    ``sum_i w_i mean(g_i)``, its standard error ``sqrt(sum_i w_i^2 var_i / n_i)``
    (ddof 1) and the Welch-Satterthwaite degrees of freedom
    ``se^4 / sum_i (w_i^2 var_i / n_i)^2 / (n_i - 1)``; with two groups and
    weights (1, -1) this is Welch's two-sample t. Returns (estimate, se, low,
    high, dof); se and the bounds are NaN where a group has fewer than 2
    values, the interval collapses to the estimate where every group is
    constant (dof NaN).
    """
    from scipy import stats

    arrays = [np.asarray(g, dtype=float) for g in groups]
    estimate = float(sum(w * g.mean() for w, g in zip(weights, arrays, strict=True)))
    if min(g.size for g in arrays) < 2:
        return estimate, math.nan, math.nan, math.nan, math.nan
    parts = np.array([w * w * g.var(ddof=1) / g.size for w, g in zip(weights, arrays, strict=True)])
    se = float(math.sqrt(parts.sum()))
    if se == 0.0:
        return estimate, 0.0, estimate, estimate, math.nan
    dof = float(
        parts.sum() ** 2 / sum(v * v / (g.size - 1) for v, g in zip(parts, arrays, strict=True))
    )
    half = float(stats.t.ppf(0.5 + level / 2.0, dof)) * se
    return estimate, se, estimate - half, estimate + half, dof


def area_gap(a: np.ndarray, b: np.ndarray, level: float = 0.95) -> Gap:
    """The :class:`Gap` of the run areas ``a`` against ``b`` (independent runs, as :func:`area_tests`)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    test = permutation_test(a, b)
    diff, se, low, high, _ = welch_contrast([a, b], [1.0, -1.0], level)
    return Gap(diff, se, low, high, test.p, test.p_min)


@dataclass(frozen=True)
class GapChange:
    """How much a condition moves the gap of a against b: (a - b) there minus (a - b) at a baseline.

    Four independent groups of runs (a and b under the condition, a and b at
    the baseline). The change is the contrast
    ``mean(a) - mean(b) - mean(a0) + mean(b0)`` with its Welch t interval
    (:func:`welch_contrast`) and the two-sided Welch t test of "the
    condition leaves the gap where it was". A t test, not a permutation test:
    the null hypothesis of an unchanged gap does not make the runs
    exchangeable between the four groups. With 5 runs a group it leans on
    the areas being roughly normal, which so few runs cannot check.

    Attributes:
        change: the contrast (negative: the condition makes a's lead over b larger).
        se, low, high: its standard error and 95 % interval (NaN below 2 runs a group).
        dof: Welch-Satterthwaite degrees of freedom.
        p: two-sided p of the t test (NaN where se is NaN or 0).
    """

    change: float
    se: float
    low: float
    high: float
    dof: float
    p: float


def gap_change(
    a: np.ndarray, b: np.ndarray, a0: np.ndarray, b0: np.ndarray, level: float = 0.95
) -> GapChange:
    """The :class:`GapChange` of the gap ``a - b`` against the baseline's ``a0 - b0``."""
    from scipy import stats

    change, se, low, high, dof = welch_contrast([a, b, a0, b0], [1.0, -1.0, -1.0, 1.0], level)
    p = (
        float(2.0 * stats.t.sf(abs(change) / se, dof))
        if math.isfinite(dof) and se > 0
        else math.nan
    )
    return GapChange(change, se, low, high, dof, p)


def area_tests(curves: Mapping[str, Curve]) -> list[PairTest]:
    """Every pair of exploring strategies (constant curves left out), Holm-corrected."""
    names = [k for k, c in curves.items() if not c.constant]
    raw = []
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            raw.append((a, b, permutation_test(curves[a].areas(), curves[b].areas())))
    adjusted = holm([t.p for _, _, t in raw])
    return [
        PairTest(a, b, "area", t.difference, t.p, float(q), t.p_min, t.n, t.test)
        for (a, b, t), q in zip(raw, adjusted, strict=True)
    ]


def comparison_markdown(curves: Mapping[str, Curve]) -> str:
    """Markdown: each strategy's area with its 95 % t interval, then the pairwise tests."""
    lines = [
        "Area under the error curve over runs: mean and 95 % Student's t interval of the mean.",
        "",
        "| strategy | runs | area | 95% t interval |",
        "|---|---:|---:|---:|",
    ]
    for name, curve in curves.items():
        mean, low, high = mean_interval(np.asarray(curve.areas()).tolist())
        ci = f"[{low:.4g}, {high:.4g}]" if math.isfinite(low) else "-"
        lines.append(f"| {name} | {curve.runs.shape[0]} | {mean:.4g} | {ci} |")
    tests = area_tests(curves)
    if tests:
        lines += [
            "",
            f"Pairwise tests of the area (lower is better), Holm-corrected over these {len(tests)} pairs:",
            "",
            "| a | b | a - b | test | n | p | p (Holm) | smallest p at n | significant |",
            "|---|---|---:|---|---:|---:|---:|---:|---|",
        ]
        for t in tests:
            lines.append(
                f"| {t.a} | {t.b} | {t.difference:+.4g} | {t.test} | {t.n} | {t.p:.3g} | "
                f"{t.p_holm:.3g} | {t.p_min:.3g} | {'yes' if t.significant else 'no'} |"
            )
    return "\n".join(lines) + "\n"


__all__ = [
    "Gap",
    "GapChange",
    "area_gap",
    "area_tests",
    "comparison_markdown",
    "gap_change",
    "welch_contrast",
]
