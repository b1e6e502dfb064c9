"""Box-proposal metrics (PAPER.md section 5): detection rate against the number of proposals.

Boxes are (x_min, y_min, x_max, y_max) in pixels of the image, edges
inclusive-exclusive, so a box's area is ``(x_max - x_min) * (y_max - y_min)``
px^2. Proposals come ranked, best first.

For every ground-truth box and every N, the best IoU over the N best-ranked
proposals gives all the measures at once:

- detection rate at N: fraction of ground-truth boxes whose best IoU exceeds
  ``iou_threshold`` (0.5 in the paper; strictly greater, as the paper says);
- recall at IoU 0.7: the same with ``recall_iou``;
- average recall (Hosang et al., "What makes for effective detection
  proposals?", 2016): twice the area under recall against IoU over
  [0.5, 1], computed exactly as the mean over boxes of
  ``2 * max(0, IoU - 0.5)``;
- area under the detection-rate curve: the mean of the detection rate over
  N = 1..max_proposals (1 is perfect).

Rates are pooled over every ground-truth box of every frame; the detection
rate is also averaged frame by frame (frames without ground-truth boxes left
out). With an image size, boxes are first clipped to the image and the
clipped ones counted; a ground-truth box of no area once clipped (degenerate,
or wholly outside the image) can be detected by nothing and is left out and
counted.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from rliac_data.errors import EvaluationError

#: IoU a proposal must exceed to detect a ground-truth box (the paper's rule).
DEFAULT_IOU = 0.5
#: IoU of the recall figure beside the detection rate.
RECALL_IOU = 0.7
#: Lower end of the IoU range of the average recall.
AR_IOU_MIN = 0.5
#: Largest number of proposals scored (the paper's curves stop at 100).
DEFAULT_MAX_PROPOSALS = 100


def as_boxes(
    boxes: np.ndarray | Iterable[tuple[float, float, float, float]], what: str
) -> np.ndarray:
    """``boxes`` as a float64 Kx4 array (K may be 0), checked.

    Raises:
        EvaluationError: not Kx4, non-finite values, or ``x_max < x_min`` / ``y_max < y_min``.
    """
    arr = np.asarray(boxes, dtype=np.float64)
    if arr.size == 0:
        return np.zeros((0, 4))
    if arr.ndim != 2 or arr.shape[1] != 4:
        msg = f"Expected `{what}` as Kx4 (x_min, y_min, x_max, y_max) boxes, but got {arr.shape}"
        raise EvaluationError(msg)
    if not np.isfinite(arr).all():
        msg = f"Expected finite `{what}` coordinates, but got NaN or infinity"
        raise EvaluationError(msg)
    inverted = (arr[:, 2] < arr[:, 0]) | (arr[:, 3] < arr[:, 1])
    if inverted.any():
        k = int(np.flatnonzero(inverted)[0])
        msg = f"Expected `{what}` with x_max >= x_min and y_max >= y_min, but box {k} is {arr[k].tolist()}"
        raise EvaluationError(msg)
    return arr


def clip_boxes(boxes: np.ndarray, size: tuple[int, int]) -> tuple[np.ndarray, int]:
    """Boxes clipped to an image of ``size`` = (width, height) px, and how many changed."""
    width, height = size
    clipped = boxes.copy()
    np.clip(clipped[:, 0::2], 0.0, float(width), out=clipped[:, 0::2])
    np.clip(clipped[:, 1::2], 0.0, float(height), out=clipped[:, 1::2])
    changed = int(np.count_nonzero((clipped != boxes).any(axis=1)))
    return clipped, changed


def box_areas(boxes: np.ndarray) -> np.ndarray:
    """Areas (px^2) of Kx4 boxes."""
    return (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Intersection over union of every box of ``a`` (Nx4) with every box of ``b`` (Mx4).

    Boxes touching along an edge, and boxes of no area, have IoU 0.
    """
    a = as_boxes(a, "a")
    b = as_boxes(b, "b")
    lo = np.maximum(a[:, None, :2], b[None, :, :2])
    hi = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.clip(hi - lo, 0.0, None).prod(axis=2)
    union = box_areas(a)[:, None] + box_areas(b)[None, :] - inter
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(union > 0, inter / np.where(union > 0, union, 1.0), 0.0)


