"""Confusion histograms per threshold: shared by every metric and by the saliency job.

A saliency map is first turned into integer *codes* (its 8- or 16-bit grey
level) and the ground truth into *labels* (0 negative, 1 positive, 2 ignore).
One pass over the pixels (a compiled loop, :mod:`rliac_eval.metrics._histogram`)
then gives, for each code, how many negative and positive pixels carry it
(int64 counts, exact); a reversed cumulative sum gives true and false positives at
every threshold ``pred >= code``. This is exact for 8- and 16-bit maps and
costs constant memory however many frames are added.
"""

from __future__ import annotations

import numpy as np

from rliac_data.errors import EvaluationError

#: Number of bins of an 8-bit map (exact).
BINS_8BIT = 256
#: Number of bins of a 16-bit map (exact); float maps are quantised to it.
BINS_16BIT = 65536

NEGATIVE = 0
POSITIVE = 1
IGNORE = 2


def to_codes(pred: np.ndarray) -> tuple[np.ndarray, int]:
    """Integer codes and bin count of a saliency map.

    Args:
        pred: map of any shape; uint8 (0..255), uint16 (0..65535), bool, an
            integer type with values in 0..65535, or float in [0, 1].

    Returns:
        (codes, n_bins): codes are uint8 for 256 bins, uint16 for 65536 bins.
        Float maps are quantised as ``rint(pred * 65535)`` (error <= 7.6e-6).

    Raises:
        EvaluationError: NaN values, floats outside [0, 1] or integers
            outside 0..65535.
    """
    pred = np.asarray(pred)
    if pred.dtype == np.uint8:
        return pred, BINS_8BIT
    if pred.dtype == np.uint16:
        return pred, BINS_16BIT
    if pred.dtype == np.bool_:
        return pred.view(np.uint8), BINS_8BIT
    if pred.size == 0:
        return pred.astype(np.uint8), BINS_8BIT
    if np.issubdtype(pred.dtype, np.integer):
        lo, hi = int(pred.min()), int(pred.max())
        if lo < 0 or hi > BINS_16BIT - 1:
            msg = f"Expected integer saliency values in 0..65535, but got {lo}..{hi}"
            raise EvaluationError(msg)
        if hi <= BINS_8BIT - 1:
            return pred.astype(np.uint8), BINS_8BIT
        return pred.astype(np.uint16), BINS_16BIT
    if np.issubdtype(pred.dtype, np.floating):
        flo, fhi = float(np.min(pred)), float(np.max(pred))
        if np.isnan(flo) or np.isnan(fhi):
            msg = "Expected a saliency map without NaN, but got NaN values"
            raise EvaluationError(msg)
        if flo < 0.0 or fhi > 1.0:
            msg = f"Expected float saliency values in [0, 1], but got {flo:g}..{fhi:g}"
            raise EvaluationError(msg)
        codes = np.rint(pred * float(BINS_16BIT - 1)).astype(np.uint16)
        return codes, BINS_16BIT
    msg = f"Expected a numeric saliency map, but got dtype {pred.dtype}"
    raise EvaluationError(msg)


