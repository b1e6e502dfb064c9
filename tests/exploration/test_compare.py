"""Strategies over runs: t intervals of the error area and Holm-corrected permutation tests."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from rliac_eval.exploration.compare import area_gap, area_tests, comparison_markdown, gap_change
from rliac_eval.exploration.curves import Curve
from rliac_eval.stats import holm, permutation_test


def _curve(name: str, level: float, runs: int, seed: int) -> Curve:
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 100.0, 11)
    errors = level + 0.1 * np.exp(-t / 30.0)[None, :] + rng.normal(0, 0.004, (runs, 1))
    return Curve(name, t, errors)


def test_tests_and_intervals_against_scipy() -> None:
    curves = {
        "rliac": _curve("rliac", 0.30, 5, 0),
        "random": _curve("random", 0.40, 5, 1),
        "uniform": _curve("uniform", 0.401, 5, 2),
        "offline": Curve("offline", np.linspace(0, 100, 11), np.full((1, 11), 0.2), constant=True),
    }
    tests = area_tests(curves)
    assert [(t.a, t.b) for t in tests] == [
        ("rliac", "random"),
        ("rliac", "uniform"),
        ("random", "uniform"),
    ]
    first = tests[0]
    direct = permutation_test(curves["rliac"].areas(), curves["random"].areas())
    assert first.p == direct.p == pytest.approx(2 / 252) and first.p_min == pytest.approx(2 / 252)
    np.testing.assert_allclose([t.p_holm for t in tests], holm([t.p for t in tests]))
    assert first.significant and first.difference < 0
    md = comparison_markdown(curves)
    areas = curves["rliac"].areas()
    low, high = stats.t.interval(0.95, len(areas) - 1, loc=areas.mean(), scale=stats.sem(areas))
    assert f"[{low:.4g}, {high:.4g}]" in md
    assert "exact permutation" in md and "Holm-corrected over these 3 pairs" in md
    assert "| offline | 1 |" in md  # the constant line gets its row, no test


def test_two_runs_cannot_be_significant() -> None:
    curves = {"a": _curve("a", 0.3, 2, 0), "b": _curve("b", 0.5, 2, 1)}
    [t] = area_tests(curves)
    assert t.p == pytest.approx(1 / 3) == t.p_min and not t.significant


def test_area_gap_is_welchs_interval_with_the_permutation_test() -> None:
    a, b = np.array([0.30, 0.32, 0.31, 0.29]), np.array([0.40, 0.41, 0.39, 0.42, 0.38])
    g = area_gap(a, b)
    ref = stats.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    assert g.difference == pytest.approx(a.mean() - b.mean())
    assert (g.low, g.high) == pytest.approx((ref.low, ref.high))
    assert g.p == pytest.approx(g.p_min)  # complete separation: the smallest p at 4 vs 5
    one = area_gap(a[:1], b)
    assert np.isnan(one.low) and np.isnan(one.se)


def test_gap_change_against_constant_baselines_is_welchs_two_sample_test() -> None:
    # with a constant baseline the contrast is Welch's t of a against b shifted by the baseline gap
    a, b = np.array([0.30, 0.34, 0.31, 0.29, 0.33]), np.array([0.40, 0.41, 0.36, 0.42, 0.38])
    a0, b0 = np.full(5, 0.45), np.full(5, 0.40)  # baseline gap +0.05
    c = gap_change(a, b, a0, b0)
    ref = stats.ttest_ind(a - 0.05, b, equal_var=False)
    ci = ref.confidence_interval(0.95)
    assert c.change == pytest.approx(a.mean() - b.mean() - 0.05)
    assert (c.low, c.high) == pytest.approx((ci.low, ci.high))
    assert c.p == pytest.approx(ref.pvalue) and c.dof == pytest.approx(ref.df)


def test_gap_change_hand_computed_with_four_groups() -> None:
    # means 2, 1, 3, 3 -> change 2 - 1 - 3 + 3 = 1; var/n 1, 1, 1, 4 -> se sqrt(7); dof 49/19
    c = gap_change(np.array([1.0, 3]), np.array([0.0, 2]), np.array([2.0, 4]), np.array([1.0, 5]))
    assert c.change == pytest.approx(1.0) and c.se == pytest.approx(np.sqrt(7.0))
    assert c.dof == pytest.approx(49 / 19)
    assert c.p == pytest.approx(2 * stats.t.sf(1 / np.sqrt(7.0), 49 / 19))
    half = stats.t.ppf(0.975, 49 / 19) * np.sqrt(7.0)
    assert (c.low, c.high) == pytest.approx((1.0 - half, 1.0 + half))


def test_gap_change_needs_two_runs_a_group() -> None:
    c = gap_change(
        np.array([0.3]), np.array([0.4, 0.5]), np.array([0.3, 0.4]), np.array([0.2, 0.1])
    )
    assert c.change == pytest.approx(0.3 - 0.45 - 0.35 + 0.15)
    assert np.isnan(c.se) and np.isnan(c.p) and np.isnan(c.low)