def best_iou_by_rank(proposals: np.ndarray, ground_truth: np.ndarray, n: int) -> np.ndarray:
    """M x n: best IoU of each ground-truth box over the first 1..n proposals.

    With fewer than ``n`` proposals the last column repeats (no more boxes to try).
    """
    props = proposals[:n]
    out = np.zeros((len(ground_truth), n))
    if len(props) == 0 or len(ground_truth) == 0:
        return out
    best = np.maximum.accumulate(box_iou(ground_truth, props), axis=1)
    out[:, : best.shape[1]] = best
    out[:, best.shape[1] :] = best[:, -1:]
    return out


@dataclass(frozen=True)
class FrameProposalScore:
    """One frame's figures at ``max_proposals`` (what :meth:`ProposalMetrics.update` returns).

    Attributes:
        ground_truth: ground-truth boxes scored (degenerate ones left out).
        proposals: proposals scored (at most ``max_proposals``).
        detected: ground-truth boxes detected at IoU > ``iou_threshold``.
        best_iou: best IoU of each ground-truth box (length ``ground_truth``).
    """

    ground_truth: int
    proposals: int
    detected: int
    best_iou: tuple[float, ...]


@dataclass(frozen=True, eq=False)
class ProposalScores:
    """What :class:`ProposalMetrics` computes.

    Attributes:
        n: number of proposals, 1..max_proposals.
        detection_rate: pooled detection rate at IoU > ``iou_threshold`` for each n.
        mean_frame_detection_rate: the frame-by-frame detection rate averaged
            over frames with ground-truth boxes, for each n.
        recall: pooled recall at IoU > ``recall_iou`` for each n.
        average_recall: pooled average recall over IoU 0.5..1 for each n.
        auc: mean of ``detection_rate`` over n (area under the curve / max_proposals).
        mean_proposals: mean proposals scored a frame (at most max_proposals).
        frames: frames added; frames_with_ground_truth: those with boxes.
        ground_truth: ground-truth boxes scored.
        gt_clipped, gt_degenerate, proposals_clipped: boxes clipped to the
            image, and ground-truth boxes left out for having no area.
        iou_threshold, recall_iou: the thresholds.
    """

    n: np.ndarray
    detection_rate: np.ndarray
    mean_frame_detection_rate: np.ndarray
    recall: np.ndarray
    average_recall: np.ndarray
    auc: float
    mean_proposals: float
    frames: int
    frames_with_ground_truth: int
    ground_truth: int
    gt_clipped: int
    gt_degenerate: int
    proposals_clipped: int
    iou_threshold: float
    recall_iou: float

    def at(self, n: int) -> float:
        """Detection rate at ``n`` proposals."""
        if not 1 <= n <= len(self.n):
            msg = f"Expected n in 1..{len(self.n)}, but got {n}"
            raise EvaluationError(msg)
        return float(self.detection_rate[n - 1])


FIXED_POINT_BITS = 36
"""Fraction bits of the fixed-point sums (int64 holds 2**27 terms of at most 1)."""


def _fixed(values: np.ndarray) -> np.ndarray:
    """Values in [0, 1] as int64 multiples of ``2**-FIXED_POINT_BITS`` (rounded)."""
    return np.rint(np.ldexp(np.asarray(values, dtype=np.float64), FIXED_POINT_BITS)).astype(
        np.int64
    )


def _float(fixed: np.ndarray) -> np.ndarray:
    """A fixed-point sum back in float64."""
    return np.ldexp(fixed.astype(np.float64), -FIXED_POINT_BITS)


