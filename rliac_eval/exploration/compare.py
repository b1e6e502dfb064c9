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
from collections.abc import Mapping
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


def area_gap(a: np.ndarray, b: np.ndarray, level: float = 0.95) -> Gap:
    """The :class:`Gap` of the run areas ``a`` against ``b`` (independent runs, as :func:`area_tests`)."""
    from scipy import stats

    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    test = permutation_test(a, b)
    diff = float(a.mean() - b.mean())
    if a.size < 2 or b.size < 2:
        return Gap(diff, math.nan, math.nan, math.nan, test.p, test.p_min)
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    se = float(math.sqrt(va + vb))
    if se == 0.0:
        return Gap(diff, 0.0, diff, diff, test.p, test.p_min)
    dof = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
    half = float(stats.t.ppf(0.5 + level / 2.0, dof)) * se
    return Gap(diff, se, diff - half, diff + half, test.p, test.p_min)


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


__all__ = ["Gap", "area_gap", "area_tests", "comparison_markdown"]
