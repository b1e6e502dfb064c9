"""Holm's correction against a hand-computed case."""

from __future__ import annotations

import numpy as np

from rliac_eval.stats import holm


def test_holm_by_hand() -> None:
    # sorted: 0.005 (x4 = 0.02), 0.01 (x3 = 0.03), 0.03 (x2 = 0.06), 0.04 (x1 = 0.04 -> 0.06)
    np.testing.assert_allclose(holm([0.01, 0.04, 0.03, 0.005]), [0.03, 0.06, 0.06, 0.02])


def test_holm_caps_at_one_and_skips_nan() -> None:
    out = holm([0.5, np.nan, 0.6])
    assert np.isnan(out[1])
    np.testing.assert_allclose(out[[0, 2]], [1.0, 1.0])
    assert holm([]).size == 0
    np.testing.assert_allclose(holm([0.02]), [0.02])