class ProposalMetrics:
    """Streaming detection rate, recall and average recall at N = 1..max_proposals.

    State (summable, so shards :meth:`merge`): per N the count of detected
    and recalled ground-truth boxes, the sum of ``2 max(0, IoU - 0.5)``, the
    sum of per-frame detection rates; and counts of frames, boxes and
    proposals. Beside them, each frame with ground-truth boxes keeps its
    detected count per N (int32, 4 * max_proposals bytes a frame), its number
    of boxes and its name (:meth:`frame_table`): what a frame bootstrap
    (:mod:`rliac_eval.stats`) resamples. The two sums
    are kept in fixed point (int64, units of ``2**-FIXED_POINT_BITS``, each
    term rounded once: at most 7e-12 off a term), so that merging shards in
    any order, or scoring in one process, gives the same figures bit for bit
    (float sums differ in their last bits with the order of the terms).

    Args:
        max_proposals: largest N scored.
        iou_threshold: IoU a proposal must exceed to detect a box.
        recall_iou: IoU of the recall figure.
    """

    def __init__(
        self,
        *,
        max_proposals: int = DEFAULT_MAX_PROPOSALS,
        iou_threshold: float = DEFAULT_IOU,
        recall_iou: float = RECALL_IOU,
    ) -> None:
        self.max_proposals = max_proposals
        self.iou_threshold = iou_threshold
        self.recall_iou = recall_iou
        self.reset()

    def reset(self) -> None:
        """Forget every update."""
        if self.max_proposals < 1:
            msg = f"Expected max_proposals >= 1, but got {self.max_proposals}"
            raise EvaluationError(msg)
        n = self.max_proposals
        self.detected = np.zeros(n, dtype=np.int64)
        self.recalled = np.zeros(n, dtype=np.int64)
        self.overlap = np.zeros(n, dtype=np.int64)  # fixed point, see the class docstring
        self.frame_rate_sum = np.zeros(n, dtype=np.int64)
        self.frames = 0
        self.frames_with_ground_truth = 0
        self.ground_truth = 0
        self.proposals = 0
        self.gt_clipped = 0
        self.gt_degenerate = 0
        self.proposals_clipped = 0
        self.frame_names: list[str | None] = []
        self.frame_detected: list[np.ndarray] = []
        self.frame_ground_truth: list[int] = []

    def update(
        self,
        proposals: np.ndarray,
        ground_truth: np.ndarray,
        *,
        size: tuple[int, int] | None = None,
        frame: str | None = None,
    ) -> FrameProposalScore:
        """Add one frame: ranked proposals (Kx4, best first) and ground-truth boxes (Mx4).

        Args:
            proposals: the frame's proposals, best first (only the first
                ``max_proposals`` count).
            ground_truth: its ground-truth boxes (0 rows: annotated, no object).
            size: (width, height) of the image (px); boxes are clipped to it.
            frame: the frame's name, which pairs it with other sets' frames.
        """
        props = as_boxes(proposals, "proposals")[: self.max_proposals]
        gt = as_boxes(ground_truth, "ground_truth")
        if size is not None:
            props, changed = clip_boxes(props, size)
            self.proposals_clipped += changed
            gt, changed = clip_boxes(gt, size)
            self.gt_clipped += changed
        solid = box_areas(gt) > 0
        self.gt_degenerate += int(np.count_nonzero(~solid))
        gt = gt[solid]
        self.frames += 1
        self.proposals += len(props)
        if len(gt) == 0:
            return FrameProposalScore(0, len(props), 0, ())
        best = best_iou_by_rank(props, gt, self.max_proposals)
        detected = (best > self.iou_threshold).sum(axis=0)
        self.detected += detected
        self.recalled += (best > self.recall_iou).sum(axis=0)
        self.overlap += _fixed(2.0 * np.clip(best - AR_IOU_MIN, 0.0, None)).sum(axis=0)
        self.frame_rate_sum += _fixed(detected / len(gt))
        self.frames_with_ground_truth += 1
        self.ground_truth += len(gt)
        self.frame_names.append(frame)
        self.frame_detected.append(detected.astype(np.int32))
        self.frame_ground_truth.append(len(gt))
        return FrameProposalScore(
            len(gt), len(props), int(detected[-1]), tuple(float(v) for v in best[:, -1])
        )

    def merge(self, other: ProposalMetrics) -> None:
        """Add the state of ``other`` (same parameters)."""
        mine = (self.max_proposals, self.iou_threshold, self.recall_iou)
        theirs = (other.max_proposals, other.iou_threshold, other.recall_iou)
        if mine != theirs:
            msg = f"Expected the same (max_proposals, iou, recall_iou) to merge, but got {mine} and {theirs}"
            raise EvaluationError(msg)
        self.detected += other.detected
        self.recalled += other.recalled
        self.overlap += other.overlap
        self.frame_rate_sum += other.frame_rate_sum
        self.frames += other.frames
        self.frames_with_ground_truth += other.frames_with_ground_truth
        self.ground_truth += other.ground_truth
        self.proposals += other.proposals
        self.gt_clipped += other.gt_clipped
        self.gt_degenerate += other.gt_degenerate
        self.proposals_clipped += other.proposals_clipped
        self.frame_names.extend(other.frame_names)
        self.frame_detected.extend(other.frame_detected)
        self.frame_ground_truth.extend(other.frame_ground_truth)

    def frame_table(self) -> tuple[list[str], np.ndarray, np.ndarray]:
        """Per frame with ground-truth boxes: names, detected counts and box counts.

        Returns:
            (names, detected, boxes): names as added (unnamed ones as
            ``#<position>``); detected (frames, max_proposals) int64, the
            ground-truth boxes found by the first N proposals in column N - 1;
            boxes (frames,) int64. Their column sums are the pooled state.
        """
        names = [n if n is not None else f"#{k}" for k, n in enumerate(self.frame_names)]
        detected = (
            np.stack(self.frame_detected).astype(np.int64)
            if self.frame_detected
            else np.zeros((0, self.max_proposals), dtype=np.int64)
        )
        return names, detected, np.asarray(self.frame_ground_truth, dtype=np.int64)

    def compute(self) -> ProposalScores:
        """Every figure over the frames added so far.

        Raises:
            EvaluationError: no ground-truth box was added.
        """
        if self.ground_truth == 0:
            msg = "Expected ground-truth boxes before compute(), but got none"
            raise EvaluationError(msg)
        rate = self.detected / self.ground_truth
        return ProposalScores(
            n=np.arange(1, self.max_proposals + 1),
            detection_rate=rate,
            mean_frame_detection_rate=_float(self.frame_rate_sum) / self.frames_with_ground_truth,
            recall=self.recalled / self.ground_truth,
            average_recall=_float(self.overlap) / self.ground_truth,
            auc=float(rate.mean()),
            mean_proposals=self.proposals / self.frames,
            frames=self.frames,
            frames_with_ground_truth=self.frames_with_ground_truth,
            ground_truth=self.ground_truth,
            gt_clipped=self.gt_clipped,
            gt_degenerate=self.gt_degenerate,
            proposals_clipped=self.proposals_clipped,
            iou_threshold=self.iou_threshold,
            recall_iou=self.recall_iou,
        )


def detection_rate(
    proposals: Iterable[np.ndarray],
    ground_truth: Iterable[np.ndarray],
    *,
    iou_threshold: float = DEFAULT_IOU,
    max_proposals: int = DEFAULT_MAX_PROPOSALS,
) -> np.ndarray:
    """Pooled detection rate at N = 1..max_proposals over frames (one-shot).

    Args:
        proposals: per frame, Kx4 boxes best first.
        ground_truth: per frame, Mx4 ground-truth boxes.
    """
    metric = ProposalMetrics(iou_threshold=iou_threshold, max_proposals=max_proposals)
    for props, gt in zip(proposals, ground_truth, strict=True):
        metric.update(props, gt)
    return metric.compute().detection_rate


__all__ = [
    "AR_IOU_MIN",
    "DEFAULT_IOU",
    "DEFAULT_MAX_PROPOSALS",
    "RECALL_IOU",
    "FrameProposalScore",
    "ProposalMetrics",
    "ProposalScores",
    "as_boxes",
    "best_iou_by_rank",
    "box_areas",
    "box_iou",
    "clip_boxes",
    "detection_rate",
]
