"""``annotations agree``: how much two annotators agree, per frame and overall.

For the frames both files hold a mask of, over the pixels neither marks
ignore (128):

- salient IoU: |A and B| / |A or B| (1 when both are empty);
- boundary F-measure (Martin et al., as in DAVIS): the boundaries of the
  two salient masks matched within ``ceil(0.008 x image diagonal)`` pixels
  (7 px at 640x480); precision and recall of one against the other,
  their harmonic mean (1 when neither has a boundary);
- Cohen's kappa of the two binary labellings (1 for identical ones; 0 when
  they agree no more than chance; 1 when both are constant and equal).

Overall: IoU and kappa over the pooled pixels of all frames, the boundary
F-measure as the mean over frames.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from rliac_data import schema
from rliac_data.annotations.file import AnnotationFile
from rliac_data.errors import DatasetError

#: Boundary tolerance as a fraction of the image diagonal (DAVIS).
BOUNDARY_TOLERANCE = 0.008


@dataclass(frozen=True)
class Counts:
    """Confusion counts of two binary labellings over the pixels both score.

    Attributes:
        both, only_a, only_b, neither: pixel counts.
    """

    both: int
    only_a: int
    only_b: int
    neither: int

    def __add__(self, other: Counts) -> Counts:
        return Counts(
            self.both + other.both,
            self.only_a + other.only_a,
            self.only_b + other.only_b,
            self.neither + other.neither,
        )

    @property
    def iou(self) -> float:
        """Salient IoU (1 when neither marks anything salient)."""
        union = self.both + self.only_a + self.only_b
        return 1.0 if union == 0 else self.both / union

    @property
    def kappa(self) -> float:
        """Cohen's kappa (1 for two identical labellings, constant ones included)."""
        n = self.both + self.only_a + self.only_b + self.neither
        if n == 0:
            return 1.0
        observed = (self.both + self.neither) / n
        a_yes, b_yes = (self.both + self.only_a) / n, (self.both + self.only_b) / n
        chance = a_yes * b_yes + (1 - a_yes) * (1 - b_yes)
        if chance == 1.0:
            return 1.0 if observed == 1.0 else 0.0
        return (observed - chance) / (1 - chance)


def counts(a: np.ndarray, b: np.ndarray) -> Counts:
    """Confusion counts of two 255 / 0 / 128 masks over the pixels neither ignores."""
    if a.shape != b.shape:
        msg = f"Expected two masks of one size, but got {a.shape} and {b.shape}"
        raise DatasetError(msg)
    scored = (a != schema.GT_IGNORE) & (b != schema.GT_IGNORE)
    sa, sb = (a == schema.GT_SALIENT) & scored, (b == schema.GT_SALIENT) & scored
    both = int(np.count_nonzero(sa & sb))
    only_a, only_b = int(np.count_nonzero(sa)) - both, int(np.count_nonzero(sb)) - both
    return Counts(both, only_a, only_b, int(np.count_nonzero(scored)) - both - only_a - only_b)


def boundary(mask: np.ndarray) -> np.ndarray:
    """HxW bool: salient pixels with a 4-neighbour that is not salient (image edge excluded)."""
    salient = (mask == schema.GT_SALIENT).astype(np.uint8)
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    eroded = cv2.erode(salient, cross, borderType=cv2.BORDER_REPLICATE)
    return (salient > 0) & (eroded == 0)


