"""Compiled (numba) loops of the online forest: tree levels, binning, prediction.

Each kernel computes exactly what the numpy formulation documented in
:mod:`rliac_eval.isl.forest` computes, in the same floating-point types and
order of operations, so that a run gives the same trees and the same
predictions bit for bit; only the Python overhead of one numpy call per level
and tree (dozens a tree, hundreds a prediction) is gone. Random draws stay in
Python (:mod:`numpy.random`), so a forest's random stream is the same too.

Numba compiles them on first use and caches the machine code beside this file
(``__pycache__``), so a new process pays the compile time only once.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# numba divides two float32 in float64; rounding every step back to float32
# gives the correctly rounded float32 result (float64 has more than 2 x 24 + 2
# bits), i.e. what numpy's float32 arithmetic gives.
_F32 = np.float32
_F32_INF = np.float32(np.inf)


@njit(cache=True, nogil=True)
def level_splits(
    codes_t: np.ndarray,
    rows: np.ndarray,
    yrows: np.ndarray,
    offsets: np.ndarray,
    cand: np.ndarray,
    cnt: np.ndarray,
    npos: np.ndarray,
    feats: np.ndarray,
    nb: int,
    shift: int,
    min_leaf: int,
    out_rows: np.ndarray,
    out_y: np.ndarray,
    best_f: np.ndarray,
    best_b: np.ndarray,
    child_cnt: np.ndarray,
    child_pos: np.ndarray,
) -> int:
    """Best Gini split of every candidate node of a level and the next level's rows.

    The rows of node c are ``rows[offsets[c]:offsets[c + 1]]`` (their labels
    in ``yrows``). For candidate ``cand[i]`` the features ``feats[i]`` (or
    ``feats[0]`` when ``feats`` has one row) are tried in order, and bins
    ``b = 0 .. nb - 2`` of ``code >> shift`` (``code <= b`` goes left) in
    order (``nb`` bins after the shift); the first best score ``p_l^2 / n_l + p_r^2 / n_r`` (float32) wins,
    among splits leaving at least ``min_leaf`` rows on each side, if it
    beats the parent's ``p^2 / n`` by a relative 1e-6 (plus 1e-9).

    Writes, per candidate, the split feature (``best_f``, -1 for none) and the
    bin in unshifted codes (``best_b``); per split node, in node order, its
    left then right children's counts (``child_cnt``, ``child_pos``) and rows
    (``out_rows``, ``out_y``, each node's order kept). Returns the number of
    split nodes.
    """
    hist = np.zeros(2 * nb, dtype=np.int64)  # (bin, label) pairs
    ushift = np.uint32(shift)
    n_cand = cand.shape[0]
    per_node = feats.shape[0] > 1
    m = feats.shape[1]
    write = 0
    n_split = 0
    for i in range(n_cand):
        c = cand[i]
        a0 = offsets[c]
        a1 = offsets[c + 1]
        n_t = _F32(cnt[c])
        p_t = _F32(npos[c])
        best = -_F32_INF
        skip_below = -np.inf
        bj = 0
        bb = 0
        b0 = 0
        b1 = 0
        frow = i if per_node else 0
        n_rows = a1 - a0
        for jj in range(m):
            feature_codes = codes_t[feats[frow, jj]]
            for idx in range(a0, a1):
                # unsigned indices: no negative-index wraparound test in the hot loop
                code = np.uint32(feature_codes[np.uint64(rows[idx])]) >> ushift
                hist[np.uint64((code << np.uint32(1)) | np.uint32(yrows[idx]))] += 1
            c0 = 0
            c1 = 0
            for b in range(nb - 1):
                c0 += hist[2 * b]
                c1 += hist[2 * b + 1]
                hist[2 * b] = 0  # cleared as read: ready for the next feature
                hist[2 * b + 1] = 0
                n_left = c0 + c1
                if n_left < min_leaf or n_rows - n_left < min_leaf:
                    continue  # -inf: never better (counts are exact in float32)
                # The exact score S = p_l^2/n_l + p_r^2/n_r, without dividing: the float32
                # score is within 3 ulps (1.8e-7) of S, so S < 0.999999 best cannot beat best.
                pl = np.float64(c1)
                pr = np.float64(npos[c] - c1)
                nl = np.float64(n_left)
                nr = np.float64(n_rows - n_left)
                if pl * pl * nr + pr * pr * nl < skip_below * (nl * nr):
                    continue
                p_l = _F32(c1)
                n_l = _F32(_F32(c0) + p_l)
                n_r = _F32(n_t - n_l)
                p_r = _F32(p_t - p_l)
                score = _F32(_F32(_F32(p_l * p_l) / n_l) + _F32(_F32(p_r * p_r) / n_r))
                if score > best:
                    best = score
                    skip_below = np.float64(best) * (1.0 - 1e-6)
                    bj = jj
                    bb = b
                    b0 = c0
                    b1 = c1
            hist[2 * nb - 2] = 0
            hist[2 * nb - 1] = 0
        parent = _F32(_F32(p_t * p_t) / n_t)
        limit = _F32(_F32(parent * _F32(1.0 + 1e-6)) + _F32(1e-9))
        if not (np.isfinite(best) and best > limit):
            best_f[i] = -1
            best_b[i] = ((bb + 1) << shift) - 1
            continue
        f = feats[frow, bj]
        b_orig = ((bb + 1) << shift) - 1
        best_f[i] = f
        best_b[i] = b_orig
        n_left = b0 + b1
        child_cnt[2 * n_split] = n_left
        child_pos[2 * n_split] = b1
        child_cnt[2 * n_split + 1] = (a1 - a0) - n_left
        child_pos[2 * n_split + 1] = npos[c] - b1
        left = write
        right = write + n_left
        chosen = codes_t[f]
        for idx in range(a0, a1):
            r = rows[idx]
            go = int(chosen[np.uint64(r)] > b_orig)  # no branch: the side is a coin toss
            at = left + go * (right - left)
            out_rows[at] = r
            out_y[at] = yrows[idx]
            left += 1 - go
            right += go
        write = right
        n_split += 1
    return n_split


@njit(cache=True, nogil=True)
def _less(a: float, b: float) -> bool:
    # numpy's sort order: NaN after every number
    return a < b or (b != b and a == a)


@njit(cache=True, nogil=True)
def bin_rows(
    X: np.ndarray, rows: np.ndarray, edges: np.ndarray, codes: np.ndarray, columns: np.ndarray
) -> None:
    """``codes[j, columns[k]] = searchsorted(edges[j], X[rows[k], j], side="left")``.

    Compared in float64, as numpy compares a float32 edge with a float64 value.
    """
    n_edges = edges.shape[1]
    for k in range(rows.shape[0]):
        r = rows[k]
        col = columns[k]
        for j in range(X.shape[1]):
            x = np.float64(X[r, j])
            lo = 0
            hi = n_edges
            while lo < hi:
                mid = (lo + hi) >> 1
                if _less(np.float64(edges[j, mid]), x):
                    lo = mid + 1
                else:
                    hi = mid
            codes[j, col] = lo


@njit(cache=True, nogil=True)
def tree_leaves(
    X: np.ndarray, feature: np.ndarray, threshold: np.ndarray, left: np.ndarray, right: np.ndarray
) -> np.ndarray:
    """Leaf reached by every row of ``X`` in one tree (``x <= threshold`` goes left)."""
    n = X.shape[0]
    out = np.empty(n, dtype=np.int64)
    for i in range(n):
        node = 0
        while feature[node] >= 0:
            node = left[node] if X[i, feature[node]] <= threshold[node] else right[node]
        out[i] = node
    return out


@njit(cache=True, nogil=True)
def forest_sum(
    X: np.ndarray,
    roots: np.ndarray,
    feature: np.ndarray,
    threshold: np.ndarray,
    left: np.ndarray,
    right: np.ndarray,
    value: np.ndarray,
    out: np.ndarray,
) -> None:
    """``out[i]`` = sum over the packed trees, in order, of row i's leaf value (float64).

    Trees are packed one after the other (tree t's root is ``roots[t]``,
    child indices absolute); the sum runs tree by tree as ``p += tree.predict(X)``.
    """
    n = X.shape[0]
    for i in range(n):
        acc = 0.0
        for t in range(roots.shape[0]):
            node = roots[t]
            while feature[node] >= 0:
                node = left[node] if X[i, feature[node]] <= threshold[node] else right[node]
            acc += np.float64(value[node])
        out[i] = acc


__all__ = ["bin_rows", "forest_sum", "level_splits", "tree_leaves"]
