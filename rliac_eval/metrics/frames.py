"""Per-frame confusion histograms: the one state behind every saliency metric.

Each frame added keeps its own (2, n_bins) histogram (row 0 negative, row 1
positive pixels per code, :func:`~rliac_eval.metrics.counts.histogram`), so
that every figure of the benchmark comes from the same counts: the pooled
ROC and precision-recall curves from their sum, the mean frame AUC and the
MAE frame by frame, and a frame bootstrap (:mod:`rliac_eval.stats`) from
weighted sums of them, without reading a pixel twice.

Memory: a frame of an 8-bit map holds 2 x 256 int32 counts (2 KiB); a frame
of a 16-bit map (or a quantised float map) 2 x 65536 int32 counts (512 KiB),
so 300 frames of 16-bit maps hold 150 MiB. Counts are int32: a frame has
fewer than 2^31 pixels (checked); sums over frames are int64.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_eval.metrics.counts import (
    BINS_8BIT,
    BINS_16BIT,
    code_values,
    histogram_of,
    rebin,
)

_INT32_MAX = np.iinfo(np.int32).max


class FrameCounts:
    """Streaming state: one confusion histogram per frame, with the frame's name.

    ``update_counts`` adds a frame, :meth:`merge` appends another object's
    frames (shards evaluated elsewhere), :meth:`reset` forgets them all.
    Frames without a name are named by their position (``#0``, ``#1``, ...)
    when :meth:`frame_names` is read.
    """

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget every frame."""
        self.counts: list[np.ndarray] = []
        self.names: list[str | None] = []

    def __len__(self) -> int:
        return len(self.counts)

    def update(
        self,
        pred: np.ndarray,
        target: np.ndarray,
        mask: np.ndarray | None = None,
        *,
        frame: str | None = None,
    ) -> None:
        """Add one frame: a map (any shape) against its binary target."""
        self.update_counts(histogram_of(pred, target, mask), frame=frame)

    def update_counts(self, counts: np.ndarray, *, frame: str | None = None) -> None:
        """Add one frame's (2, n_bins) histogram from :func:`~rliac_eval.metrics.counts.histogram`."""
        counts = np.asarray(counts)
        if (
            counts.ndim != 2
            or counts.shape[0] != 2
            or counts.shape[1] not in (BINS_8BIT, BINS_16BIT)
        ):
            msg = f"Expected a (2, 256) or (2, 65536) histogram, but got {counts.shape}"
            raise EvaluationError(msg)
        if int(counts.sum()) > _INT32_MAX or int(counts.min(initial=0)) < 0:
            msg = f"Expected a frame's counts in 0..{_INT32_MAX}, but got a sum of {int(counts.sum())}"
            raise EvaluationError(msg)
        self.counts.append(counts.astype(np.int32))
        self.names.append(frame)

    def merge(self, other: FrameCounts) -> None:
        """Append the frames of ``other``."""
        self.counts.extend(other.counts)
        self.names.extend(other.names)

    @property
    def n_bins(self) -> int:
        """Bins of the finest frame (256, or 65536 once a 16-bit frame was added)."""
        return max((c.shape[1] for c in self.counts), default=BINS_8BIT)

    def frame_names(self) -> list[str]:
        """Name of every frame in the order added (unnamed ones as ``#<position>``).

        Raises:
            EvaluationError: a name added twice.
        """
        names = [n if n is not None else f"#{k}" for k, n in enumerate(self.names)]
        twice = [n for n, k in Counter(names).items() if k > 1]
        if twice:
            msg = f"Expected every frame once, but frame {twice[0]!r} was added {names.count(twice[0])} times"
            raise EvaluationError(msg)
        return names

    def stacked(self) -> np.ndarray:
        """(frames, 2, n_bins) int64: every frame's histogram on the finest bins.

        Raises:
            EvaluationError: no frame was added.
        """
        self._require()
        bins = self.n_bins
        return np.stack([rebin(c.astype(np.int64), bins) for c in self.counts])

    def compact(self) -> tuple[np.ndarray, np.ndarray]:
        """(frames, 2, k) int64 counts of the k codes some frame holds, and those codes.

        Codes no frame holds add nothing to any curve, so the ROC and PR
        figures of weighted sums of frames are the same on the compact
        array; for 16-bit maps it is what keeps a bootstrap affordable.
        """
        self._require()
        bins = self.n_bins
        seen = np.zeros(bins, dtype=bool)
        for c in self.counts:
            used = c.any(axis=0)
            if c.shape[1] == bins:
                seen |= used
            else:
                seen[np.flatnonzero(used) * 257] = True
        codes = np.flatnonzero(seen)
        out = np.stack([rebin(c.astype(np.int64), bins)[:, codes] for c in self.counts])
        return out, codes

    def pooled(self) -> np.ndarray:
        """(2, n_bins) int64: the sum over frames (the pooled histogram).

        Raises:
            EvaluationError: no frame was added.
        """
        self._require()
        bins = self.n_bins
        total = np.zeros((2, bins), dtype=np.int64)
        for c in self.counts:
            if c.shape[1] == bins:
                total += c
            else:
                total[:, np.arange(BINS_8BIT) * 257] += c
        return total

    def _require(self) -> None:
        if not self.counts:
            msg = "Expected at least one update before compute(), but got none"
            raise EvaluationError(msg)


def frame_auc(stacked: np.ndarray) -> np.ndarray:
    """(frames,) AUC of each frame's histogram (trapezoid); NaN where a class is absent.

    Args:
        stacked: (frames, 2, n_bins) counts, e.g. :meth:`FrameCounts.stacked`.
    """
    return auc_rows(np.asarray(stacked, dtype=np.float64))


def auc_rows(hist: np.ndarray) -> np.ndarray:
    """(rows,) area under the ROC curve of each (2, n_bins) histogram of ``hist``.

    The trapezoid over thresholds ``pred >= code``, highest first, written as
    ``sum_k neg_k (tp_k - pos_k / 2) / (P N)`` (``tp_k`` the positives at
    codes >= k): the same area as :func:`~rliac_eval.metrics.counts.auc_from_counts`
    for every row at once. NaN where a row has no positive or no negative.
    """
    neg = hist[:, 0, ::-1]
    pos = hist[:, 1, ::-1]
    n_pos = pos.sum(axis=1)
    n_neg = neg.sum(axis=1)
    tp = np.cumsum(pos, axis=1)
    area = np.einsum("ij,ij->i", neg, tp - 0.5 * pos)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where((n_pos > 0) & (n_neg > 0), area / (n_pos * n_neg), np.nan)


def max_f_rows(hist: np.ndarray, beta2: float) -> np.ndarray:
    """(rows,) best F-measure over thresholds of each (2, n_bins) histogram of ``hist``.

    ``F = (1 + b2) P R / (b2 P + R)`` equals ``(1 + b2) tp / (b2 pos + tp + fp)``,
    which needs no division by ``tp + fp`` (0 above the highest code seen).
    NaN where a row has no positive.
    """
    neg = hist[:, 0, ::-1]
    pos = hist[:, 1, ::-1]
    n_pos = pos.sum(axis=1, keepdims=True)
    tp = np.cumsum(pos, axis=1)
    fp = np.cumsum(neg, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = (1.0 + beta2) * tp / (beta2 * n_pos + tp + fp)
    best = np.nanmax(np.where(np.isfinite(f), f, 0.0), axis=1)
    return np.where(n_pos[:, 0] > 0, best, np.nan)


def frame_mae(stacked: np.ndarray) -> np.ndarray:
    """(frames,) mean |map - target| of each frame (values v / (n_bins - 1)); NaN for no pixel."""
    stacked = np.asarray(stacked)
    bins = stacked.shape[2]
    values = code_values(np.arange(bins), bins)
    err = stacked[:, 0, :] @ values + stacked[:, 1, :] @ (1.0 - values)
    pixels = stacked.sum(axis=(1, 2))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(pixels > 0, err / pixels, np.nan)


__all__ = ["FrameCounts", "auc_rows", "frame_auc", "frame_mae", "max_f_rows"]
