"""The incremental learner: learning, error, sampling, save/load, registered methods."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rliac_data.errors import EvaluationError
from rliac_data.frame import Frame
from rliac_data.schema import NOT_SALIENT, SALIENT, UNAVAILABLE, UNDETERMINED
from rliac_eval.isl.forest import OnlineForest
from rliac_eval.isl.learner import (
    MODEL_VERSION,
    IncrementalSaliencyLearner,
    ModelFileError,
)
from rliac_eval.methods import get_method
from rliac_eval.metrics import f1_error


def test_error_scores_only_the_labelled_pixels() -> None:
    labels = np.array([[SALIENT, SALIENT, NOT_SALIENT, NOT_SALIENT, UNDETERMINED, UNAVAILABLE]])
    frame = Frame("room/probe", 0, np.zeros((1, 6, 3), np.uint8))
    learner = IncrementalSaliencyLearner("make3d")
    predictions = {
        # tp=1, fn=1, fp=1 (ignored labels do not count): F1 = 2/(2+1+1) = 0.5
        0.5: np.array([[0.9, 0.2, 0.6, 0.1, 1.0, 1.0]], np.float32),
        0.0: np.where(labels == SALIENT, 1.0, 0.0),
        1.0: np.zeros((1, 6)),
    }
    for expected, saliency in predictions.items():
        learner.predict = lambda _frame, s=saliency: s  # type: ignore[method-assign]
        assert learner.error(frame, labels) == pytest.approx(expected)
    nothing = np.full((1, 6), NOT_SALIENT, np.uint8)
    assert learner.error(frame, nothing) == 0.0  # nothing to find, nothing found
    with pytest.raises(EvaluationError, match="room/probe: expected labels of"):
        learner.error(frame, np.zeros((2, 2), np.uint8))


def mean_error(learner: IncrementalSaliencyLearner, frames: list[Frame]) -> float:
    return float(np.mean([learner.error(f) for f in frames]))


def test_learner_learns_a_tiny_sequence(frames: list[Frame], held_out: list[Frame]) -> None:
    learner = IncrementalSaliencyLearner("make3d", seed=0)
    assert not learner.is_fitted
    np.testing.assert_array_equal(learner.predict(held_out[0]), 0.0)
    assert mean_error(learner, held_out) == 1.0
    errors = []
    for i, frame in enumerate(frames[:12]):
        n = learner.observe(frame)
        assert n > 500  # labelled cells of a 40x30 map
        learner.update()
        if i in (0, 11):
            errors.append(mean_error(learner, held_out))
    assert learner.forest.n_samples_ == 12 * 500
    assert errors[1] < errors[0] < 1.0
    assert errors[1] < 0.5
    smap = learner.predict(held_out[0])
    assert smap.shape == (120, 160) and smap.dtype == np.float32
    assert smap.min() >= 0.0 and smap.max() <= 1.0
    # distractor: the wall poster is not salient in the segmentation, so it is learnt as such
    gt = held_out[0].segmentation
    assert smap[gt == SALIENT].mean() > 0.5 > smap[:30].mean()


def test_observe_queues_until_update(frames: list[Frame]) -> None:
    learner = IncrementalSaliencyLearner("make3d", seed=0)
    learner.observe(frames[0])
    learner.observe(frames[1])
    assert learner.forest.n_samples_ == 0
    learner.update()
    assert learner.forest.n_samples_ == 1000  # 500 per frame, not 500 of both
    assert learner.forest.n_updates_ == 1
    assert learner.n_observed_ == 2


def test_explicit_labels_and_segmenter(frames: list[Frame]) -> None:
    frame = frames[0]
    bare = Frame(frame.name, frame.stamp_ns, frame.rgb, frame.depth_mm)
    calls = []

    def segmenter(depth_mm: np.ndarray) -> np.ndarray:
        calls.append(depth_mm.shape)
        return frame.segmentation  # type: ignore[return-value]

    learner = IncrementalSaliencyLearner("make3d", segmenter=segmenter)
    learner.observe(bare)
    assert calls == [(120, 160)]
    learner.update()
    seg = frame.segmentation
    assert seg is not None
    observed = (seg == SALIENT) | (seg == NOT_SALIENT)
    expected = f1_error(seg[observed] == SALIENT, learner.predict(bare)[observed] >= 0.5)
    assert learner.error(bare) == expected
    assert calls == [(120, 160)]  # the error reuses the cached segmentation
    with pytest.raises(EvaluationError, match="labels of"):
        learner.observe(bare, labels=np.zeros((3, 3), np.uint8))


def test_reference_variant_grid_and_mean_rule(frames: list[Frame]) -> None:
    learner = IncrementalSaliencyLearner("make3d", OnlineForest(variant="reference"))
    assert learner.sampling == "grid" and learner.superpixels.rule == "mean"
    n_labelled = learner.observe(frames[0])
    learner.update()
    assert n_labelled <= 400  # a 20x20 grid
    assert learner.forest.n_samples_ == n_labelled
    assert len(learner.forest.fitted_trees_) == 1
    assert learner.predict(frames[1]).shape == (120, 160)


def test_save_load_round_trip(tmp_path: Path, frames: list[Frame], held_out: list[Frame]) -> None:
    learner = IncrementalSaliencyLearner("make3d", seed=4)
    for frame in frames[:4]:
        learner.observe(frame)
        learner.update()
    path = learner.save(tmp_path / "isl")
    assert path.name == "isl.npz"
    again = IncrementalSaliencyLearner.load(path)
    np.testing.assert_array_equal(again.predict(held_out[0]), learner.predict(held_out[0]))
    assert again.n_observed_ == 4
    # both continue identically (dataset and random state were saved)
    for lrn in (learner, again):
        lrn.observe(frames[5])
        lrn.update()
    np.testing.assert_array_equal(again.predict(held_out[1]), learner.predict(held_out[1]))
    method = get_method("isl", model=str(path))
    np.testing.assert_array_equal(
        method.predict(held_out[0]), IncrementalSaliencyLearner.load(path).predict(held_out[0])
    )


def test_load_errors(tmp_path: Path) -> None:
    learner = IncrementalSaliencyLearner("make3d")
    path = learner.save(tmp_path / "m.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays.pop("meta")))
    meta["version"] = MODEL_VERSION + 1
    newer = tmp_path / "newer.npz"
    np.savez(newer, meta=np.array(json.dumps(meta)), **arrays)
    with pytest.raises(ModelFileError, match=f"format version {MODEL_VERSION + 1}"):
        IncrementalSaliencyLearner.load(newer)
    other = tmp_path / "other.npz"
    np.savez(other, x=np.zeros(3))
    with pytest.raises(ModelFileError, match="not an ISL model"):
        IncrementalSaliencyLearner.load(other)
    with pytest.raises(ModelFileError, match="does not exist"):
        IncrementalSaliencyLearner.load(tmp_path / "missing.npz")
    assert isinstance(ModelFileError("x"), EvaluationError)


def test_other_frame_sizes(make_scene: Any) -> None:
    learner = IncrementalSaliencyLearner("make3d")
    small = make_scene(1, width=96, height=72)
    learner.observe(small)
    learner.update()
    assert learner.predict(small).shape == (72, 96)


def test_cnn_learner_round_trip(make_scene: Any, tmp_path: Path) -> None:
    import torch

    from rliac_eval.isl.features.cnn import CNNFeatures, build_googlenet_cam

    torch.manual_seed(0)
    weights = tmp_path / "cam.pt"
    torch.save(build_googlenet_cam().state_dict(), weights)
    learner = IncrementalSaliencyLearner(CNNFeatures(weights=weights), seed=1)
    train = [make_scene(i, width=128, height=96) for i in range(3)]
    for frame in train:
        assert learner.observe(frame) > 0
        learner.update()
    assert learner.forest.n_features_in_ == 1024
    test = make_scene(50, width=128, height=96)
    smap = learner.predict(test)
    assert smap.shape == (96, 128)
    path = learner.save(tmp_path / "cnn.npz")
    moved = tmp_path / "moved.pt"
    weights.rename(moved)
    again = IncrementalSaliencyLearner.load(path, feature_overrides={"weights": str(moved)})
    np.testing.assert_array_equal(again.predict(test), smap)
    with pytest.raises(EvaluationError, match="does not exist"):
        IncrementalSaliencyLearner.load(path).predict(test)