def to_labels(target: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """Labels (0 negative, 1 positive, 2 ignore) of a binary target.

    Args:
        target: bool or 0/1 integers, the ground truth (1 = salient).
        mask: optional bool array, True where the pixel counts.

    Raises:
        EvaluationError: target values other than 0 and 1.
    """
    target = np.asarray(target)
    if target.dtype != np.bool_:
        if target.size and (target.min() < 0 or target.max() > 1):
            msg = (
                "Expected `target` to be binary (bool or 0/1), but got values in "
                f"{target.min()}..{target.max()}"
            )
            raise EvaluationError(msg)
        target = target.astype(np.bool_)
    labels = target.astype(np.uint8)
    if mask is not None:
        mask = np.asarray(mask, dtype=np.bool_)
        if mask.shape != labels.shape:
            msg = f"Expected `mask` of shape {labels.shape}, but got {mask.shape}"
            raise EvaluationError(msg)
        labels[~mask] = IGNORE
    return labels


def histogram(codes: np.ndarray, labels: np.ndarray, n_bins: int) -> np.ndarray:
    """Counts of negative (row 0) and positive (row 1) pixels per code.

    Args:
        codes: integer codes from :func:`to_codes`.
        labels: uint8 labels from :func:`to_labels` (2 = ignored), same shape.
        n_bins: 256 or 65536.

    Returns:
        int64 array of shape (2, n_bins).
    """
    if codes.shape != labels.shape:
        msg = f"Expected a map of shape {labels.shape}, but got {codes.shape}"
        raise EvaluationError(msg)
    if n_bins not in (BINS_8BIT, BINS_16BIT) or np.iinfo(codes.dtype).max >= n_bins:
        msg = f"Expected uint8 codes for 256 bins or uint16 for 65536, but got {codes.dtype} for {n_bins}"
        raise EvaluationError(msg)
    from rliac_eval.metrics._histogram import label_counts

    # one pass, no index array: four copies of a 256-bin histogram fit in L1
    copies = 4 if n_bins == BINS_8BIT else 1
    flat_labels = np.ascontiguousarray(labels).reshape(-1)
    if flat_labels.dtype != np.uint8:
        flat_labels = flat_labels.astype(np.uint8)
    return label_counts(np.ascontiguousarray(codes).reshape(-1), flat_labels, n_bins, copies)


def rebin(counts: np.ndarray, n_bins: int) -> np.ndarray:
    """Counts of 256 bins moved to 65536 bins (code * 257), exactly.

    The mapping v8 -> 257 * v8 is the one of 8-bit to 16-bit images, so maps
    of both depths share thresholds on one scale.
    """
    if counts.shape[1] == n_bins:
        return counts
    if counts.shape[1] != BINS_8BIT or n_bins != BINS_16BIT:
        msg = f"Expected to rebin 256 bins to 65536, but got {counts.shape[1]} to {n_bins}"
        raise EvaluationError(msg)
    out = np.zeros((2, n_bins), dtype=np.int64)
    out[:, np.arange(BINS_8BIT) * 257] = counts
    return out


def add_counts(a: np.ndarray | None, b: np.ndarray) -> np.ndarray:
    """Sum of two count arrays, rebinned to the finer of the two."""
    if a is None:
        return b.copy()
    n_bins = max(a.shape[1], b.shape[1])
    return rebin(a, n_bins) + rebin(b, n_bins)


def cumulative(counts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """True / false positives at each threshold, highest threshold first.

    Args:
        counts: (2, n_bins) from :func:`histogram`.

    Returns:
        (tp, fp, codes): int64 arrays over the codes that occur at least once,
        in decreasing order; tp[k] counts positives with code >= codes[k].
    """
    neg = counts[0, ::-1]
    pos = counts[1, ::-1]
    codes = np.arange(counts.shape[1] - 1, -1, -1)
    tp = np.cumsum(pos)
    fp = np.cumsum(neg)
    seen = (pos + neg) > 0
    return tp[seen], fp[seen], codes[seen]


def code_values(codes: np.ndarray, n_bins: int) -> np.ndarray:
    """Codes as map values in [0, 1] (float64)."""
    return codes.astype(np.float64) / float(n_bins - 1)


def totals(counts: np.ndarray) -> tuple[int, int]:
    """(positives, negatives) counted in ``counts``."""
    return int(counts[1].sum()), int(counts[0].sum())


def auc_from_counts(counts: np.ndarray) -> float:
    """Area under the ROC curve (trapezoid), NaN when a class is absent."""
    n_pos, n_neg = totals(counts)
    if n_pos == 0 or n_neg == 0:
        return float("nan")
    tp, fp, _ = cumulative(counts)
    tpr = np.concatenate([[0.0], tp / n_pos])
    fpr = np.concatenate([[0.0], fp / n_neg])
    return float(np.trapezoid(tpr, fpr))


def mae_from_counts(counts: np.ndarray) -> float:
    """Mean absolute error between map values in [0, 1] and the 0/1 target."""
    n_pos, n_neg = totals(counts)
    if n_pos + n_neg == 0:
        return float("nan")
    values = code_values(np.arange(counts.shape[1]), counts.shape[1])
    err = counts[0] @ values + counts[1] @ (1.0 - values)
    return float(err / (n_pos + n_neg))


def histogram_of(
    pred: np.ndarray, target: np.ndarray, mask: np.ndarray | None = None
) -> np.ndarray:
    """Confusion histogram of one map against a binary target."""
    codes, n_bins = to_codes(pred)
    labels = to_labels(target, mask)
    return histogram(codes, labels, n_bins)


__all__ = [
    "BINS_8BIT",
    "BINS_16BIT",
    "IGNORE",
    "NEGATIVE",
    "POSITIVE",
    "PooledCounts",
    "add_counts",
    "auc_from_counts",
    "code_values",
    "cumulative",
    "histogram",
    "histogram_of",
    "mae_from_counts",
    "rebin",
    "to_codes",
    "to_labels",
    "totals",
]


class PooledCounts:
    """Streaming state shared by the pooled metrics: one confusion histogram.

    The whole state is ``counts`` ((2, n_bins) int64, or None before the first
    update); :meth:`reset` restores it, :meth:`merge` adds another object's
    state (for shards evaluated in other processes).
    """

    def __init__(self) -> None:
        self.counts: np.ndarray | None = None

    def reset(self) -> None:
        """Forget every update."""
        self.counts = None

    def update(self, pred: np.ndarray, target: np.ndarray, mask: np.ndarray | None = None) -> None:
        """Add one map (any shape) against its binary target."""
        self.update_counts(histogram_of(pred, target, mask))

    def update_counts(self, counts: np.ndarray) -> None:
        """Add a confusion histogram from :func:`histogram`."""
        self.counts = add_counts(self.counts, counts)

    def merge(self, other: PooledCounts) -> None:
        """Add the state of ``other`` (same metric type)."""
        if other.counts is not None:
            self.update_counts(other.counts)

    def _require_counts(self) -> np.ndarray:
        if self.counts is None:
            msg = "Expected at least one update before compute(), but got none"
            raise EvaluationError(msg)
        return self.counts
