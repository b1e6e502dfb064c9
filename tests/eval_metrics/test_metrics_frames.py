"""One histogram per frame behind every saliency figure, against sklearn."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.metrics import roc_auc_score
from sklearn.metrics import roc_curve as sk_roc_curve

from rliac_data.errors import EvaluationError
from rliac_eval.metrics import SaliencyMetrics, max_f_measure
from rliac_eval.metrics.counts import histogram_of
from rliac_eval.metrics.frames import FrameCounts, auc_rows, frame_auc, frame_mae, max_f_rows


def _frames(n: int, seed: int = 0, dtype: type = np.uint8) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    top = 255 if dtype == np.uint8 else 65535
    out = []
    for _ in range(n):
        target = rng.random((12, 16)) < rng.uniform(0.1, 0.5)
        noise = rng.normal(0.4, 0.25, target.shape) + 0.3 * target
        out.append((np.clip(noise * top, 0, top).astype(dtype), target))
    return out


def test_one_state_pooled_and_per_frame_equal_sklearn() -> None:
    frames = _frames(7)
    metric = SaliencyMetrics()
    for k, (pred, target) in enumerate(frames):
        metric.update(pred, target, frame=f"f{k}")
    scores = metric.compute()
    preds = np.concatenate([p.ravel() for p, _ in frames]).astype(float)
    targets = np.concatenate([t.ravel() for _, t in frames])
    assert scores.auc == pytest.approx(roc_auc_score(targets, preds), abs=1e-12)
    fpr, tpr, _ = sk_roc_curve(targets, preds, drop_intermediate=False)
    np.testing.assert_allclose(scores.roc.fpr, fpr, atol=1e-12)
    np.testing.assert_allclose(scores.roc.tpr, tpr, atol=1e-12)
    per_frame = [roc_auc_score(t.ravel(), p.ravel().astype(float)) for p, t in frames]
    assert scores.mean_frame_auc == pytest.approx(np.mean(per_frame), abs=1e-12)
    assert scores.mae == pytest.approx(
        np.mean([np.abs(p / 255.0 - t).mean() for p, t in frames]), abs=1e-12
    )
    # the state is one list of histograms: no second copy for PR
    assert len(metric.frames_state) == 7
    assert metric.frames_state.frame_names() == [f"f{k}" for k in range(7)]


def test_row_functions_equal_one_shot_metrics() -> None:
    frames = _frames(5, seed=3)
    stacked = np.stack([histogram_of(p, t) for p, t in frames]).astype(float)
    aucs = frame_auc(stacked)
    for (p, t), auc in zip(frames, aucs, strict=True):
        assert auc == pytest.approx(roc_auc_score(t.ravel(), p.ravel()), abs=1e-12)
    f = max_f_rows(stacked, 0.3)
    for (p, t), value in zip(frames, f, strict=True):
        assert value == pytest.approx(max_f_measure(p, t).value, abs=1e-12)
    np.testing.assert_allclose(
        frame_mae(stacked), [np.abs(p / 255.0 - t).mean() for p, t in frames], atol=1e-12
    )
    # a weighted sum of frames (a bootstrap resample) is the pooled histogram of repeated frames
    weights = np.array([2, 0, 1, 3, 0])
    repeated = [fr for fr, w in zip(frames, weights, strict=True) for _ in range(w)]
    preds = np.concatenate([p.ravel() for p, _ in repeated]).astype(float)
    targets = np.concatenate([t.ravel() for _, t in repeated])
    pooled = np.tensordot(weights, stacked, axes=1)[None]
    assert auc_rows(pooled)[0] == pytest.approx(roc_auc_score(targets, preds), abs=1e-12)


def test_single_class_frame_has_no_auc() -> None:
    counts = np.zeros((1, 2, 256))
    counts[0, 0, 10] = 5
    assert np.isnan(auc_rows(counts)[0])
    assert np.isnan(max_f_rows(counts, 0.3)[0])


def test_sixteen_bit_frames_mix_with_eight_bit_exactly() -> None:
    eight = _frames(3, seed=5)
    sixteen = _frames(2, seed=6, dtype=np.uint16)
    state = FrameCounts()
    for p, t in [*eight, *sixteen]:
        state.update(p, t)
    assert state.n_bins == 65536
    assert state.counts[0].shape == (2, 256) and state.counts[0].dtype == np.int32
    assert state.counts[3].shape == (2, 65536)
    preds = np.concatenate(
        [p.ravel().astype(float) * 257 for p, _ in eight]
        + [p.ravel().astype(float) for p, _ in sixteen]
    )
    targets = np.concatenate([t.ravel() for _, t in [*eight, *sixteen]])
    assert auc_rows(state.pooled()[None].astype(float))[0] == pytest.approx(
        roc_auc_score(targets, preds), abs=1e-12
    )
    compact, codes = state.compact()
    assert compact.shape == (5, 2, len(codes)) and len(codes) <= targets.size
    assert compact.sum() == targets.size
    assert auc_rows(compact.sum(axis=0)[None].astype(float))[0] == pytest.approx(
        roc_auc_score(targets, preds), abs=1e-12
    )


def test_merge_keeps_names_and_duplicates_are_refused() -> None:
    a, b = FrameCounts(), FrameCounts()
    (p, t), (q, u) = _frames(2)
    a.update(p, t, frame="x")
    b.update(q, u, frame="y")
    a.merge(b)
    assert a.frame_names() == ["x", "y"]
    a.update(p, t, frame="x")
    with pytest.raises(EvaluationError, match="'x' was added 2 times"):
        a.frame_names()
    with pytest.raises(EvaluationError, match="at least one update"):
        FrameCounts().pooled()
    with pytest.raises(EvaluationError, match=r"\(2, 256\)"):
        FrameCounts().update_counts(np.zeros((3, 256)))
