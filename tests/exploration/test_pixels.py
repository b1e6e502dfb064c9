from __future__ import annotations

import numpy as np
import pytest

from rliac_data.errors import EvaluationError
from rliac_data.frame import Frame
from rliac_eval.exploration.pixels import PixelCache, build_pixel_cache, frame_pixels


def frame(name: str, seg: np.ndarray | None, gt: np.ndarray | None) -> Frame:
    rgb = np.zeros((8, 8, 3), dtype=np.uint8)
    rgb[:, :, 0] = np.arange(8)[None, :] * 30
    return Frame(name, 0, rgb, np.zeros((8, 8), np.uint16), gt_saliency=gt, segmentation=seg)


def features(f: Frame) -> np.ndarray:
    return f.rgb[::2, ::2].astype(np.float32)  # 4x4x3 at stride 2


def test_labels_come_from_segmentation_or_ground_truth(tmp_path) -> None:  # type: ignore[no-untyped-def]
    seg = np.full((8, 8), 75, np.uint8)
    seg[:, :4] = 0
    seg[:, 4:6] = 255
    gt = np.full((8, 8), 128, np.uint8)
    gt[:4] = 255
    gt[4:] = 0
    frames = [frame("a/0", seg, None), frame("a/1", None, gt)]
    cache = build_pixel_cache(frames, ["a/1"], feature_fn=features, max_pixels=20, seed=0)
    x0, y0 = cache.samples(0)
    assert y0.size == 12 and y0.sum() == 4  # cols 0-1 not salient (8 cells), col 2 salient (4)
    assert set(np.unique(x0[:, 0])) == {0.0, 60.0, 120.0}  # the 75-labelled column 3 is unused
    assert (x0[y0, 0] == 120.0).all()
    _, y1 = cache.samples(1)
    assert y1.size == 16 and y1.sum() == 8
    cache.save(tmp_path / "p.npz")
    back = PixelCache.load(tmp_path / "p.npz")
    assert back.frame_names == cache.frame_names
    assert np.array_equal(back.features, cache.features) and np.array_equal(
        back.labels, cache.labels
    )


def test_kept_pixels_are_a_random_order_subset() -> None:
    feats = np.arange(100, dtype=np.float32).reshape(10, 10, 1)
    labels = np.zeros((10, 10), np.int8)
    x, y = frame_pixels(feats, labels, 30, np.random.default_rng(0))
    assert (y == 0).all() and len(set(x[:, 0])) == 30
    assert not (np.diff(x[:, 0]) > 0).all()  # not in raster order: a prefix is not the top rows
    x, y = frame_pixels(feats, labels, 200, np.random.default_rng(0))
    assert (y[100:] == -1).all() and sorted(x[:100, 0]) == list(range(100))


def test_missing_inputs_name_the_frame() -> None:
    with pytest.raises(EvaluationError, match="a/0"):
        build_pixel_cache([frame("a/0", None, None)], [], feature_fn=features)
    with pytest.raises(EvaluationError, match="ground-truth"):
        build_pixel_cache([frame("a/0", None, None)], ["a/0"], feature_fn=features)
