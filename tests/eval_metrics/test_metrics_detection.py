"""Proposal metrics against a brute-force IoU loop and hand-made cases."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rliac_data.errors import EvaluationError
from rliac_eval.metrics import ProposalMetrics, box_iou, detection_rate


def iou_loop(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    """IoU of two boxes, one pixel-free formula at a time."""
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def brute_force(frames: list[tuple[np.ndarray, np.ndarray]], n_max: int) -> dict[str, np.ndarray]:
    """Detection rate, recall at 0.7 and average recall (by IoU thresholds) for N = 1..n_max."""
    total = sum(len(gt) for _, gt in frames)
    dr, r7, ar = np.zeros(n_max), np.zeros(n_max), np.zeros(n_max)
    thresholds = np.linspace(0.5, 1.0, 2001)
    for n in range(1, n_max + 1):
        for props, gt in frames:
            for g in gt:
                best = max((iou_loop(tuple(g), tuple(p)) for p in props[:n]), default=0.0)
                dr[n - 1] += best > 0.5
                r7[n - 1] += best > 0.7
                ar[n - 1] += np.trapezoid((best >= thresholds).astype(float), thresholds) * 2
    return {"dr": dr / total, "r7": r7 / total, "ar": ar / total}


def test_box_iou_by_hand() -> None:
    a = np.array([[0, 0, 10, 10]])
    b = np.array([[5, 0, 15, 10], [0, 0, 10, 10], [20, 20, 30, 30]])
    np.testing.assert_allclose(box_iou(a, b), [[50 / 150, 1.0, 0.0]])


def test_touching_nested_and_degenerate_boxes() -> None:
    gt = np.array([[10, 10, 20, 20]])
    touching = np.array([[20, 10, 30, 20], [10, 20, 20, 30]])
    nested = np.array([[12, 12, 18, 18]])  # 36 / 100
    degenerate = np.array([[15, 10, 15, 20], [12, 12, 12, 12]])
    np.testing.assert_allclose(box_iou(gt, touching), [[0.0, 0.0]])
    np.testing.assert_allclose(box_iou(gt, nested), [[0.36]])
    np.testing.assert_allclose(box_iou(gt, degenerate), [[0.0, 0.0]])
    np.testing.assert_allclose(box_iou(degenerate, degenerate), np.zeros((2, 2)))
    # A nested box covering more than half of the ground truth detects it.
    metric = ProposalMetrics(max_proposals=3)
    metric.update(np.vstack([touching, [[10, 10, 20, 18]]]), gt)
    np.testing.assert_allclose(metric.compute().detection_rate, [0, 0, 1])


def test_detection_rate_curve() -> None:
    gt = [np.array([[0, 0, 10, 10], [50, 50, 60, 60]]), np.array([[0, 0, 20, 20]])]
    props = [
        np.array([[100, 100, 110, 110], [0, 0, 10, 11], [50, 50, 60, 60]]),
        np.array([[0, 0, 10, 10]]),  # IoU 0.25: never detected
    ]
    rate = detection_rate(props, gt, max_proposals=4)
    np.testing.assert_allclose(rate, [0, 1 / 3, 2 / 3, 2 / 3])


def test_iou_must_exceed_threshold() -> None:
    metric = ProposalMetrics(max_proposals=1)
    # IoU exactly 0.5 does not count (strictly greater).
    metric.update(np.array([[0, 0, 10, 10], [0, 0, 20, 10]]), np.array([[0, 0, 20, 10]]))
    assert metric.compute().detection_rate[0] == 0.0
    metric.reset()
    with pytest.raises(EvaluationError, match="ground-truth boxes"):
        metric.compute()
    with pytest.raises(EvaluationError, match="Kx4"):
        metric.update(np.zeros((2, 3)), np.zeros((0, 4)))
    with pytest.raises(EvaluationError, match="x_max >= x_min"):
        metric.update(np.array([[10, 0, 5, 5]]), np.zeros((0, 4)))
    with pytest.raises(EvaluationError, match="finite"):
        metric.update(np.array([[0, 0, np.nan, 5]]), np.zeros((0, 4)))


def test_frames_without_ground_truth_or_proposals() -> None:
    metric = ProposalMetrics(max_proposals=2)
    one = metric.update(np.array([[0, 0, 10, 10]]), np.zeros((0, 4)))  # annotated, no object
    assert (one.ground_truth, one.proposals, one.detected) == (0, 1, 0)
    two = metric.update(np.zeros((0, 4)), np.array([[0, 0, 10, 10]]))  # no proposal
    assert (two.ground_truth, two.detected, two.best_iou) == (1, 0, (0.0,))
    metric.update(np.array([[0, 0, 10, 10]]), np.array([[0, 0, 10, 10]]))
    scores = metric.compute()
    np.testing.assert_allclose(scores.detection_rate, [0.5, 0.5])
    assert scores.frames == 3 and scores.frames_with_ground_truth == 2
    assert scores.mean_proposals == pytest.approx(2 / 3)
    # The frame without ground truth is left out of the frame-by-frame average.
    np.testing.assert_allclose(scores.mean_frame_detection_rate, [0.5, 0.5])


def test_clipping_counts_boxes_outside_the_image() -> None:
    metric = ProposalMetrics(max_proposals=2)
    # A ground-truth box larger than the image: the whole image detects it once clipped.
    metric.update(
        np.array([[0, 0, 64, 48], [-10, -10, 5, 5]]), np.array([[-20, -5, 80, 60]]), size=(64, 48)
    )
    # A ground-truth box wholly outside the image has no area left: left out, counted.
    metric.update(
        np.array([[0, 0, 10, 10]]), np.array([[70, 0, 90, 10], [0, 0, 10, 10]]), size=(64, 48)
    )
    scores = metric.compute()
    assert scores.ground_truth == 2 and scores.gt_degenerate == 1
    assert scores.gt_clipped == 2 and scores.proposals_clipped == 1
    np.testing.assert_allclose(scores.detection_rate, [1.0, 1.0])
    # Without the image size the oversized box is scored as given (IoU 3072 / 5500).
    raw = ProposalMetrics(max_proposals=1)
    raw.update(np.array([[0, 0, 64, 48]]), np.array([[-20, -5, 80, 50]]))
    assert raw.compute().detection_rate[0] == 1.0
    assert raw.compute().average_recall[0] == pytest.approx(2 * (3072 / 5500 - 0.5))


def test_merge_equals_one_pass() -> None:
    rng = np.random.default_rng(3)
    frames = [random_frame(rng) for _ in range(8)]
    whole, a, b = (ProposalMetrics(max_proposals=6) for _ in range(3))
    for k, (props, gt) in enumerate(frames):
        whole.update(props, gt)
        (a if k % 2 else b).update(props, gt)
    a.merge(b)
    for name in ("detection_rate", "recall", "average_recall", "mean_frame_detection_rate"):
        np.testing.assert_allclose(getattr(a.compute(), name), getattr(whole.compute(), name))
    with pytest.raises(EvaluationError, match="same"):
        a.merge(ProposalMetrics(max_proposals=5))


def random_frame(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    def boxes(k: int) -> np.ndarray:
        xy = rng.uniform(0, 40, (k, 2))
        wh = rng.uniform(0, 30, (k, 2)).round()  # some degenerate widths
        return np.hstack([xy, xy + wh]).round()

    gt = boxes(int(rng.integers(0, 4)))
    gt = gt[(gt[:, 2] > gt[:, 0]) & (gt[:, 3] > gt[:, 1])]
    props = boxes(int(rng.integers(0, 9)))
    if len(gt) and len(props):  # jittered copies so that some IoUs land near 0.5 and 0.7
        props[: len(gt)] = gt[: len(props)] + rng.integers(-4, 5, (min(len(gt), len(props)), 4))
        props[:, 2:] = np.maximum(props[:, 2:], props[:, :2])
    return props, gt


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_against_a_brute_force_loop(seed: int) -> None:
    rng = np.random.default_rng(seed)
    frames = [random_frame(rng) for _ in range(4)]
    if not sum(len(gt) for _, gt in frames):
        frames.append((np.array([[0, 0, 10, 10]]), np.array([[0, 0, 10, 12]])))
    metric = ProposalMetrics(max_proposals=10)
    for props, gt in frames:
        metric.update(props, gt)
    scores = metric.compute()
    ref = brute_force(frames, 10)
    np.testing.assert_allclose(scores.detection_rate, ref["dr"])
    np.testing.assert_allclose(scores.recall, ref["r7"])
    # The reference integrates over a grid of 2001 thresholds: exact to ~1e-3.
    np.testing.assert_allclose(scores.average_recall, ref["ar"], atol=2e-3)
    assert scores.auc == pytest.approx(ref["dr"].mean())


def test_frame_table_sums_to_the_pooled_state_and_survives_merge() -> None:
    rng = np.random.default_rng(4)
    one, a, b = (ProposalMetrics(max_proposals=20) for _ in range(3))
    for k in range(6):
        gt = rng.uniform(0, 50, (int(rng.integers(0, 3)), 2))
        gt = np.hstack([gt, gt + rng.uniform(5, 30, gt.shape)])
        props = rng.uniform(0, 60, (25, 2))
        props = np.hstack([props, props + rng.uniform(5, 30, props.shape)])
        one.update(props, gt, frame=f"f{k}")
        (a if k < 3 else b).update(props, gt, frame=f"f{k}")
    a.merge(b)
    for metric in (one, a):
        names, detected, boxes = metric.frame_table()
        assert len(names) == metric.frames_with_ground_truth
        assert all(n.startswith("f") for n in names)
        np.testing.assert_array_equal(detected.sum(axis=0), metric.detected)
        assert boxes.sum() == metric.ground_truth
    assert one.frame_table()[0] == a.frame_table()[0]
