"""Exact ROC against sklearn, hand-computed cases and properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from sklearn.metrics import roc_auc_score
from sklearn.metrics import roc_curve as sk_roc_curve

from rliac_data.errors import EvaluationError
from rliac_eval.metrics import ROC, FrameAUC, roc_auc, roc_curve


def _frames(
    seed: int, n: int = 5, shape: tuple[int, int] = (30, 40)
) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        target = rng.random(shape) < 0.3
        noise = rng.normal(0, 60, shape)
        pred = np.clip(target * 80 + 90 + noise, 0, 255).astype(np.uint8)
        out.append((pred, target))
    return out


def test_pooled_8bit_equals_sklearn() -> None:
    frames = _frames(0)
    roc = ROC()
    for pred, target in frames:
        roc.update(pred, target)
    curve = roc.compute()
    scores = np.concatenate([p.ravel() for p, _ in frames]).astype(np.float64)
    labels = np.concatenate([t.ravel() for _, t in frames])
    fpr, tpr, thr = sk_roc_curve(labels, scores, drop_intermediate=False)
    np.testing.assert_allclose(curve.fpr, fpr, atol=1e-12)
    np.testing.assert_allclose(curve.tpr, tpr, atol=1e-12)
    np.testing.assert_allclose(curve.thresholds[1:] * 255.0, thr[1:], atol=1e-9)
    assert curve.thresholds[0] == np.inf
    assert abs(curve.auc - roc_auc_score(labels, scores)) < 1e-9


def test_16bit_equals_sklearn_with_mask() -> None:
    rng = np.random.default_rng(1)
    target = rng.random((50, 60)) < 0.2
    pred = (rng.random((50, 60)) * 65535).astype(np.uint16)
    pred[target] = np.minimum(pred[target].astype(np.int64) + 20000, 65535).astype(np.uint16)
    mask = rng.random((50, 60)) < 0.8
    auc = roc_auc(pred, target, mask)
    ref = roc_auc_score(target[mask], pred[mask].astype(np.float64))
    assert abs(auc - ref) < 1e-9


def test_hand_computed_case() -> None:
    # scores 0.9 (pos), 0.8 (neg), 0.7 (pos), 0.1 (neg): AUC = 3/4.
    pred = np.array([230, 204, 179, 26], dtype=np.uint8)
    target = np.array([1, 0, 1, 0])
    curve = roc_curve(pred, target)
    np.testing.assert_allclose(curve.tpr, [0, 0.5, 0.5, 1, 1])
    np.testing.assert_allclose(curve.fpr, [0, 0, 0.5, 0.5, 1])
    assert curve.auc == pytest.approx(0.75)


def test_ties_give_diagonal_segment() -> None:
    pred = np.full(4, 100, dtype=np.uint8)
    curve = roc_curve(pred, np.array([1, 0, 1, 0]))
    assert curve.auc == pytest.approx(0.5)
    assert len(curve.fpr) == 2


def test_mixed_bit_depths_are_one_scale() -> None:
    frames = _frames(2, n=2)
    a = ROC()
    a.update(frames[0][0], frames[0][1])
    a.update(frames[1][0].astype(np.uint16) * 257, frames[1][1])
    b = ROC()
    for pred, target in frames:
        b.update(pred, target)
    assert a.compute().auc == pytest.approx(b.compute().auc, abs=1e-12)


def test_float_maps_quantised_to_16_bit() -> None:
    rng = np.random.default_rng(3)
    target = rng.random(2000) < 0.4
    pred = np.clip(rng.random(2000) * 0.5 + target * 0.3, 0, 1)
    ref = roc_auc_score(target, np.rint(pred * 65535))
    assert roc_auc(pred, target) == pytest.approx(ref, abs=1e-12)
    assert roc_auc(pred.astype(np.float32), target) == pytest.approx(
        roc_auc_score(target, pred), abs=1e-3
    )


def test_reset_and_merge() -> None:
    frames = _frames(4, n=4)
    whole = ROC()
    for p, t in frames:
        whole.update(p, t)
    left, right = ROC(), ROC()
    for p, t in frames[:2]:
        left.update(p, t)
    for p, t in frames[2:]:
        right.update(p, t)
    left.merge(right)
    np.testing.assert_array_equal(left.compute().tpr, whole.compute().tpr)
    whole.reset()
    with pytest.raises(EvaluationError, match="at least one update"):
        whole.compute()


def test_frame_auc_mean_and_single_class_frames() -> None:
    frames = _frames(5, n=3)
    metric = FrameAUC()
    for p, t in frames:
        metric.update(p, t)
    metric.update(frames[0][0], np.zeros_like(frames[0][1]))
    expected = np.mean([roc_auc_score(t.ravel(), p.ravel()) for p, t in frames])
    assert metric.compute() == pytest.approx(expected, abs=1e-12)
    assert metric.skipped == 1


def test_errors() -> None:
    with pytest.raises(EvaluationError, match="NaN"):
        roc_auc(np.array([0.1, np.nan]), np.array([1, 0]))
    with pytest.raises(EvaluationError, match=r"in \[0, 1\]"):
        roc_auc(np.array([0.1, 1.5]), np.array([1, 0]))
    with pytest.raises(EvaluationError, match="binary"):
        roc_auc(np.array([1, 2], dtype=np.uint8), np.array([255, 0]))
    with pytest.raises(EvaluationError, match="both salient"):
        roc_auc(np.array([1, 2], dtype=np.uint8), np.array([1, 1]))
    with pytest.raises(EvaluationError, match="shape"):
        roc_auc(np.zeros((2, 3), np.uint8), np.zeros((3, 2), bool))


_maps = arrays(np.uint8, st.integers(4, 60))


@settings(max_examples=60, deadline=None)
@given(_maps, st.integers(0, 2**31 - 1))
def test_property_auc_bounds_and_sklearn(pred: np.ndarray, seed: int) -> None:
    target = np.random.default_rng(seed).random(pred.shape) < 0.5
    if target.all() or not target.any():
        target[0] = not target[0]
    auc = roc_auc(pred, target)
    assert 0.0 <= auc <= 1.0
    assert abs(auc - roc_auc_score(target, pred.astype(float))) < 1e-9


@settings(max_examples=40, deadline=None)
@given(_maps, st.integers(0, 2**31 - 1))
def test_property_monotone_transform_invariance(pred: np.ndarray, seed: int) -> None:
    target = np.random.default_rng(seed).random(pred.shape) < 0.5
    target[0], target[-1] = True, False
    # A strictly increasing map of 0..255 into 16 bits keeps the order of pixels.
    lut = np.cumsum(np.random.default_rng(seed).integers(1, 200, 256)).astype(np.uint16)
    assert roc_auc(lut[pred], target) == pytest.approx(roc_auc(pred, target), abs=1e-12)
    assert roc_auc(pred.astype(np.float64) / 255.0, target) == pytest.approx(
        roc_auc(pred, target), abs=1e-12
    )


@settings(max_examples=40, deadline=None)
@given(_maps, st.integers(0, 2**31 - 1))
def test_property_ignored_pixels_do_not_count(pred: np.ndarray, seed: int) -> None:
    rng = np.random.default_rng(seed)
    target = rng.random(pred.shape) < 0.5
    mask = rng.random(pred.shape) < 0.7
    target[0], target[1], mask[0], mask[1] = True, False, True, True
    scrambled = pred.copy()
    scrambled[~mask] = rng.integers(0, 256, int((~mask).sum()), dtype=np.uint8)
    assert roc_auc(scrambled, target, mask) == roc_auc(pred[mask], target[mask])


def test_histogram_exact_beyond_float32_counts() -> None:
    from rliac_eval.metrics.counts import histogram

    n = (1 << 24) + 3  # one bin holding more than float32 counts exactly
    codes = np.zeros(n, np.uint8)
    codes[:2] = 7
    labels = np.zeros(n, np.uint8)
    labels[0] = 1
    labels[-1] = 2
    counts = histogram(codes, labels, 256)
    assert counts[0, 0] == n - 3 and counts[0, 7] == 1 and counts[1, 7] == 1
    assert counts.sum() == n - 1


@given(
    st.integers(1, 3000),
    st.sampled_from([np.uint8, np.uint16]),
    st.integers(0, 2**31 - 1),
)
def test_histogram_equals_bincount(n: int, dtype: type, seed: int) -> None:
    """Counts per code and label, labels 2 and above ignored, against numpy's bincount."""
    from rliac_eval.metrics.counts import BINS_8BIT, BINS_16BIT, histogram

    rng = np.random.default_rng(seed)
    n_bins = BINS_8BIT if dtype == np.uint8 else BINS_16BIT
    codes = rng.integers(0, n_bins, n).astype(dtype)
    codes[: n // 2] = codes[0]  # a run of one code
    labels = rng.integers(0, 5, n).astype(np.uint8)  # 3 and 4 are ignored like 2
    counts = histogram(codes.reshape(1, -1), labels.reshape(1, -1), n_bins)
    for label in (0, 1):
        expected = np.bincount(codes[labels == label], minlength=n_bins)
        np.testing.assert_array_equal(counts[label], expected)


def test_histogram_refuses_codes_beyond_its_bins() -> None:
    from rliac_eval.metrics.counts import histogram

    with pytest.raises(EvaluationError, match="uint16 for 65536"):
        histogram(np.zeros(4, np.uint16), np.zeros(4, np.uint8), 256)
