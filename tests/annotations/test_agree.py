"""Agreement of two annotators: IoU by brute force, kappa against scikit-learn, boundary F by hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sklearn.metrics import cohen_kappa_score

from rliac_data.annotations.agree import agree, boundary_f, counts
from rliac_data.annotations.file import AnnotationFile, DatasetRef, FrameAnnotation
from rliac_data.errors import DatasetError


def _noisy(seed: int, h: int = 48, w: int = 64) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    a = np.where(rng.random((h, w)) < 0.3, 255, 0).astype(np.uint8)
    b = a.copy()
    flip = rng.random((h, w)) < 0.1
    b[flip] = 255 - b[flip]
    a[rng.random((h, w)) < 0.05] = 128
    b[rng.random((h, w)) < 0.05] = 128
    return a, b


def test_iou_and_kappa_match_brute_force_and_sklearn() -> None:
    for seed in range(5):
        a, b = _noisy(seed)
        c = counts(a, b)
        scored = (a != 128) & (b != 128)
        sa, sb = a[scored] == 255, b[scored] == 255
        assert c.iou == pytest.approx((sa & sb).sum() / (sa | sb).sum())
        assert c.kappa == pytest.approx(cohen_kappa_score(sa, sb))


def test_boundary_f_by_hand() -> None:
    a = np.zeros((40, 40), np.uint8)
    a[10:20, 10:20] = 255
    assert boundary_f(a, a) == 1.0
    b = np.zeros_like(a)
    b[10:20, 12:22] = 255  # shifted 2 px
    assert boundary_f(a, b, tolerance_px=2) == 1.0
    # 1 px tolerance, a's 36 boundary pixels against b's: its left column
    # (x=10, 10 px) is 2 px from b's (x=12); of its right column (x=19) only the
    # two ends touch b's top and bottom rows, 6 are 2 px from b's right column
    # (x=21); the rest lies on b's boundary or 1 px from it. b against a alike.
    precision = recall = (36 - 10 - 6) / 36
    f = 2 * precision * recall / (precision + recall)
    assert boundary_f(a, b, tolerance_px=1) == pytest.approx(f)
    assert boundary_f(a, np.zeros_like(a)) == 0.0
    assert boundary_f(np.zeros_like(a), np.zeros_like(a)) == 1.0


def _file(masks: dict[str, np.ndarray], name: str = "small") -> AnnotationFile:
    ann = AnnotationFile(DatasetRef(name, 64, 48))
    for n, m in masks.items():
        ann.put(FrameAnnotation(n).with_mask(m, status="done", who="x"))
    return ann


def test_files_agree_per_frame_and_overall(tmp_path: Path) -> None:
    (a0, b0), (a1, b1) = _noisy(0), _noisy(1)
    fa = _file({"s/s_0": a0, "s/s_1": a1, "s/s_2": a0})
    fb = _file({"s/s_0": b0, "s/s_1": b1})
    fb.put(FrameAnnotation("s/s_3"))  # todo in B: not compared
    fa.save(tmp_path / "a.json")
    fb.save(tmp_path / "b.json")
    result = agree(tmp_path / "a.json", tmp_path / "b.json")
    assert [f.name for f in result.frames] == ["s/s_0", "s/s_1"] and result.only_a == ("s/s_2",)
    pooled_a = np.concatenate([a0.ravel(), a1.ravel()])
    pooled_b = np.concatenate([b0.ravel(), b1.ravel()])
    scored = (pooled_a != 128) & (pooled_b != 128)
    assert result.kappa == pytest.approx(cohen_kappa_score(pooled_a[scored], pooled_b[scored]))
    assert result.frames[0].kappa == pytest.approx(counts(a0, b0).kappa)
    assert result.boundary_f == pytest.approx(np.mean([f.boundary_f for f in result.frames]))
    with pytest.raises(DatasetError, match="two datasets"):
        agree(fa, _file({"s/s_0": a0}, name="other"))
    with pytest.raises(DatasetError, match="no frame holds a mask in both"):
        agree(fa, _file({"s/s_9": a0}))
