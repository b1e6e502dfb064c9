"""Pairwise tests of one leaderboard table, Holm-corrected over the table.

Every pair of rows of a task table is tested on the table's main metric,
with the test its runs allow:

- one run each, scored together: the paired frame bootstrap stored in the
  results files (``comparisons``, :mod:`rliac_eval.stats.bootstrap`), on the
  frames both methods have;
- two runs or more each (seeds): the exact permutation test of the means
  over the runs (:func:`rliac_eval.stats.permutation_test`);
- otherwise (one run against several, or runs scored apart): no test.

The family of Holm's correction is the table: every test it ran. A
difference is significant when its Holm-adjusted p-value is below
:data:`ALPHA`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from rliac_eval.leaderboard.entries import RUNS_METRIC, Entry
from rliac_eval.stats import holm, permutation_test

#: Family-wise error rate of the significance marks.
ALPHA = 0.05


@dataclass(frozen=True)
class PairTest:
    """One pair of rows tested on one metric.

    Attributes:
        a, b: the methods; ``difference`` is a minus b.
        metric: the metric tested.
        difference: a minus b (on the shared frames for the frame bootstrap).
        p: the test's two-sided p-value.
        p_holm: Holm-adjusted over the table's tests.
        p_min: the smallest p-value the test can give at this n.
        n: frames (frame bootstrap) or runs (``5 vs 5``) behind the test.
        test: which test.
    """

    a: str
    b: str
    metric: str
    difference: float
    p: float
    p_holm: float
    p_min: float
    n: str
    test: str

    @property
    def significant(self) -> bool:
        """Holm-adjusted p below :data:`ALPHA`."""
        return math.isfinite(self.p_holm) and self.p_holm < ALPHA

    def winner(self, higher: bool) -> str:
        """The better method of the pair (meaningful when significant)."""
        return self.a if (self.difference > 0) == higher else self.b


def run_values(entry: Entry, metric: str) -> list[float]:
    """The metric of each run behind ``entry`` (files summarising runs: their ``runs`` curve)."""
    stem = metric[: -len("_mean")] if metric.endswith("_mean") else metric
    out: list[float] = []
    for r in entry.results:
        if RUNS_METRIC in r.metrics:
            values = r.curves.get("runs", {}).get(stem)
            if values is None:
                return []
            out += [float(v) for v in values if v is not None]
        else:
            v = r.metrics.get(metric)
            if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v):
                out.append(float(v))
    return out


def _one_test(a: Entry, b: Entry, metric: str) -> tuple[float, float, float, str, str] | None:
    if len(a.results) == 1 and len(b.results) == 1 and RUNS_METRIC not in a.results[0].metrics:
        rec = a.results[0].comparisons.get(b.method, {}).get(metric)
        if rec is None or rec.get("p") is None:
            return None
        return (
            float(rec["difference"]),
            float(rec["p"]),
            float(rec.get("p_min", math.nan)),
            str(rec.get("n", "")),
            "paired frame bootstrap",
        )
    xa, xb = run_values(a, metric), run_values(b, metric)
    if len(xa) < 2 or len(xb) < 2:
        return None
    t = permutation_test(xa, xb)
    return t.difference, t.p, t.p_min, t.n, t.test


def table_tests(entries: Sequence[Entry], metric: str) -> list[PairTest]:
    """Every pair of ``entries`` that a test applies to, Holm-corrected together."""
    raw = []
    for i, a in enumerate(entries):
        for b in entries[i + 1 :]:
            found = _one_test(a, b, metric)
            if found is not None:
                raw.append((a.method, b.method, found))
    adjusted = holm([f[1] for _, _, f in raw])
    return [
        PairTest(a, b, metric, f[0], f[1], float(q), f[2], f[3], f[4])
        for (a, b, f), q in zip(raw, adjusted, strict=True)
    ]


def beats(tests: Sequence[PairTest], higher: bool) -> dict[str, list[str]]:
    """Method -> the methods it is significantly better than."""
    out: dict[str, list[str]] = {}
    for t in tests:
        if t.significant:
            win = t.winner(higher)
            out.setdefault(win, []).append(t.b if win == t.a else t.a)
    return out


def tests_note(tests: Sequence[PairTest], metric: str) -> str:
    """One sentence on the table's tests ("" when none ran)."""
    if not tests:
        return ""
    kinds = sorted({t.test.split(" (")[0] for t in tests})
    significant = sum(t.significant for t in tests)
    return (
        f"Pairwise differences of {metric}: {len(tests)} tests ({', '.join(kinds)}), "
        f"Holm-corrected over this table; {significant} significant at {ALPHA:g} "
        f"(column 'better than')."
    )


__all__ = ["ALPHA", "PairTest", "beats", "run_values", "table_tests", "tests_note"]
