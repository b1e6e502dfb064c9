"""Permutation tests over seeds against scipy's permutation_test."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from rliac_data.errors import EvaluationError
from rliac_eval.stats import permutation_test, sign_flip_test, smallest_p


def _mean_diff(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(x, axis=axis) - np.mean(y, axis=axis)


@pytest.mark.parametrize(("na", "nb"), [(5, 5), (3, 4), (2, 2)])
def test_two_sample_equals_scipy_exact(na: int, nb: int) -> None:
    rng = np.random.default_rng(na * 10 + nb)
    a, b = rng.normal(0.6, 0.02, na), rng.normal(0.62, 0.02, nb)
    ours = permutation_test(a, b)
    ref = stats.permutation_test(
        (a, b), _mean_diff, permutation_type="independent", n_resamples=np.inf, vectorized=True
    )
    assert ours.test == "exact permutation"
    assert ours.difference == pytest.approx(a.mean() - b.mean())
    assert ours.p == pytest.approx(ref.pvalue, abs=1e-12)


def test_five_seeds_cannot_go_below_2_over_252() -> None:
    best = permutation_test([1.0, 1.1, 1.2, 1.3, 1.4], [0.0, 0.1, 0.2, 0.3, 0.4])
    assert best.p == pytest.approx(2 / 252) == best.p_min
    assert smallest_p(5, 5) == pytest.approx(0.0079, abs=1e-4)
    assert smallest_p(2, 2) == pytest.approx(1 / 3)
    assert permutation_test([1.0, 2.0], [3.0, 4.0]).p == pytest.approx(1 / 3)


def test_sign_flip_equals_scipy_paired() -> None:
    rng = np.random.default_rng(3)
    d = rng.normal(0.01, 0.01, 6)
    ours = sign_flip_test(d)
    ref = stats.permutation_test(
        (d,), np.mean, permutation_type="samples", n_resamples=np.inf, vectorized=True
    )
    assert ours.p == pytest.approx(ref.pvalue, abs=1e-12)
    assert sign_flip_test(np.ones(5)).p == pytest.approx(2 / 32) == smallest_p(5)


def test_monte_carlo_beyond_the_exact_limit() -> None:
    rng = np.random.default_rng(4)
    a, b = rng.normal(0, 1, 15), rng.normal(1.5, 1, 15)  # C(30, 15) = 1.6e8 relabellings
    ours = permutation_test(a, b)
    assert ours.test.startswith("permutation (")
    assert ours.p < 0.01


def test_bad_input() -> None:
    with pytest.raises(EvaluationError, match="runs on both sides"):
        permutation_test([], [1.0])
    with pytest.raises(EvaluationError, match="finite"):
        sign_flip_test([np.nan])
