"""Holm's step-down correction of a family of p-values, and one tested pair of it."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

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


def holm(p_values: Sequence[float] | np.ndarray) -> np.ndarray:
    """Holm-adjusted p-values (Holm 1979), in the order given.

    The k-th smallest of the m finite p-values becomes
    ``max_{j <= k} min(1, (m - j + 1) p_(j))``; rejecting where the adjusted
    value is below alpha controls the family-wise error rate at alpha under
    any dependence between the tests. NaN (a test that could not be run) stays
    NaN and is not counted in m.
    """
    p = np.asarray(p_values, dtype=np.float64)
    out = np.full(p.shape, np.nan)
    finite = np.flatnonzero(np.isfinite(p))
    m = finite.size
    if m == 0:
        return out
    order = finite[np.argsort(p[finite], kind="stable")]
    scaled = (m - np.arange(m)) * p[order]
    out[order] = np.minimum(1.0, np.maximum.accumulate(scaled))
    return out


__all__ = ["ALPHA", "PairTest", "holm"]
