from __future__ import annotations

import math

import numpy as np
import pytest

from rliac_data.errors import EvaluationError
from rliac_eval.exploration.metalearner import (
    REFERENCE_RMAX_PROGRESS,
    RMAX_PROGRESS,
    MetaLearner,
    learning_progress,
    least_squares_slope,
    orthogonal_slope,
)


def test_lp_of_a_linear_decrease_is_hand_computed() -> None:
    errors = 1.0 - 0.05 * np.arange(12)  # slope -0.05 per sample
    assert math.isclose(learning_progress(errors, tau=10), 2 / math.pi * math.atan(0.05))


def test_lp_uses_only_the_last_tau_samples() -> None:
    # flat for 10 samples after a steep drop: no progress left
    errors = np.r_[np.linspace(1.0, 0.2, 10), np.full(10, 0.2)]
    assert learning_progress(errors, tau=10) == 0.0
    # a rising error counts as progress too (absolute value)
    assert math.isclose(learning_progress(np.arange(5) * 0.1, tau=10), 2 / math.pi * math.atan(0.1))


def test_slope_hand_computed_case() -> None:
    # y = [1, 3, 2]: x centred [-1, 0, 1], slope = ((-1)(1-2) + 0 + (1)(2-2)) / 2 = 0.5
    assert math.isclose(least_squares_slope(np.array([1.0, 3.0, 2.0])), 0.5)
    assert math.isclose(
        least_squares_slope(np.array([1.0, 3.0, 2.0])), np.polyfit([0, 1, 2], [1, 3, 2], 1)[0]
    )


def test_orthogonal_slope_differs_from_least_squares() -> None:
    y = np.array([0.0, 2.0, 1.0, 3.0])
    ols = least_squares_slope(y)
    tls = orthogonal_slope(y)
    # total least squares on (x, y): the principal axis of the scatter, steeper than OLS here
    pts = np.stack([np.arange(4.0), y], 1) - [1.5, 1.5]
    _w, v = np.linalg.eigh(pts.T @ pts)
    assert math.isclose(tls, v[1, 1] / v[0, 1])
    assert tls > ols > 0


def test_rmax_below_three_samples_then_lp() -> None:
    m = MetaLearner(2)
    assert m.update(0, 0.9) == RMAX_PROGRESS
    assert m.update(0, 0.8) == RMAX_PROGRESS
    lp = m.update(0, 0.7)
    assert math.isclose(lp, 2 / math.pi * math.atan(0.1))
    assert m.progress().tolist() == [lp, RMAX_PROGRESS]
    assert m.n_samples(0) == 3 and m.n_samples(1) == 0


def test_reference_variant_starts_at_error_one_and_scales_by_100() -> None:
    m = MetaLearner(1, variant="reference")
    # The seeded 1 is no sample: R-MAX for the first two real samples, as in the paper variant.
    assert m.update(0, 0.8) == REFERENCE_RMAX_PROGRESS  # history [1, 0.8]
    assert m.update(0, 0.6) == REFERENCE_RMAX_PROGRESS  # [1, 0.8, 0.6]: 2 real samples
    assert m.n_samples(0) == 2
    lp = m.update(0, 0.4)  # [1, 0.8, 0.6, 0.4]: orthogonal fit slope -0.2, seeded 1 included
    assert math.isclose(lp, 20.0, rel_tol=1e-9)
    assert m.n_samples(0) == 3


def test_rejects_bad_region_and_variant() -> None:
    with pytest.raises(EvaluationError):
        MetaLearner(2).update(2, 0.5)
    with pytest.raises(EvaluationError):
        MetaLearner(2, variant="nope")
