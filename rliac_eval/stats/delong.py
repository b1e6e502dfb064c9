"""DeLong's test of correlated ROC AUCs, the fast midrank form (Sun and Xu, 2014).

DeLong, DeLong and Clarke-Pearson (1988) estimate the covariance of the AUCs
of several scores of the same independent units from their placement values;
Sun and Xu's algorithm gets them from midranks in O(n log n). It needs
independent units: pixels of one frame are not, which is why the benchmark's
tables use the frame bootstrap (:mod:`rliac_eval.stats.bootstrap`); this
module is its check on data of one pixel a frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from rliac_data.errors import EvaluationError


def midranks(x: np.ndarray) -> np.ndarray:
    """1-based ranks of ``x``, ties sharing the mean of their ranks (float64)."""
    _, inverse, counts = np.unique(x, return_inverse=True, return_counts=True)
    last = np.cumsum(counts)
    return (last - (counts - 1) / 2.0)[inverse.reshape(-1)]


def delong_covariance(scores: ArrayLike, labels: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """AUCs of k scores of the same units and DeLong's covariance of them.

    Args:
        scores: (k, n) or (n,) scores, higher = more likely positive.
        labels: (n,) booleans or 0/1, True = positive.

    Returns:
        (aucs, covariance): (k,) AUCs (ties count one half) and (k, k) covariance.

    Raises:
        EvaluationError: shapes differ, or a class has fewer than two units.
    """
    s = np.atleast_2d(np.asarray(scores, dtype=np.float64))
    y = np.asarray(labels).astype(bool).reshape(-1)
    if s.shape[1] != y.size:
        msg = f"Expected scores of {y.size} units, but got shape {s.shape}"
        raise EvaluationError(msg)
    pos, neg = s[:, y], s[:, ~y]
    m, n = pos.shape[1], neg.shape[1]
    if m < 2 or n < 2:
        msg = f"Expected at least two positive and two negative units, but got {m} and {n}"
        raise EvaluationError(msg)
    tx = np.stack([midranks(r) for r in pos])
    ty = np.stack([midranks(r) for r in neg])
    tz = np.stack([midranks(r) for r in np.hstack([pos, neg])])
    aucs = (tz[:, :m].sum(axis=1) - m * (m + 1) / 2.0) / (m * n)
    v10 = (tz[:, :m] - tx) / n  # placement of each positive among the negatives
    v01 = 1.0 - (tz[:, m:] - ty) / m  # of each negative among the positives
    cov = np.atleast_2d(np.cov(v10)) / m + np.atleast_2d(np.cov(v01)) / n
    return aucs, cov


@dataclass(frozen=True)
class DeLongTest:
    """DeLong's paired test of two AUCs on the same units.

    Attributes:
        auc_a, auc_b: the two AUCs.
        difference: ``auc_a - auc_b``.
        se: standard error of the difference.
        z: ``difference / se``.
        p: two-sided p-value (normal approximation).
        n: units.
    """

    auc_a: float
    auc_b: float
    difference: float
    se: float
    z: float
    p: float
    n: int


def delong_test(scores_a: ArrayLike, scores_b: ArrayLike, labels: ArrayLike) -> DeLongTest:
    """DeLong's test of AUC(a) = AUC(b) for two scores of the same independent units."""
    from scipy.special import ndtr

    aucs, cov = delong_covariance(np.vstack([scores_a, scores_b]), labels)
    diff = float(aucs[0] - aucs[1])
    var = float(cov[0, 0] + cov[1, 1] - 2.0 * cov[0, 1])
    se = math.sqrt(max(var, 0.0))
    z = diff / se if se > 0 else (0.0 if diff == 0 else math.copysign(math.inf, diff))
    p = float(2.0 * ndtr(-abs(z)))
    return DeLongTest(float(aucs[0]), float(aucs[1]), diff, se, z, p, int(np.size(labels)))


__all__ = ["DeLongTest", "delong_covariance", "delong_test", "midranks"]
