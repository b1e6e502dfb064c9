"""Tests and intervals over seeds: exact permutation tests for a handful of runs.

Learnt parts (ISL models, exploration runs) vary with their seed; a figure
over seeds is a sample of n runs, with n small (2-10). The tests here are
permutation tests of the mean: exact (every relabelling enumerated) when
there are at most :data:`EXACT_LIMIT` of them, else Monte Carlo. Chosen over
Welch's t test because they assume no normality of the figure, which 5
runs cannot check, and they say plainly how far a few runs can go: the
smallest two-sided p-value of the two-sample test is 2 / C(2n, n) for n runs
a side (5 against 5: 2/252 = 0.0079; 2 against 2: 1/3), of the paired
sign-flip test 2 / 2^n (5 pairs: 0.0625).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from rliac_data.errors import EvaluationError

#: Largest number of relabellings enumerated exactly.
EXACT_LIMIT = 200_000
#: Relabellings drawn when there are more.
MONTE_CARLO = 20_000

# differences this close to the observed one count as reaching it (float noise of sums)
_TIE = 1e-12


@dataclass(frozen=True)
class SeedTest:
    """A permutation test over seeds.

    Attributes:
        test: its name (``exact permutation``, ``exact sign-flip``, ...).
        difference: mean of a minus mean of b (the mean difference when paired).
        p: two-sided p-value.
        p_min: the smallest p-value this test can give at these n.
        n_a, n_b: runs on each side (equal when paired).
        permutations: relabellings counted.
    """

    test: str
    difference: float
    p: float
    p_min: float
    n_a: int
    n_b: int
    permutations: int

    @property
    def n(self) -> str:
        """``n_a`` and ``n_b`` as text (``5`` when equal, ``5 vs 1`` otherwise)."""
        return str(self.n_a) if self.n_a == self.n_b else f"{self.n_a} vs {self.n_b}"


def _finite(values: ArrayLike, what: str) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64).reshape(-1)
    if not np.isfinite(arr).all():
        msg = f"Expected finite {what}, but got NaN or infinity"
        raise EvaluationError(msg)
    return arr


def permutation_test(a: ArrayLike, b: ArrayLike, *, seed: int = 0) -> SeedTest:
    """Two-sample permutation test of equal means (runs of two strategies, independent seeds).

    The statistic is the difference of means; the p-value the share of
    relabellings of the pooled runs whose |difference| reaches the observed
    one. With one run on a side no relabelling can say anything but the
    test still runs: its p_min says so.

    Raises:
        EvaluationError: a side without runs, or non-finite values.
    """
    x, y = _finite(a, "runs of a"), _finite(b, "runs of b")
    if x.size == 0 or y.size == 0:
        msg = f"Expected runs on both sides, but got {x.size} and {y.size}"
        raise EvaluationError(msg)
    pooled = np.concatenate([x, y])
    total, na = pooled.sum(), x.size
    observed = x.mean() - y.mean()
    count = math.comb(pooled.size, na)
    if count <= EXACT_LIMIT:
        groups = np.array(list(itertools.combinations(range(pooled.size), na)), dtype=np.intp)
        name = "exact permutation"
    else:
        rng = np.random.default_rng(seed)
        groups = np.argsort(rng.random((MONTE_CARLO, pooled.size)), axis=1)[:, :na]
        name = f"permutation ({MONTE_CARLO} relabellings)"
    sums = pooled[groups].sum(axis=1)
    diffs = sums / na - (total - sums) / y.size
    reach = int(np.count_nonzero(np.abs(diffs) >= abs(observed) - _TIE))
    if count <= EXACT_LIMIT:
        p = reach / len(groups)
        p_min = (2.0 if na == y.size else 1.0) / count
    else:
        p = (1 + reach) / (1 + len(groups))
        p_min = 1.0 / (1 + len(groups))
    return SeedTest(name, float(observed), min(1.0, p), p_min, int(na), int(y.size), len(groups))


def sign_flip_test(differences: ArrayLike, *, seed: int = 0) -> SeedTest:
    """Paired permutation (sign-flip) test of a zero mean difference (one difference a seed).

    Raises:
        EvaluationError: no difference, or non-finite values.
    """
    d = _finite(differences, "paired differences")
    if d.size == 0:
        msg = "Expected at least one paired difference, but got none"
        raise EvaluationError(msg)
    observed = d.mean()
    if 2**d.size <= EXACT_LIMIT:
        signs = 1.0 - 2.0 * ((np.arange(2**d.size)[:, None] >> np.arange(d.size)) & 1)
        name = "exact sign-flip"
    else:
        rng = np.random.default_rng(seed)
        signs = rng.choice([-1.0, 1.0], size=(MONTE_CARLO, d.size))
        name = f"sign-flip ({MONTE_CARLO} draws)"
    means = (signs * d).mean(axis=1)
    reach = int(np.count_nonzero(np.abs(means) >= abs(observed) - _TIE))
    if 2**d.size <= EXACT_LIMIT:
        p, p_min = reach / len(signs), 2.0 / len(signs)
    else:
        p, p_min = (1 + reach) / (1 + len(signs)), 1.0 / (1 + len(signs))
    return SeedTest(name, float(observed), min(1.0, p), p_min, int(d.size), int(d.size), len(signs))


def smallest_p(n_a: int, n_b: int | None = None) -> float:
    """Smallest two-sided p-value of the exact test at these n (``n_b`` None: sign-flip of n_a pairs)."""
    if n_b is None:
        return 2.0 / 2**n_a if n_a > 0 else 1.0
    count = math.comb(n_a + n_b, n_a)
    return min(1.0, (2.0 if n_a == n_b else 1.0) / count)


def t_half_width(std: ArrayLike, n: int, *, ddof: int = 1, level: float = 0.95) -> np.ndarray:
    """Half width of Student's t interval of a mean of ``n`` runs, from their std.

    Args:
        std: standard deviation(s) of the runs (any shape).
        n: runs.
        ddof: of ``std`` (0: numpy's population std, rescaled to the sample std).
        level: confidence level.

    Returns:
        ``t_{(1 + level) / 2, n - 1} * s / sqrt(n)``; NaN for fewer than two runs.
    """
    from scipy.special import stdtrit

    s = np.asarray(std, dtype=np.float64)
    if n < 2:
        return np.full(s.shape, np.nan)
    sample = s * math.sqrt((n - ddof) / (n - 1))
    return np.asarray(float(stdtrit(n - 1, 0.5 + level / 2.0)) * sample / math.sqrt(n))


def mean_interval(values: Sequence[float], level: float = 0.95) -> tuple[float, float, float]:
    """(mean, low, high): Student's t interval of the mean of runs (NaN bounds for one run)."""
    from rliac_eval.leaderboard.stats import summarize, t_interval

    s = summarize(values)
    t = t_interval(s.mean, s.std, s.n, level)
    return s.mean, t.ci_low, t.ci_high


__all__ = [
    "EXACT_LIMIT",
    "MONTE_CARLO",
    "SeedTest",
    "mean_interval",
    "permutation_test",
    "sign_flip_test",
    "smallest_p",
    "t_half_width",
]
