"""Precision-recall, F-measure and MAE against sklearn and by hand."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from sklearn.metrics import precision_recall_curve

from rliac_eval.metrics import MAE, SaliencyMetrics, mae, max_f_measure, pr_curve, roc_auc


def test_pr_curve_equals_sklearn() -> None:
    rng = np.random.default_rng(0)
    target = rng.random((40, 50)) < 0.3
    pred = np.clip(target * 70 + rng.normal(100, 50, target.shape), 0, 255).astype(np.uint8)
    curve = pr_curve(pred, target)
    p, r, t = precision_recall_curve(target.ravel(), pred.ravel().astype(float))
    # sklearn: increasing thresholds and a final (precision 1, recall 0) point.
    np.testing.assert_allclose(curve.precision, p[:-1][::-1], atol=1e-12)
    np.testing.assert_allclose(curve.recall, r[:-1][::-1], atol=1e-12)
    np.testing.assert_allclose(curve.thresholds * 255, t[::-1], atol=1e-9)


def test_max_f_measure_by_hand() -> None:
    pred = np.array([255, 255, 128, 0], dtype=np.uint8)
    target = np.array([1, 0, 1, 0])
    # t = 1: P = 1/2, R = 1/2 -> F = 1/2. t = 128/255: P = 2/3, R = 1 -> F = 1.3*2/3/(0.2+1).
    f = max_f_measure(pred, target)
    assert f.value == pytest.approx(1.3 * (2 / 3) / (0.3 * 2 / 3 + 1))
    assert f.threshold == pytest.approx(128 / 255)
    assert f.beta2 == 0.3


def test_mae_by_hand_and_streaming_mean() -> None:
    pred = np.array([255, 0, 51, 255], dtype=np.uint8)
    target = np.array([1, 0, 1, 0])
    assert mae(pred, target) == pytest.approx((0 + 0 + (1 - 0.2) + 1) / 4)
    metric = MAE()
    metric.update(pred, target)
    metric.update(np.zeros(2, np.uint8), np.array([0, 0]))
    assert metric.compute() == pytest.approx(((1.8 / 4) + 0.0) / 2)
    rng = np.random.default_rng(1)
    f = rng.random(100)
    t = rng.random(100) < 0.5
    assert mae(f, t) == pytest.approx(np.abs(f - t).mean(), abs=1e-5)


def test_summary_combines_all() -> None:
    rng = np.random.default_rng(2)
    metric = SaliencyMetrics()
    preds, targets = [], []
    for _ in range(3):
        target = rng.random((20, 30)) < 0.3
        pred = np.clip(target * 60 + rng.normal(100, 50, target.shape), 0, 255).astype(np.uint8)
        metric.update(pred, target)
        preds.append(pred)
        targets.append(target)
    scores = metric.compute()
    assert scores.frames == 3
    assert scores.auc == pytest.approx(roc_auc(np.stack(preds), np.stack(targets)), abs=1e-12)
    assert scores.positives == int(np.stack(targets).sum())
    assert 0 < scores.mae < 1
    # One state (a histogram per frame) behind the ROC, the PR curve, the F-measure and the MAE.
    held = [v for v in vars(metric).values() if hasattr(v, "counts")]
    assert held == [metric.frames_state]
    stacked = (np.stack(preds), np.stack(targets))
    assert np.array_equal(scores.pr.precision, pr_curve(*stacked).precision)
    assert scores.f_measure == max_f_measure(*stacked)
    other = SaliencyMetrics()
    other.update(preds[0], targets[0])
    metric.merge(other)
    assert metric.compute().frames == 4


@settings(max_examples=50, deadline=None)
@given(arrays(np.uint8, st.integers(2, 80)), st.integers(0, 2**31 - 1))
@example(np.array([1, 1] + [0] * 19, np.uint8), 19)  # F = 13/38 at both codes 1 and 0
def test_property_f_measure_and_mae_brute_force(pred: np.ndarray, seed: int) -> None:
    target = np.random.default_rng(seed).random(pred.shape) < 0.4
    target[0] = True
    f_at = {}  # F-measure at each threshold of the map (codes 0..255)
    for t in np.unique(pred)[::-1]:
        hit = pred >= t
        tp = float((hit & target).sum())
        p, r = tp / hit.sum(), tp / target.sum()
        f_at[int(t)] = 0.0 if p + r == 0 else 1.3 * p * r / (0.3 * p + r)
    best = max(f_at.values())
    got = max_f_measure(pred, target)
    assert 0.0 <= got.value <= 1.0
    assert got.value == pytest.approx(best, abs=1e-12)
    # a threshold of the map that reaches the best F (thresholds tied in exact arithmetic, e.g.
    # F = 13/38 at two codes, differ in the last bit: either one is right)
    code = round(got.threshold * 255.0)
    assert got.threshold == pytest.approx(code / 255.0)
    assert f_at[code] == pytest.approx(best, abs=1e-12)
    assert mae(pred, target) == pytest.approx(np.abs(pred / 255.0 - target).mean(), abs=1e-12)
