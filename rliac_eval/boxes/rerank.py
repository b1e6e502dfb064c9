"""Re-ranking box proposals by a saliency map with the SCscore (PAPER.md section 5).

The paper's rule (the default, ``variant="paper"``):

- SCscore(B) = mean saliency inside B, from an integral image (a box costs
  four look-ups, whatever its size);
- EdgeBoxes are ranked by SCscore x h (their edge score) and dropped below
  0.01; a generator without scores (selective search, BING) is ranked by
  SCscore alone;
- SegBoxes are kept when SCscore >= 0.2, in the order the segmentation gave
  them (the paper filters SegBoxes and re-ranks EdgeBoxes);
- EB+ISL+SB: the kept SegBoxes first, then the re-ranked EdgeBoxes.

The reference Matlab code (``variant="reference"``): SCscore = (10 x mean
of the box's central third + mean of the box) / 11 on the map blurred with
a Gaussian of sigma 5 px; SegBoxes under 5000 px^2 dropped; near-duplicates
(IoU > 0.7 with a box ranked above) suppressed, so the higher-ranked one,
which within each group is the higher score, is kept.

Maps are HxW at the frame's size, uint8 (0..255), uint16 (0..65535) or float
in [0, 1]; they are scored as values in [0, 1].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_eval.boxes.generators import Proposals
from rliac_eval.metrics.counts import to_codes
from rliac_eval.metrics.detection import box_areas, box_iou

VARIANTS = ("paper", "reference")


def unit_map(smap: np.ndarray) -> np.ndarray:
    """A saliency map as float32 in [0, 1] (uint8 / 255, uint16 / 65535, floats checked)."""
    codes, n_bins = to_codes(smap)
    return codes.astype(np.float32) * np.float32(1.0 / (n_bins - 1))


class IntegralMap:
    """Box sums of a map in O(1) a box (a float64 summed-area table).

    Args:
        smap: HxW float32 map.
    """

    def __init__(self, smap: np.ndarray) -> None:
        import cv2

        self.height, self.width = smap.shape
        self.table = np.asarray(cv2.integral(np.ascontiguousarray(smap), sdepth=cv2.CV_64F))

    def pixel_ranges(self, boxes: np.ndarray) -> np.ndarray:
        """Kx4 int: the pixels [x0, x1) x [y0, y1) a box covers, clipped to the map.

        A pixel counts when the box covers any part of it (floor of the
        minimum, ceiling of the maximum); a box of no area covers none.
        """
        out = np.empty(boxes.shape, dtype=np.int64)
        out[:, :2] = np.floor(boxes[:, :2])
        out[:, 2:] = np.ceil(boxes[:, 2:])
        flat = (boxes[:, 2] <= boxes[:, 0]) | (boxes[:, 3] <= boxes[:, 1])
        out[flat, 2:] = out[flat, :2]
        np.clip(out[:, 0::2], 0, self.width, out=out[:, 0::2])
        np.clip(out[:, 1::2], 0, self.height, out=out[:, 1::2])
        return out

    def means(self, ranges: np.ndarray) -> np.ndarray:
        """Mean map value over each pixel range (Kx4 int from :meth:`pixel_ranges`); 0 if empty."""
        x0, y0, x1, y1 = ranges.T
        t = self.table
        sums = t[y1, x1] - t[y0, x1] - t[y1, x0] + t[y0, x0]
        area = (x1 - x0) * (y1 - y0)
        return np.where(area > 0, sums / np.maximum(area, 1), 0.0)


def central_third(ranges: np.ndarray) -> np.ndarray:
    """The middle third of each pixel range in x and y (at least its middle pixel)."""
    x0, y0, x1, y1 = ranges.T
    dx, dy = (x1 - x0) // 3, (y1 - y0) // 3
    return np.stack([x0 + dx, y0 + dy, x1 - dx, y1 - dy], axis=1)


def nms_in_rank_order(boxes: np.ndarray, iou: float) -> np.ndarray:
    """Indices of the boxes kept when each box overlapping a kept, higher-ranked one by IoU > ``iou`` goes."""
    keep: list[int] = []
    if len(boxes) == 0:
        return np.zeros(0, dtype=np.int64)
    overlaps = box_iou(boxes, boxes)
    suppressed = np.zeros(len(boxes), dtype=bool)
    for i in range(len(boxes)):
        if suppressed[i]:
            continue
        keep.append(i)
        suppressed |= overlaps[i] > iou
    return np.asarray(keep, dtype=np.int64)


@dataclass(frozen=True)
class Reranker:
    """The SCscore rule of the paper or of the reference code.

    Attributes:
        variant: ``paper`` or ``reference``.
        min_score: EdgeBoxes with SCscore x h below this are dropped.
        segbox_min_sc: SegBoxes with SCscore below this are dropped.
        segbox_min_area: reference: SegBoxes under this area (px^2) are dropped.
        centre_weight: reference: weight of the central third's mean.
        blur_sigma: reference: Gaussian sigma (px) applied to the map.
        duplicate_iou: reference: IoU above which a lower-ranked box is a duplicate.
    """

    variant: str = "paper"
    min_score: float = 0.01
    segbox_min_sc: float = 0.2
    segbox_min_area: float = 5000.0
    centre_weight: float = 10.0
    blur_sigma: float = 5.0
    duplicate_iou: float = 0.7

    def __post_init__(self) -> None:
        if self.variant not in VARIANTS:
            msg = f"Expected --variant {' or '.join(VARIANTS)}, but got {self.variant!r}"
            raise EvaluationError(msg)

    @property
    def reference(self) -> bool:
        """True for the reference code's rule."""
        return self.variant == "reference"

    def prepare(self, smap: np.ndarray) -> IntegralMap:
        """The integral image of a map (blurred first in the reference variant)."""
        import cv2

        unit = unit_map(smap)
        if self.reference:
            unit = cv2.GaussianBlur(unit, (0, 0), self.blur_sigma)
        return IntegralMap(unit)

    def sc_score(self, integral: IntegralMap, boxes: np.ndarray) -> np.ndarray:
        """SCscore of each box (Kx4 px) against the map of ``integral``."""
        if len(boxes) == 0:
            return np.zeros(0)
        ranges = integral.pixel_ranges(boxes)
        mean = integral.means(ranges)
        if not self.reference:
            return mean
        centre = integral.means(central_third(ranges))
        return (self.centre_weight * centre + mean) / (self.centre_weight + 1.0)

    def rank_proposals(self, proposals: Proposals, integral: IntegralMap) -> Proposals:
        """Proposals re-ranked by SCscore x h (SCscore alone without scores), weak ones dropped."""
        sc = self.sc_score(integral, proposals.boxes)
        score = sc if proposals.scores is None else sc * proposals.scores
        order = np.argsort(-score, kind="stable")
        order = order[score[order] >= self.min_score]
        return Proposals(proposals.boxes[order], score[order], _labels(proposals, order))

    def keep_segboxes(self, segboxes: Proposals, integral: IntegralMap) -> Proposals:
        """SegBoxes with SCscore >= ``segbox_min_sc`` (reference: and large enough).

        They keep the order the segmentation gave them (the rule filters
        SegBoxes; only EdgeBoxes are re-ranked); their score becomes the SCscore.
        """
        sc = self.sc_score(integral, segboxes.boxes)
        keep = sc >= self.segbox_min_sc
        if self.reference:
            keep &= box_areas(segboxes.boxes) >= self.segbox_min_area
        order = np.flatnonzero(keep)
        return Proposals(segboxes.boxes[order], sc[order], _labels(segboxes, order))

    def rerank(
        self,
        proposals: Proposals,
        integral: IntegralMap,
        *,
        are_segboxes: bool = False,
        segboxes: Proposals | None = None,
    ) -> Proposals:
        """A proposal set re-ranked by the map of ``integral``.

        Args:
            proposals: the generator's proposals, best first.
            integral: the map (:meth:`prepare`).
            are_segboxes: ``proposals`` are SegBoxes (filtered by SCscore, not re-ranked).
            segboxes: SegBoxes to put first, once kept by SCscore (EB+ISL+SB).

        Returns:
            The ranked boxes with their new scores (SCscore x h, or SCscore);
            in the reference variant without near-duplicates.
        """
        if are_segboxes:
            ranked = self.keep_segboxes(proposals, integral)
        else:
            ranked = self.rank_proposals(proposals, integral)
        if segboxes is not None:
            ranked = concatenate(self.keep_segboxes(segboxes, integral), ranked)
        if self.reference:
            ranked = ranked.take(nms_in_rank_order(ranked.boxes, self.duplicate_iou))
        return ranked


def concatenate(first: Proposals, then: Proposals) -> Proposals:
    """``first``'s boxes, then ``then``'s (missing scores as 0, missing labels as "")."""
    parts = (first, then)
    return Proposals(
        np.vstack([p.boxes for p in parts]),
        np.concatenate([p.scores if p.scores is not None else np.zeros(len(p)) for p in parts]),
        tuple(label for p in parts for label in (p.labels or ("",) * len(p))),
    )


def _labels(proposals: Proposals, order: np.ndarray) -> tuple[str, ...] | None:
    return None if proposals.labels is None else tuple(proposals.labels[i] for i in order)


__all__ = [
    "VARIANTS",
    "IntegralMap",
    "Reranker",
    "central_third",
    "concatenate",
    "nms_in_rank_order",
    "unit_map",
]
