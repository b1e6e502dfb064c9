"""The paired frame bootstrap: resamples are pooled evaluations of drawn frames; DeLong agrees."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sklearn.metrics import roc_auc_score

from rliac_data.errors import EvaluationError
from rliac_eval.metrics import ProposalMetrics, SaliencyMetrics, max_f_measure
from rliac_eval.stats import (
    boxes_sample,
    delong_test,
    frame_bootstrap,
    resample_weights,
    saliency_sample,
)
from rliac_eval.stats.bootstrap import bootstrap_p, resampled


def _maps(n: int, shift: float, seed: int) -> list[tuple[str, np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        target = rng.random((8, 10)) < rng.uniform(0.2, 0.5)
        score = rng.normal(0.4, 0.2, target.shape) + shift * target + rng.normal(0, 0.1)
        out.append((f"f{k:03d}", np.clip(score * 255, 0, 255).astype(np.uint8), target))
    return out


def _metrics(frames: list[tuple[str, np.ndarray, np.ndarray]]) -> SaliencyMetrics:
    m = SaliencyMetrics()
    for name, pred, target in frames:
        m.update(pred, target, frame=name)
    return m


def test_weights_are_seeded_draws_with_replacement() -> None:
    w = resample_weights(7, 50, seed=3)
    assert w.shape == (50, 7)
    np.testing.assert_array_equal(w.sum(axis=1), 7)
    np.testing.assert_array_equal(w, resample_weights(7, 50, seed=3))
    assert not np.array_equal(w, resample_weights(7, 50, seed=4))
    with pytest.raises(EvaluationError, match="at least one frame"):
        resample_weights(0, 10, 0)


def test_a_resample_is_the_pooled_evaluation_of_its_frames() -> None:
    frames = _maps(12, 0.3, seed=0)
    metric = _metrics(frames)
    sample = saliency_sample(metric)
    scores = metric.compute()
    point = sample.estimate()
    assert point["auc"] == pytest.approx(scores.auc, abs=1e-12)
    assert point["max_f"] == pytest.approx(scores.f_measure.value, abs=1e-12)
    assert point["mae"] == pytest.approx(scores.mae, abs=1e-12)
    names = sorted(sample.names)
    w = resample_weights(len(names), 5, seed=1)
    got = resampled(sample, names, w)
    by_name = {n: (p, t) for n, p, t in frames}
    for r in range(5):
        drawn = [by_name[n] for n, k in zip(names, w[r].astype(int), strict=True) for _ in range(k)]
        preds = np.concatenate([p.ravel() for p, _ in drawn])
        targets = np.concatenate([t.ravel() for _, t in drawn])
        assert got["auc"][r] == pytest.approx(roc_auc_score(targets, preds), abs=1e-12)
        assert got["max_f"][r] == pytest.approx(max_f_measure(preds, targets).value, abs=1e-12)
        mae = np.mean([np.abs(p / 255.0 - t).mean() for p, t in drawn])
        assert got["mae"][r] == pytest.approx(mae, abs=1e-12)


def test_paired_on_shared_frames_with_the_same_resamples() -> None:
    good, poor = _maps(30, 0.4, seed=1), _maps(30, 0.1, seed=2)
    poor = [(n, p, t) for (n, _, t), (_, p, _) in zip(good, poor, strict=True)]  # same truth
    partial = poor[5:]  # a method missing 5 frames
    boot = frame_bootstrap(
        {
            "good": saliency_sample(_metrics(good)),
            "poor": saliency_sample(_metrics(poor)),
            "partial": saliency_sample(_metrics(partial)),
        },
        resamples=400,
        seed=7,
    )
    assert boot.intervals["good"]["auc"].n == 30
    assert boot.intervals["partial"]["auc"].n == 25
    for m in ("good", "poor"):
        iv = boot.intervals[m]["auc"]
        assert iv.low <= iv.estimate <= iv.high and iv.resamples == 400 and iv.seed == 7
    d = boot.difference("good", "poor", "auc")
    assert d is not None and d.n == 30
    assert d.low > 0 and d.p == pytest.approx(2 / 401) == d.p_min  # every resample favours good
    shared = boot.difference("good", "partial", "auc")
    assert shared is not None and shared.n == 25
    assert boot.difference("partial", "good", "auc").estimate == pytest.approx(-shared.estimate)
    # the same frames, the same draws: a method against itself differs by exactly 0 everywhere
    twin = frame_bootstrap(
        {"a": saliency_sample(_metrics(good)), "b": saliency_sample(_metrics(good))}, resamples=50
    )
    same = twin.difference("a", "b", "auc")
    assert same is not None and same.estimate == 0 and same.low == same.high == 0
    assert same.p == 1.0


def test_bootstrap_p_by_hand() -> None:
    # 9 resamples: 2 at or below 0 -> p = 2 * (1 + 2) / 10
    d = np.array([-0.1, 0.0, 0.2, 0.3, 0.1, 0.4, 0.5, 0.6, 0.7])
    assert bootstrap_p(d) == pytest.approx(0.6)


def test_agrees_with_delong_on_independent_units() -> None:
    # one pixel a frame: units are independent, where DeLong's test applies
    rng = np.random.default_rng(11)
    n = 400
    y = rng.random(n) < 0.4
    shared = rng.normal(0, 1, n)  # both methods see the same pixel: correlated scores
    a = shared + 1.0 * y + rng.normal(0, 0.7, n)
    b = shared + 0.7 * y + rng.normal(0, 0.7, n)
    to8 = lambda s: np.clip((s + 4) / 9 * 255, 0, 255).astype(np.uint8)  # noqa: E731
    a8, b8 = to8(a), to8(b)
    samples = {}
    for name, s in (("a", a8), ("b", b8)):
        m = SaliencyMetrics()
        for k in range(n):
            m.update(s[k : k + 1], y[k : k + 1], frame=f"p{k}")
        samples[name] = saliency_sample(m)
    boot = frame_bootstrap(samples, resamples=2000, seed=0)
    ref = delong_test(a8.astype(float), b8.astype(float), y)
    d = boot.difference("a", "b", "auc")
    assert d is not None
    assert d.estimate == pytest.approx(ref.difference, abs=1e-12)
    # the percentile interval's half width against DeLong's 1.96 standard errors
    assert (d.high - d.low) / 2 == pytest.approx(1.96 * ref.se, rel=0.15)
    assert d.p == pytest.approx(ref.p, rel=0.5, abs=0.01)
    iv = boot.intervals["a"]["auc"]
    assert iv.estimate == pytest.approx(ref.auc_a, abs=1e-12)


def test_boxes_sample_matches_the_pooled_metrics() -> None:
    rng = np.random.default_rng(5)
    metric = ProposalMetrics(max_proposals=100)
    for k in range(20):
        gt = rng.uniform(0, 80, (int(rng.integers(1, 4)), 2))
        gt = np.hstack([gt, gt + rng.uniform(10, 40, gt.shape)])
        props = rng.uniform(0, 100, (120, 2))
        props = np.hstack([props, props + rng.uniform(10, 40, props.shape)])
        metric.update(props, gt, frame=f"f{k}")
    scores = metric.compute()
    sample = boxes_sample(metric)
    point = sample.estimate()
    assert point["dr_auc"] == pytest.approx(scores.auc, abs=1e-12)
    assert point["dr_100"] == pytest.approx(scores.at(100), abs=1e-12)
    assert point["dr_10"] == pytest.approx(scores.at(10), abs=1e-12)
    boot = frame_bootstrap({"set": sample}, resamples=300)
    iv = boot.intervals["set"]["dr_auc"]
    assert iv.low <= iv.estimate <= iv.high and iv.n == 20


def test_bad_level_is_refused() -> None:
    with pytest.raises(EvaluationError, match="confidence level"):
        frame_bootstrap({}, level=1.5)


def test_frames_file_round_trip(tmp_path: Path) -> None:
    from rliac_eval.stats import FrameSample

    sample = saliency_sample(_metrics(_maps(6, 0.3, seed=4)))
    path = sample.save(tmp_path / "x.frames.npz")
    back = FrameSample.load(path)
    assert back.names == sample.names and back.kind == "saliency"
    np.testing.assert_array_equal(back.columns, sample.columns)
    assert back.estimate() == sample.estimate()
    (tmp_path / "bad.npz").write_bytes(b"nope")
    with pytest.raises(EvaluationError, match="not a frames file"):
        FrameSample.load(tmp_path / "bad.npz")
    with pytest.raises(EvaluationError, match="no such frames file"):
        FrameSample.load(tmp_path / "missing.npz")
