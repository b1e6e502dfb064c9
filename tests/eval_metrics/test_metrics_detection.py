"""Detection rate against the number of proposals, by hand."""

from __future__ import annotations

import numpy as np
import pytest

from rliac_data.errors import EvaluationError
from rliac_eval.metrics import DetectionRate, box_iou, detection_rate


def test_box_iou_by_hand() -> None:
    a = np.array([[0, 0, 10, 10]])
    b = np.array([[5, 0, 15, 10], [0, 0, 10, 10], [20, 20, 30, 30]])
    np.testing.assert_allclose(box_iou(a, b), [[50 / 150, 1.0, 0.0]])


def test_detection_rate_curve() -> None:
    gt = [np.array([[0, 0, 10, 10], [50, 50, 60, 60]]), np.array([[0, 0, 20, 20]])]
    props = [
        np.array([[100, 100, 110, 110], [0, 0, 10, 11], [50, 50, 60, 60]]),
        np.array([[0, 0, 10, 10]]),  # IoU 0.25: never detected
    ]
    rate = detection_rate(props, gt, max_proposals=4)
    np.testing.assert_allclose(rate, [0, 1 / 3, 2 / 3, 2 / 3])


def test_iou_must_exceed_threshold_and_cap() -> None:
    metric = DetectionRate(max_proposals=1)
    # IoU exactly 0.5 does not count (strictly greater).
    metric.update(np.array([[0, 0, 10, 10], [0, 0, 20, 10]]), np.array([[0, 0, 20, 10]]))
    assert metric.compute()[0] == 0.0
    metric.reset()
    with pytest.raises(EvaluationError, match="ground-truth boxes"):
        metric.compute()
    with pytest.raises(EvaluationError, match="Nx4"):
        metric.update(np.zeros((2, 3)), np.zeros((0, 4)))


def test_merge() -> None:
    a, b = DetectionRate(max_proposals=3), DetectionRate(max_proposals=3)
    a.update(np.array([[0, 0, 10, 10]]), np.array([[0, 0, 10, 10]]))
    b.update(np.zeros((0, 4)), np.array([[0, 0, 10, 10]]))
    a.merge(b)
    np.testing.assert_allclose(a.compute(), [0.5, 0.5, 0.5])
