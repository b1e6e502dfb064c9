"""Err = 1 - F1(O, E) (PAPER.md 7) against sklearn's f1_score and by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.metrics import f1_score

from rliac_data.errors import EvaluationError
from rliac_eval.metrics import f1_error


@settings(max_examples=80, deadline=None)
@given(st.lists(st.booleans(), min_size=1, max_size=60), st.integers(0, 2**31), st.floats(0, 1))
def test_matches_sklearn(observed: list[bool], seed: int, rate: float) -> None:
    rng = np.random.default_rng(seed)
    o = np.array(observed)
    e = rng.random(o.size) < rate
    # zero_division=1: no positive in O nor E is a perfect score, as in the paper's loop
    expected = 1.0 - f1_score(o, e, zero_division=1.0)
    assert math.isclose(f1_error(o, e), expected, abs_tol=1e-12)


def test_hand_cases() -> None:
    o = np.array([True, True, False, False])
    # tp=1 (0), fn=1 (1), fp=1 (2): F1 = 2 / (2 + 1 + 1) = 0.5
    assert f1_error(o, np.array([True, False, True, False])) == 0.5
    assert f1_error(o, o) == 0.0
    # tp=2, fp=2: F1 = 4 / 6
    assert math.isclose(f1_error(o, np.ones(4, bool)), 1 - 4 / 6)


def test_empty_observed_empty_estimated_and_both() -> None:
    none, some = np.zeros(3, bool), np.array([False, True, False])
    assert f1_error(none, some) == 1.0  # empty O: every estimate is a false positive
    assert f1_error(some, none) == 1.0  # empty E: the salient pixel is missed
    assert f1_error(none, none) == 0.0  # nothing to find, nothing found
    assert f1_error(np.zeros(0, bool), np.zeros(0, bool)) == 0.0  # no labelled pixel at all


def test_any_shape_and_lists() -> None:
    o = np.array([[True, False], [True, True]])
    e = np.array([[True, True], [False, True]])
    assert f1_error(o, e) == f1_error(o.ravel().tolist(), e.ravel().tolist())


def test_refuses_saliency_values_and_mismatched_shapes() -> None:
    o = np.array([True, False])
    with pytest.raises(EvaluationError, match=r"boolean `estimated`.*float64"):
        f1_error(o, np.array([0.3, 0.9]))  # a map, not binarised: 0.3 would count as salient
    with pytest.raises(EvaluationError, match="boolean `observed`"):
        f1_error(np.array([255, 0], np.uint8), o)
    with pytest.raises(EvaluationError, match="one shape"):
        f1_error(o, np.ones(3, bool))


def test_the_reference_rule_leaves_frames_without_a_positive_undefined() -> None:
    # Evaluation.h getF1measure: NaN when tp + fn = 0, whatever is estimated
    none, some = np.zeros(4, bool), np.array([False, True, False, False])
    assert math.isnan(f1_error(none, none, nan_without_positive=True))
    assert math.isnan(f1_error(none, some, nan_without_positive=True))
    assert math.isnan(f1_error(np.zeros(0, bool), np.zeros(0, bool), nan_without_positive=True))
    assert f1_error(some, none, nan_without_positive=True) == 1.0
    assert f1_error(some, some, nan_without_positive=True) == 0.0
