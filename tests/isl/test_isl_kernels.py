"""The compiled tree level against the vectorised numpy formula it replaces (float32, ties)."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rliac_eval.isl import _kernels


def numpy_best_split(
    codes: np.ndarray, y: np.ndarray, rows: np.ndarray, feats: np.ndarray, shift: int, nb: int,
    min_leaf: int,
) -> tuple[int, int]:  # fmt: skip
    """(feature or -1, bin) of one node by float32 histograms, cumulative sums and argmax."""
    m = feats.size
    vals = codes[feats][:, rows].astype(np.intp) >> shift
    key = (vals * 2 + y[rows]) + (np.arange(m) * 2 * nb)[:, None]
    hist = np.bincount(key.ravel(), minlength=m * nb * 2).reshape(m, nb, 2)
    cum = np.cumsum(hist[:, :-1, :], axis=1, dtype=np.float32)
    p_l = cum[..., 1]
    n_l = cum[..., 0] + p_l
    n_t, p_t = np.float32(rows.size), np.float32(y[rows].sum())
    n_r, p_r = n_t - n_l, p_t - p_l
    with np.errstate(divide="ignore", invalid="ignore"):
        score = p_l * p_l / n_l + (p_r * p_r) / n_r
    score[np.minimum(n_l, n_r) < min_leaf] = -np.inf
    arg = int(np.argmax(score))  # the first best: features in draw order, then bins
    best = score.ravel()[arg]
    parent = p_t * p_t / n_t
    b = arg % (nb - 1)
    if not (np.isfinite(best) and best > parent * np.float32(1 + 1e-6) + np.float32(1e-9)):
        return -1, ((b + 1) << shift) - 1
    return int(feats[arg // (nb - 1)]), ((b + 1) << shift) - 1


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 100_000),
    n_nodes=st.integers(1, 6),
    log_bins=st.integers(1, 8),
    shift=st.integers(0, 3),
    min_leaf=st.integers(1, 8),
    per_node=st.booleans(),
)
def test_level_splits_equal_the_numpy_formula(
    seed: int, n_nodes: int, log_bins: int, shift: int, min_leaf: int, per_node: bool
) -> None:
    rng = np.random.default_rng(seed)
    n_bins = 1 << log_bins
    shift = min(shift, log_bins - 1)
    nb = n_bins >> shift
    d, n = 6, 600
    codes = rng.integers(0, n_bins, size=(d, n)).astype(np.uint8)
    codes[3] = codes[1]  # identical features: ties across features
    codes[4] = (codes[0] // 2) * 2  # and across bins
    y = (rng.random(n) < rng.uniform(0.1, 0.9)).astype(np.uint8)
    y[codes[0] > n_bins // 2] = 1  # something to find
    sizes = rng.integers(2, 90, size=n_nodes)
    rows = rng.choice(n, size=int(sizes.sum()), replace=False).astype(np.int64)
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    yrows = y[rows].copy()
    cnt = sizes.astype(np.int64)
    npos = np.array([yrows[a:b].sum() for a, b in itertools.pairwise(offsets)])
    cand = np.flatnonzero(rng.random(n_nodes) < 0.8).astype(np.int64)
    m = int(rng.integers(1, d + 1))
    if per_node:  # any order: the first of equal scores in this order wins
        feats = np.stack([rng.permutation(d)[:m] for _ in cand]) if cand.size else np.zeros((0, m))
        feats = feats.reshape(-1, m)
        if feats.shape[0] == 1:
            feats = np.vstack([feats, feats])  # one row means "the same for every node"
    else:
        feats = np.sort(rng.choice(d, size=m, replace=False))[None, :]
    feats = feats.astype(np.int64)
    out_rows, out_y = np.empty_like(rows), np.empty_like(yrows)
    best_f = np.empty(cand.size, np.int64)
    best_b = np.empty(cand.size, np.int64)
    child_cnt = np.empty(2 * cand.size, np.int64)
    child_pos = np.empty(2 * cand.size, np.int64)
    n_split = _kernels.level_splits(
        codes, rows, yrows, offsets, cand, cnt, npos, feats, nb, shift, min_leaf,
        out_rows, out_y, best_f, best_b, child_cnt, child_pos,
    )  # fmt: skip
    k, at = 0, 0
    for i, c in enumerate(cand):
        node_rows = rows[offsets[c] : offsets[c + 1]]
        fs = feats[i] if feats.shape[0] > 1 else feats[0]
        f, b = numpy_best_split(codes, y, node_rows, fs, shift, nb, min_leaf)
        assert best_f[i] == f
        if f < 0:
            continue
        assert best_b[i] == b
        left = node_rows[codes[f, node_rows] <= b]
        right = node_rows[codes[f, node_rows] > b]
        assert child_cnt[2 * k] == left.size and child_cnt[2 * k + 1] == right.size
        assert child_pos[2 * k] == y[left].sum() and child_pos[2 * k + 1] == y[right].sum()
        np.testing.assert_array_equal(out_rows[at : at + left.size], left)  # order kept
        np.testing.assert_array_equal(out_rows[at + left.size : at + node_rows.size], right)
        np.testing.assert_array_equal(
            out_y[at : at + node_rows.size], y[out_rows[at : at + node_rows.size]]
        )
        at += node_rows.size
        k += 1
    assert n_split == k