def boundary_f(a: np.ndarray, b: np.ndarray, *, tolerance_px: float | None = None) -> float:
    """Boundary F-measure of two 255 / 0 / 128 masks (boundary pixels in ignore left out).

    Args:
        a, b: the masks.
        tolerance_px: match distance (px); default ``ceil(0.008 x diagonal)``.
    """
    h, w = a.shape
    tol = math.ceil(BOUNDARY_TOLERANCE * math.hypot(h, w)) if tolerance_px is None else tolerance_px
    scored = (a != schema.GT_IGNORE) & (b != schema.GT_IGNORE)
    ba, bb = boundary(a) & scored, boundary(b) & scored
    na, nb = int(ba.sum()), int(bb.sum())
    if na == 0 and nb == 0:
        return 1.0
    if na == 0 or nb == 0:
        return 0.0
    # distance of every pixel to the nearest boundary pixel of the other mask
    da = cv2.distanceTransform((~ba).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    db = cv2.distanceTransform((~bb).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    precision = float(np.count_nonzero(db[ba] <= tol)) / na
    recall = float(np.count_nonzero(da[bb] <= tol)) / nb
    return 0.0 if precision + recall == 0 else 2 * precision * recall / (precision + recall)


@dataclass(frozen=True)
class FrameAgreement:
    """Agreement on one frame.

    Attributes:
        name: frame name.
        iou, boundary_f, kappa: the three measures.
        counts: the confusion counts.
    """

    name: str
    iou: float
    boundary_f: float
    kappa: float
    counts: Counts


@dataclass(frozen=True)
class Agreement:
    """Agreement of two annotation files.

    Attributes:
        frames: per common frame, in the first file's order.
        only_a, only_b: frames with a mask in one file only.
        iou, kappa: over the pooled pixels; boundary_f: mean over frames.
    """

    frames: tuple[FrameAgreement, ...]
    only_a: tuple[str, ...]
    only_b: tuple[str, ...]
    iou: float
    boundary_f: float
    kappa: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "frames": [
                {"name": f.name, "iou": f.iou, "boundary_f": f.boundary_f, "kappa": f.kappa}
                for f in self.frames
            ],
            "only_a": list(self.only_a),
            "only_b": list(self.only_b),
            "overall": {"iou": self.iou, "boundary_f": self.boundary_f, "kappa": self.kappa},
        }


def agree(
    a: AnnotationFile | str | os.PathLike[str], b: AnnotationFile | str | os.PathLike[str]
) -> Agreement:
    """Agreement of annotation files ``a`` and ``b`` of one dataset.

    Raises:
        DatasetError: files of two datasets (name, size or version), or no
            frame with a mask in both.
    """
    fa = a if isinstance(a, AnnotationFile) else AnnotationFile.load(a)
    fb = b if isinstance(b, AnnotationFile) else AnnotationFile.load(b)
    ra, rb = fa.dataset, fb.dataset
    where = f"{fa.path or 'A'} and {fb.path or 'B'}"
    if (ra.name, ra.width, ra.height) != (rb.name, rb.width, rb.height):
        msg = (
            f"{where}: annotations of two datasets ({ra.name} {ra.width}x{ra.height}, "
            f"{rb.name} {rb.width}x{rb.height})"
        )
        raise DatasetError(msg)
    if ra.content_hash and rb.content_hash and ra.content_hash != rb.content_hash:
        msg = f"{where}: annotations of two versions of {ra.name} (content hashes differ)"
        raise DatasetError(msg)
    with_mask_a = [n for n, f in fa.frames.items() if f.has_mask]
    with_mask_b = {n for n, f in fb.frames.items() if f.has_mask}
    common = [n for n in with_mask_a if n in with_mask_b]
    if not common:
        msg = f"{where}: no frame holds a mask in both files"
        raise DatasetError(msg)
    frames = []
    total = Counts(0, 0, 0, 0)
    for name in common:
        ma, mb = fa.frames[name].mask(), fb.frames[name].mask()
        assert ma is not None and mb is not None
        c = counts(ma, mb)
        total = total + c
        frames.append(FrameAgreement(name, c.iou, boundary_f(ma, mb), c.kappa, c))
    return Agreement(
        frames=tuple(frames),
        only_a=tuple(n for n in with_mask_a if n not in with_mask_b),
        only_b=tuple(sorted(with_mask_b - set(with_mask_a))),
        iou=total.iou,
        boundary_f=float(np.mean([f.boundary_f for f in frames])),
        kappa=total.kappa,
    )


__all__ = [
    "BOUNDARY_TOLERANCE",
    "Agreement",
    "Counts",
    "FrameAgreement",
    "agree",
    "boundary",
    "boundary_f",
    "counts",
]
