"""Detection rate against the number of proposals (PAPER.md section 5).

A ground-truth box is detected at N proposals when one of the N best-ranked
proposals overlaps it with IoU > ``iou_threshold`` (0.5 in the paper). Boxes
are (x_min, y_min, x_max, y_max) in pixels, edges inclusive-exclusive.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from rliac_data.errors import EvaluationError

#: IoU a proposal must exceed to detect a ground-truth box.
DEFAULT_IOU = 0.5
#: Largest number of proposals scored (the paper's curves stop at 100).
DEFAULT_MAX_PROPOSALS = 100


def _as_boxes(
    boxes: np.ndarray | Iterable[tuple[float, float, float, float]], what: str
) -> np.ndarray:
    arr = np.asarray(boxes, dtype=np.float64)
    if arr.size == 0:
        return np.zeros((0, 4))
    if arr.ndim != 2 or arr.shape[1] != 4:
        msg = f"Expected `{what}` as Nx4 (x_min, y_min, x_max, y_max) boxes, but got {arr.shape}"
        raise EvaluationError(msg)
    return arr


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Intersection over union of every box of ``a`` (Nx4) with every box of ``b`` (Mx4)."""
    a = _as_boxes(a, "a")
    b = _as_boxes(b, "b")
    lo = np.maximum(a[:, None, :2], b[None, :, :2])
    hi = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.clip(hi - lo, 0.0, None).prod(axis=2)
    area_a = np.clip(a[:, 2:] - a[:, :2], 0.0, None).prod(axis=1)
    area_b = np.clip(b[:, 2:] - b[:, :2], 0.0, None).prod(axis=1)
    union = area_a[:, None] + area_b[None, :] - inter
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(union > 0, inter / np.where(union > 0, union, 1.0), 0.0)


def first_hits(
    proposals: np.ndarray,
    ground_truth: np.ndarray,
    *,
    iou_threshold: float = DEFAULT_IOU,
    max_proposals: int = DEFAULT_MAX_PROPOSALS,
) -> np.ndarray:
    """For each ground-truth box, the 1-based rank of the first proposal detecting it.

    Args:
        proposals: Kx4 boxes, best first (only the first ``max_proposals`` count).
        ground_truth: Mx4 boxes.

    Returns:
        int array of length M; 0 where no proposal of the first
        ``max_proposals`` detects the box.
    """
    props = _as_boxes(proposals, "proposals")[:max_proposals]
    gt = _as_boxes(ground_truth, "ground_truth")
    if len(gt) == 0:
        return np.zeros(0, dtype=np.int64)
    if len(props) == 0:
        return np.zeros(len(gt), dtype=np.int64)
    hit = box_iou(gt, props) > iou_threshold
    found = hit.any(axis=1)
    return np.where(found, hit.argmax(axis=1) + 1, 0).astype(np.int64)


class DetectionRate:
    """Streaming detection rate at N = 1..max_proposals proposals.

    State: ``hits`` (count of ground-truth boxes first detected at each rank,
    index 0 = never) and ``ground_truth`` (boxes seen).
    """

    def __init__(
        self, *, iou_threshold: float = DEFAULT_IOU, max_proposals: int = DEFAULT_MAX_PROPOSALS
    ) -> None:
        self.iou_threshold = iou_threshold
        self.max_proposals = max_proposals
        self.reset()

    def reset(self) -> None:
        """Forget every update."""
        self.hits = np.zeros(self.max_proposals + 1, dtype=np.int64)
        self.ground_truth = 0

    def update(self, proposals: np.ndarray, ground_truth: np.ndarray) -> None:
        """Add one frame: its ranked proposals (Kx4) and its ground-truth boxes (Mx4)."""
        ranks = first_hits(
            proposals,
            ground_truth,
            iou_threshold=self.iou_threshold,
            max_proposals=self.max_proposals,
        )
        self.hits += np.bincount(ranks, minlength=self.max_proposals + 1)
        self.ground_truth += len(ranks)

    def merge(self, other: DetectionRate) -> None:
        """Add the state of ``other`` (same parameters)."""
        if other.max_proposals != self.max_proposals:
            msg = (
                f"Expected the same max_proposals to merge, but got {self.max_proposals} "
                f"and {other.max_proposals}"
            )
            raise EvaluationError(msg)
        self.hits += other.hits
        self.ground_truth += other.ground_truth

    def compute(self) -> np.ndarray:
        """Detection rate at N = 1..max_proposals (float64, length max_proposals)."""
        if self.ground_truth == 0:
            msg = "Expected ground-truth boxes before compute(), but got none"
            raise EvaluationError(msg)
        return np.cumsum(self.hits[1:]) / self.ground_truth


def detection_rate(
    proposals: Iterable[np.ndarray],
    ground_truth: Iterable[np.ndarray],
    *,
    iou_threshold: float = DEFAULT_IOU,
    max_proposals: int = DEFAULT_MAX_PROPOSALS,
) -> np.ndarray:
    """Detection rate at N = 1..max_proposals over frames (one-shot).

    Args:
        proposals: per frame, Kx4 boxes best first.
        ground_truth: per frame, Mx4 ground-truth boxes.
    """
    metric = DetectionRate(iou_threshold=iou_threshold, max_proposals=max_proposals)
    for props, gt in zip(proposals, ground_truth, strict=True):
        metric.update(props, gt)
    return metric.compute()


__all__ = [
    "DEFAULT_IOU",
    "DEFAULT_MAX_PROPOSALS",
    "DetectionRate",
    "box_iou",
    "detection_rate",
    "first_hits",
]
