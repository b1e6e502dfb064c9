"""Pairwise tests of one leaderboard table, Holm-corrected over the table.

Every pair of rows of a task table is tested on the table's main metric,
with the test its runs allow:

- one run each: the paired frame bootstrap (:mod:`rliac_eval.stats.bootstrap`)
  on the frames both methods have, as stored in the results files
  (``comparisons``) when they were scored together, else from their frames
  files (``<stem>.frames.npz``);
- several seeds against one run: that frame bootstrap for every seed,
  combined as an intersection-union test (largest p, same direction);
- two runs or more each (seeds): the exact permutation test of the means
  over the runs (:func:`rliac_eval.stats.permutation_test`);
- otherwise (no frames file, no runs): no test.

The family of Holm's correction is the table: every test it ran. A
difference is significant when its Holm-adjusted p-value is below
:data:`ALPHA`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rliac_eval.leaderboard.entries import RUNS_METRIC, Entry
from rliac_eval.results import Results
from rliac_eval.stats import (
    ALPHA,
    FrameSample,
    PairTest,
    frame_bootstrap,
    frames_of,
    holm,
    permutation_test,
)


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


@dataclass(frozen=True)
class RawTest:
    """One test before correction: difference a - b, p, smallest p, n and the test's name."""

    difference: float
    p: float
    p_min: float
    n: str
    test: str


class FrameStore:
    """The per-frame samples of results records, read once each (from beside their files)."""

    def __init__(self) -> None:
        self._cache: dict[int, FrameSample | None] = {}

    def get(self, results: Results, path: Path) -> FrameSample | None:
        """The sample of ``results`` (saved at ``path``), None when it has none."""
        key = id(results)
        if key not in self._cache:
            self._cache[key] = frames_of(results, path)
        return self._cache[key]


def _frame_test(
    ra: Results, pa: Path, rb: Results, pb: Path, metric: str, store: FrameStore
) -> RawTest | None:
    """The paired frame bootstrap of one run against one run (stored, else from the frames files)."""
    rec = (
        ra.comparisons.get(rb.method, {}).get(metric)
        if ra.provenance.seed == rb.provenance.seed
        else None
    )
    if rec is not None and rec.get("p") is not None:
        return RawTest(
            float(rec["difference"]), float(rec["p"]), float(rec.get("p_min", math.nan)),
            str(rec.get("n", "")), "paired frame bootstrap",
        )  # fmt: skip
    sa, sb = store.get(ra, pa), store.get(rb, pb)
    if sa is None or sb is None or sa.kind != sb.kind:
        return None
    boot = frame_bootstrap({"a": sa, "b": sb})
    d = boot.difference("a", "b", metric)
    if d is None or not math.isfinite(d.p):
        return None
    return RawTest(d.estimate, d.p, d.p_min, str(d.n), "paired frame bootstrap")


def pair_test(a: Entry, b: Entry, metric: str, store: FrameStore | None = None) -> RawTest | None:
    """The test of ``a`` against ``b`` on ``metric`` that their runs allow (see the module).

    One run each: the paired frame bootstrap. Several seeds against one run
    (e.g. a learnt model against a fixed map): the frame bootstrap of every
    seed's run against it, combined as an intersection-union test (the pair
    differs when every seed differs in the same direction; p = the largest
    p). Two runs or more each: the exact permutation test over runs.
    None when no test applies.
    """
    store = store or FrameStore()
    single_a = len(a.results) == 1 and RUNS_METRIC not in a.results[0].metrics
    single_b = len(b.results) == 1 and RUNS_METRIC not in b.results[0].metrics
    if single_a and single_b:
        return _frame_test(a.results[0], a.files[0], b.results[0], b.files[0], metric, store)
    if single_a or single_b:
        many, one, sign = (b, a, -1.0) if single_a else (a, b, 1.0)
        if RUNS_METRIC in many.results[0].metrics:
            return None
        per_seed = [
            _frame_test(r, p, one.results[0], one.files[0], metric, store)
            for r, p in zip(many.results, many.files, strict=True)
        ]
        if not per_seed or any(t is None for t in per_seed):
            return None
        tests = [t for t in per_seed if t is not None]
        same_sign = len({math.copysign(1.0, t.difference) for t in tests}) == 1
        p = max(t.p for t in tests) if same_sign else 1.0
        mean = sign * float(np.mean([t.difference for t in tests]))
        n = f"{len(tests)} seeds x {tests[0].n} frames"
        return RawTest(
            mean, p, max(t.p_min for t in tests), n, "paired frame bootstrap, every seed"
        )
    xa, xb = run_values(a, metric), run_values(b, metric)
    if len(xa) < 2 or len(xb) < 2:
        return None
    t = permutation_test(xa, xb)
    return RawTest(t.difference, t.p, t.p_min, t.n, t.test)


def table_tests(entries: Sequence[Entry], metric: str) -> list[PairTest]:
    """Every pair of ``entries`` that a test applies to, Holm-corrected together."""
    store = FrameStore()
    raw = []
    for i, a in enumerate(entries):
        for b in entries[i + 1 :]:
            found = pair_test(a, b, metric, store)
            if found is not None:
                raw.append((a.method, b.method, found))
    adjusted = holm([f.p for _, _, f in raw])
    return [
        PairTest(a, b, metric, f.difference, f.p, float(q), f.p_min, f.n, f.test)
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


__all__ = [
    "FrameStore",
    "RawTest",
    "beats",
    "pair_test",
    "run_values",
    "table_tests",
    "tests_note",
]
