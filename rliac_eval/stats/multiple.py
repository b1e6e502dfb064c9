"""Holm's step-down correction of a family of p-values."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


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


__all__ = ["holm"]
