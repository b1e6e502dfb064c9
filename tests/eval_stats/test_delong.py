"""DeLong's covariance by hand and against sklearn's AUC."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.metrics import roc_auc_score

from rliac_data.errors import EvaluationError
from rliac_eval.stats import delong_covariance, delong_test
from rliac_eval.stats.delong import midranks


def test_midranks_share_ties() -> None:
    np.testing.assert_allclose(midranks(np.array([3.0, 1.0, 3.0, 2.0])), [3.5, 1.0, 3.5, 2.0])


def test_variance_by_hand() -> None:
    # positives 0.9, 0.6; negatives 0.7, 0.3. psi: 0.9 beats both, 0.6 beats 0.3 only.
    # AUC 3/4; placements V10 = [1, 1/2], V01 = [1/2, 1]; S10 = S01 = 1/8;
    # Var = S10 / 2 + S01 / 2 = 1/8.
    aucs, cov = delong_covariance([0.9, 0.6, 0.7, 0.3], [1, 1, 0, 0])
    assert aucs[0] == pytest.approx(0.75)
    assert cov[0, 0] == pytest.approx(0.125)


def test_aucs_equal_sklearn_with_ties() -> None:
    rng = np.random.default_rng(0)
    y = rng.random(200) < 0.3
    a = np.round(rng.normal(y * 1.0, 1.0), 1)  # rounded: many ties
    b = np.round(rng.normal(y * 0.5, 1.0), 1)
    aucs, cov = delong_covariance(np.vstack([a, b]), y)
    assert aucs[0] == pytest.approx(roc_auc_score(y, a), abs=1e-12)
    assert aucs[1] == pytest.approx(roc_auc_score(y, b), abs=1e-12)
    assert cov.shape == (2, 2) and np.all(np.linalg.eigvalsh(cov) >= -1e-15)
    test = delong_test(a, b, y)
    assert test.difference == pytest.approx(aucs[0] - aucs[1])
    assert 0.0 < test.p < 0.05  # a separates the classes twice as well as b on 200 units


def test_one_class_is_refused() -> None:
    with pytest.raises(EvaluationError, match="two positive and two negative"):
        delong_covariance([0.1, 0.2, 0.3], [1, 1, 1])
