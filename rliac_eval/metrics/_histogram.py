"""Compiled (numba) confusion histogram: counts of each code per label in one pass."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def label_counts(codes: np.ndarray, labels: np.ndarray, n_bins: int, copies: int) -> np.ndarray:
    """(2, n_bins) int64: pixels of label 0 and 1 per code; labels 2 and above are ignored.

    ``codes`` (uint8 or uint16, every value below ``n_bins``) and ``labels``
    are flat and of one length. Pixel i counts in copy ``i & (copies - 1)``
    of the histogram (``copies`` a power of two), so runs of one code (smooth
    maps) do not wait on one counter; every label from 2 up falls in the third
    row, which is dropped. Branch-free.
    """
    rows = 3 * n_bins
    sub = np.zeros(copies * rows, dtype=np.int64)
    nb = np.uint64(n_bins)
    mask = np.uint64(copies - 1)
    for i in range(codes.shape[0]):
        label = min(np.uint64(labels[i]), np.uint64(2))
        at = (np.uint64(i) & mask) * np.uint64(rows) + label * nb + np.uint64(codes[i])
        sub[at] += 1
    out = np.zeros((2, n_bins), dtype=np.int64)
    for k in range(copies):
        for row in range(2):
            base = k * rows + row * n_bins
            for c in range(n_bins):
                out[row, c] += sub[base + c]
    return out


__all__ = ["label_counts"]
