"""SCscore re-ranking: integral-image means against numpy, and the paper's and reference rules by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rliac_data.errors import EvaluationError
from rliac_eval.boxes import IntegralMap, Proposals, Reranker
from rliac_eval.boxes.rerank import nms_in_rank_order, unit_map


def slow_mean(smap: np.ndarray, box: np.ndarray) -> float:
    """Mean over the pixels a box touches (floor / ceil, clipped), by slicing."""
    h, w = smap.shape
    if box[2] <= box[0] or box[3] <= box[1]:
        return 0.0
    x0, y0 = max(0, math.floor(box[0])), max(0, math.floor(box[1]))
    x1, y1 = min(w, math.ceil(box[2])), min(h, math.ceil(box[3]))
    if x1 <= x0 or y1 <= y0:
        return 0.0
    return float(smap[y0:y1, x0:x1].astype(np.float64).mean())


def test_integral_means_equal_slicing() -> None:
    rng = np.random.default_rng(0)
    smap = rng.random((37, 53)).astype(np.float32)
    xy = rng.uniform(-10, 60, (200, 2))
    boxes = np.hstack([xy, xy + rng.uniform(0, 30, (200, 2))])
    boxes[:5] = [
        [0, 0, 53, 37],
        [3.5, 2.2, 3.5, 9],
        [-5, -5, -1, -1],
        [50, 30, 80, 90],
        [1, 1, 2, 2],
    ]
    table = IntegralMap(smap)
    got = table.means(table.pixel_ranges(boxes))
    want = [slow_mean(smap, b) for b in boxes]
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
    assert got[0] == pytest.approx(float(smap.mean()))
    assert got[1] == 0.0 and got[2] == 0.0  # no area, outside the map


def test_unit_map_scales_by_bit_depth() -> None:
    assert unit_map(np.array([[255, 0]], np.uint8)).tolist() == [[1.0, 0.0]]
    assert unit_map(np.array([[65535, 0]], np.uint16)).tolist() == [[1.0, 0.0]]
    np.testing.assert_allclose(unit_map(np.array([[0.25]], np.float32)), [[0.25]], atol=1e-5)
    with pytest.raises(EvaluationError, match=r"\[0, 1\]"):
        unit_map(np.array([[1.5]], np.float32))


def test_reference_scscore_by_hand() -> None:
    import cv2

    smap = np.zeros((60, 90), np.uint8)
    smap[20:40, 30:60] = 255  # a salient block
    box = np.array([[24.0, 14.0, 66.0, 47.0]])  # 42 x 33 px around it
    ref = Reranker("reference")
    blurred = cv2.GaussianBlur(smap.astype(np.float32) / 255, (0, 0), 5)
    whole = blurred[14:47, 24:66].mean()
    centre = blurred[14 + 11 : 47 - 11, 24 + 14 : 66 - 14].mean()  # the middle third
    got = ref.sc_score(ref.prepare(smap), box)
    assert got[0] == pytest.approx((10 * centre + whole) / 11, rel=1e-6)
    paper = Reranker()
    assert paper.sc_score(paper.prepare(smap), box)[0] == pytest.approx(600 / (42 * 33))


def test_paper_rule_ranks_by_scscore_times_h_and_drops_weak_boxes() -> None:
    smap = np.zeros((100, 100), np.uint8)
    smap[10:30, 10:30] = 255
    boxes = np.array(
        [
            [50, 50, 90, 90],  # no saliency: SCscore 0, dropped
            [10, 10, 30, 30],  # SCscore 1
            [10, 10, 50, 50],  # SCscore 0.25
            [0, 0, 100, 100],  # SCscore 0.04
        ],
        dtype=float,
    )
    h = np.array([0.9, 0.1, 0.5, 0.2])
    rule = Reranker()
    integral = rule.prepare(smap)
    ranked = rule.rerank(Proposals(boxes, h), integral)
    # SC x h: 0, 0.1, 0.125, 0.008 -> [2, 1]; 0.008 < 0.01 is dropped.
    np.testing.assert_array_equal(ranked.boxes, boxes[[2, 1]])
    np.testing.assert_allclose(ranked.scores, [0.125, 0.1])
    # Without scores (selective search, BING) the SCscore alone ranks.
    alone = rule.rerank(Proposals(boxes), integral)
    np.testing.assert_array_equal(alone.boxes, boxes[[1, 2, 3]])


def test_segboxes_first_and_reference_filters() -> None:
    smap = np.zeros((100, 120), np.uint8)
    smap[0:50, 0:100] = 255
    segboxes = Proposals(
        np.array([[0, 0, 40, 40], [0, 60, 40, 100], [0, 0, 100, 50], [80, 0, 120, 100]], float),
        np.array([1.0, 1.0, 0.0, 1.0]),
        ("object", "object", "too_large", "object"),
    )
    # Not re-ranked: the 0.25 box stays ahead of a later 1.0 one.
    paper = Reranker()
    swapped = paper.keep_segboxes(segboxes.take(np.array([3, 2])), paper.prepare(smap))
    np.testing.assert_allclose(swapped.scores, [0.25, 1.0])  # type: ignore[arg-type]
    eb = Proposals(np.array([[0, 0, 100, 52], [5, 5, 45, 45]], float), np.array([0.5, 0.4]))
    ranked = paper.rerank(eb, paper.prepare(smap), segboxes=segboxes)
    # SegBoxes kept in their own order: [0] 1.0, [2] 1.0, [3] 0.25; [1] at SCscore 0 dropped.
    np.testing.assert_array_equal(ranked.boxes[:3], segboxes.boxes[[0, 2, 3]])
    np.testing.assert_allclose(ranked.scores[:3], [1.0, 1.0, 0.25])  # type: ignore[index]
    np.testing.assert_array_equal(ranked.boxes[3:], eb.boxes)
    assert ranked.labels == ("object", "too_large", "object", "", "")
    ref = Reranker("reference")
    ranked = ref.rerank(eb, ref.prepare(smap), segboxes=segboxes)
    # Reference: SegBox [0] (1600 px^2) is under 5000 px^2; EB [0] duplicates SegBox [2]
    # (IoU 5000 / 5200 > 0.7) and goes; EB [1] stays.
    assert [tuple(b) for b in ranked.boxes] == [(0, 0, 100, 50), (5, 5, 45, 45)]


def test_nms_keeps_the_higher_ranked_box() -> None:
    boxes = np.array(
        [[0, 0, 10, 10], [0, 0, 10, 11], [20, 20, 30, 30], [0, 0, 10, 12], [0, 0, 0, 0]]
    )
    np.testing.assert_array_equal(nms_in_rank_order(boxes.astype(float), 0.7), [0, 2, 4])
    assert len(nms_in_rank_order(np.zeros((0, 4)), 0.7)) == 0


def test_unknown_variant() -> None:
    with pytest.raises(EvaluationError, match="paper or reference"):
        Reranker("matlab")
