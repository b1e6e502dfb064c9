"""The online random forest of ISL (PAPER.md section 3).

:class:`OnlineForest` keeps a bounded dataset of labelled feature vectors and,
at each :meth:`OnlineForest.partial_fit`, appends one frame's samples and
retrains a few randomly chosen trees of its ensemble on a random part of the
whole dataset. Prediction is the mean over the fitted trees of the leaf's
positive fraction.

Two tree builders share one prediction path (``x[feature] <= threshold`` goes
left, as in scikit-learn):

- ``tree_method="hist"`` (default): Gini trees grown level by level on
  features quantised into ``n_bins`` quantile bins (uint8 codes), with the
  split search done by histograms (``numpy.bincount``). Split thresholds are
  stored as raw feature values (the bin's upper edge), so trees never depend
  on the current binning and prediction needs no binning.
- ``tree_method="exact"``: scikit-learn's :class:`~sklearn.tree.DecisionTreeClassifier`
  on the raw float32 features, the reference for accuracy and speed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.exceptions import NotFittedError

from rliac_data.errors import EvaluationError

Variant = Literal["paper", "reference"]
Auto = Literal["auto"]
TreeMethod = Literal["hist", "exact"]

#: Hyperparameters of each variant; "auto" in ``OnlineForest`` means "the variant's value".
VARIANT_DEFAULTS: dict[str, dict[str, Any]] = {
    "paper": {
        "n_trees": 50,
        "samples_per_frame": 500,
        "max_samples": 100_000,
        "trees_per_update": 4,
        "subsample": 0.7,
        "max_depth": 12,
        "min_samples_leaf": 5,
        "min_samples_split": 10,
        "max_features": "sqrt",
    },
    "reference": {
        "n_trees": 50,
        "samples_per_frame": None,
        "max_samples": None,
        "trees_per_update": 1,
        "subsample": 1.0,
        "max_depth": 10,
        "min_samples_leaf": 1,
        "min_samples_split": 10,
        "max_features": None,
    },
}

_HIST_CHUNK = 1 << 22  # elements of one histogram block: bounds the memory of a level
_KEY_CHUNK = 1 << 23  # histogram keys (rows x features) computed at once


@dataclass(frozen=True)
class TreeArrays:
    """One binary tree as flat arrays (node 0 is the root).

    Attributes:
        feature: int32 split feature per node, -1 at leaves.
        threshold: float32 split value: ``x[feature] <= threshold`` goes left.
        left, right: int32 child indices, -1 at leaves.
        value: float32 fraction of positive (salient) training samples per node.
    """

    feature: np.ndarray
    threshold: np.ndarray
    left: np.ndarray
    right: np.ndarray
    value: np.ndarray

    @property
    def node_count(self) -> int:
        """Number of nodes."""
        return int(self.feature.shape[0])

    def depth(self) -> int:
        """Depth of the tree (a single leaf has depth 0)."""
        depth = np.zeros(self.node_count, dtype=np.int64)
        for i in range(self.node_count):  # children always follow their parent
            if self.left[i] >= 0:
                depth[self.left[i]] = depth[self.right[i]] = depth[i] + 1
        return int(depth.max())

    def apply(self, X: np.ndarray) -> np.ndarray:
        """Leaf index reached by each row of ``X`` (n x d)."""
        node = np.zeros(X.shape[0], dtype=np.int64)
        rows = np.arange(X.shape[0])
        active = rows
        while active.size:
            nd = node[active]
            feat = self.feature[nd]
            inner = feat >= 0
            active, nd, feat = active[inner], nd[inner], feat[inner]
            if not active.size:
                break
            go_left = X[active, feat] <= self.threshold[nd]
            node[active] = np.where(go_left, self.left[nd], self.right[nd])
        return node

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Positive fraction of the leaf reached by each row of ``X``."""
        return self.value[self.apply(X)]


def quantile_edges(X: np.ndarray, n_bins: int) -> np.ndarray:
    """Per-feature bin edges (d x (n_bins - 1), float32) at the quantiles of ``X`` (n x d)."""
    qs = np.linspace(0.0, 1.0, n_bins + 1)[1:-1]
    return np.quantile(X, qs, axis=0).T.astype(np.float32, copy=False)


def bin_codes(X: np.ndarray, edges: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Feature-major uint8 codes (d x n): the number of a feature's edges below each value.

    Args:
        X: n x d features.
        edges: d x (n_bins - 1) sorted bin edges.
        out: optional d x n uint8 array to fill.

    Returns:
        ``out``: ``code <= b`` exactly when ``x <= edges[feature, b]``.
    """
    n, d = X.shape
    codes = np.empty((d, n), dtype=np.uint8) if out is None else out
    block = 8192
    for a in range(0, n, block):
        xt = np.ascontiguousarray(X[a : a + block].T)
        for j in range(d):
            codes[j, a : a + block] = np.searchsorted(edges[j], xt[j], side="left")
    return codes


def grow_hist_tree(
    codes_t: np.ndarray,
    y: np.ndarray,
    rows: np.ndarray,
    edges: np.ndarray,
    rng: np.random.Generator,
    *,
    max_features: int,
    max_depth: int | None,
    min_samples_leaf: int,
    min_samples_split: int,
    n_bins: int,
    feature_sampling: str = "level",
) -> TreeArrays:
    """Grow one Gini tree level by level on binned features.

    Each level draws ``max_features`` features (for the whole level with
    ``feature_sampling="level"``, as XGBoost's ``colsample_bylevel``; for each
    node with ``"node"``, as a classic random forest) and finds every node's
    best split from histograms. Nodes with few samples use coarser bins
    (adjacent bins merged), since they cannot use the resolution anyway.

    Args:
        codes_t: d x n uint8 bin codes of the whole dataset (feature-major).
        y: n labels in {0, 1}.
        rows: indices of the training rows of this tree.
        edges: d x (n_bins - 1) float32 bin edges (thresholds come from them).
        rng: random generator (feature draws).
        max_features: features drawn without replacement per level or node.
        max_depth: depth limit, None for none.
        min_samples_leaf: smallest child a split may leave.
        min_samples_split: smallest node that may be split.
        n_bins: number of bins of the codes, a power of two.
        feature_sampling: "level" or "node".

    Returns:
        The tree, thresholds in raw feature units.
    """
    levels: list[tuple[np.ndarray, ...]] = []
    n_nodes = 0  # nodes of the levels before this one
    rows = np.sort(rows).astype(np.int64)
    pos = np.zeros(rows.size, dtype=np.int32)  # node of each row within the level
    yr = y[rows].astype(np.int32)
    depth = 0
    smallest = max(min_samples_split, 2 * min_samples_leaf, 2)
    k = 1
    while True:
        cnt = np.bincount(pos, minlength=k)
        npos = np.bincount(pos, weights=yr, minlength=k)
        can = (cnt >= smallest) & (npos > 0) & (npos < cnt)
        if max_depth is not None and depth >= max_depth:
            can[:] = False
        best_f = np.full(k, -1, dtype=np.int64)
        best_b = np.zeros(k, dtype=np.int64)
        cand = np.flatnonzero(can)
        go_right = np.zeros(0, dtype=bool)
        if cand.size:
            if cand.size < k:  # rows of nodes that cannot split are done
                in_cand = can[pos]
                rows, yr = rows[in_cand], yr[in_cand]
                pos = (np.cumsum(can, dtype=np.int32) - 1)[pos[in_cand]]
            f_c, b_c, go_right = _best_splits(
                codes_t, rows, pos, yr, cnt[cand], npos[cand], rng,
                max_features, min_samples_leaf, n_bins, feature_sampling,
            )  # fmt: skip
            best_f[cand], best_b[cand] = f_c, b_c
        split = best_f >= 0
        n_split = int(split.sum())
        thr = np.zeros(k, dtype=np.float32)
        thr[split] = edges[best_f[split], best_b[split]]
        lch = np.full(k, -1, dtype=np.int64)
        lch[split] = n_nodes + k + 2 * np.arange(n_split)
        levels.append((best_f, thr, lch, npos / np.maximum(cnt, 1)))
        if not n_split:
            break
        # rows are now indexed by candidate; children of split candidates form the next level
        split_c = best_f[cand] >= 0
        keep = split_c[pos]
        if not keep.all():
            rows, pos, yr, go_right = rows[keep], pos[keep], yr[keep], go_right[keep]
        pos = 2 * (np.cumsum(split_c, dtype=np.int32) - 1)[pos] + go_right.astype(np.int32)
        n_nodes += k
        k = 2 * n_split
        depth += 1
    # node ids: levels are numbered consecutively, children in order of their parents
    feature = np.concatenate([lv[0] for lv in levels]).astype(np.int32)
    threshold = np.concatenate([lv[1] for lv in levels])
    left = np.concatenate([lv[2] for lv in levels]).astype(np.int32)
    right = np.where(left >= 0, left + 1, -1).astype(np.int32)
    value = np.concatenate([lv[3] for lv in levels]).astype(np.float32)
    return TreeArrays(feature, threshold, left, right, value)


def _best_splits(
    codes_t: np.ndarray,
    rows: np.ndarray,
    pos: np.ndarray,
    yr: np.ndarray,
    cnt: np.ndarray,
    npos: np.ndarray,
    rng: np.random.Generator,
    max_features: int,
    min_samples_leaf: int,
    n_bins: int,
    feature_sampling: str,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Best Gini split of each node and the side each row goes to.

    Args:
        codes_t: d x n uint8 codes.
        rows, pos, yr: dataset row, node (0..k-1, int32) and label (int32) of each row.
        cnt, npos: the k nodes' sample and positive counts.
        rng, max_features, min_samples_leaf, n_bins, feature_sampling: as in
            :func:`grow_hist_tree`.

    Returns:
        (feature per node, -1 where no split helps; bin b of ``code <= b``;
        per row, whether it goes right under its node's split).
    """
    n_features = codes_t.shape[0]
    m = max_features
    k = cnt.size
    best_f = np.full(k, -1, dtype=np.int64)
    best_b = np.zeros(k, dtype=np.int64)
    go_right = np.zeros(rows.size, dtype=bool)
    # merge adjacent bins where nodes are small: about one bin per sample
    shift = max(0, int(np.log2(n_bins)) - int(np.ceil(np.log2(max(rows.size / k, 2.0)))))
    nb = n_bins >> shift
    # features per block, so that one block's keys stay within _KEY_CHUNK elements
    block = max(1, min(m, _KEY_CHUNK // max(1, rows.size)))
    nodes_per_chunk = max(1, _HIST_CHUNK // (2 * block * nb))
    per_level = feature_sampling == "level" or m >= n_features
    level_feats = np.sort(rng.choice(n_features, size=m, replace=False)) if per_level else None
    level_codes = None
    if level_feats is not None:
        level_codes = codes_t if m == n_features else codes_t[level_feats]
    for a in range(0, k, nodes_per_chunk):
        b_end = min(k, a + nodes_per_chunk)
        kc = b_end - a
        if a == 0 and b_end == k:
            sel: slice | np.ndarray = slice(None)
            local = pos
        else:
            sel = np.flatnonzero((pos >= a) & (pos < b_end))
            local = pos[sel] - np.int32(a)
        r = rows[sel]
        if level_feats is not None:
            feats = np.broadcast_to(level_feats, (kc, m))
        else:
            feats = np.argpartition(rng.random((kc, n_features)), m - 1, axis=1)[:, :m]
        n_t = cnt[a:b_end].astype(np.float32)[:, None, None]
        p_t = npos[a:b_end].astype(np.float32)[:, None, None]
        best = np.full(kc, -np.inf, dtype=np.float32)
        j = np.zeros(kc, dtype=np.int64)
        b = np.zeros(kc, dtype=np.int64)
        vals = np.empty((0, 0), dtype=np.uint8)
        for f0 in range(0, m, block):
            f1 = min(m, f0 + block)
            mb = f1 - f0
            if level_codes is not None:
                vals = np.take(level_codes[f0:f1], r, axis=1)
            else:
                vals = codes_t[feats[local, f0:f1].T, r[None, :]]
            key = vals.astype(np.intp)  # bincount's own type: no conversion pass
            if shift:
                key >>= shift
            key <<= 1
            key += local * (mb * nb * 2) + yr[sel]
            key += (np.arange(mb, dtype=np.intp) * (nb * 2))[:, None]
            hist = np.bincount(key.ravel(), minlength=kc * mb * nb * 2).reshape(kc, mb, nb, 2)
            cum = np.cumsum(hist[:, :, :-1, :], axis=2, dtype=np.float32)  # exact below 2**24
            p_l = cum[..., 1]
            n_l = cum[..., 0]
            n_l += p_l
            n_r = n_t - n_l
            p_r = p_t - p_l
            # minimising the children's weighted Gini = maximising p_l^2/n_l + p_r^2/n_r
            with np.errstate(divide="ignore", invalid="ignore"):
                score = p_l * p_l
                score /= n_l
                p_r *= p_r
                p_r /= n_r
                score += p_r
            score[np.minimum(n_l, n_r) < min_samples_leaf] = -np.inf
            flat_score = score.reshape(kc, -1)
            arg = np.argmax(flat_score, axis=1)
            top = flat_score[np.arange(kc), arg]
            better = top > best
            best[better] = top[better]
            j[better] = f0 + arg[better] // (nb - 1)
            b[better] = arg[better] % (nb - 1)
        parent = (p_t * p_t / n_t).ravel()
        ok = np.isfinite(best) & (best > parent * (1 + 1e-6) + 1e-9)
        b_orig = ((b + 1) << shift) - 1
        chosen = feats[np.arange(kc), j]
        best_f[a:b_end] = np.where(ok, chosen, -1)
        best_b[a:b_end] = b_orig
        if block >= m:  # the codes of the chosen features are at hand
            row_codes = vals[j[local], np.arange(local.size)]
        else:
            row_codes = codes_t[chosen[local], r]
        go_right[sel] = row_codes > b_orig[local]
    return best_f, best_b, go_right


def _from_sklearn(tree: Any, classes: np.ndarray) -> TreeArrays:
    """Flat arrays of a fitted scikit-learn tree (positive class = 1)."""
    t = tree.tree_
    counts = t.value[:, 0, :]
    if classes.size == 1:
        pos = np.full(t.node_count, float(classes[0] == 1), dtype=np.float32)
    else:
        pos = (counts[:, 1] / counts.sum(axis=1)).astype(np.float32)
    inner = t.children_left >= 0
    # float32 inputs: x <= t (float64) exactly when x <= t rounded down to float32
    thr = t.threshold.astype(np.float32)
    up = thr.astype(np.float64) > t.threshold
    thr[up] = np.nextafter(thr[up], np.float32(-np.inf))
    return TreeArrays(
        feature=np.where(inner, t.feature, -1).astype(np.int32),
        threshold=thr,
        left=t.children_left.astype(np.int32),
        right=t.children_right.astype(np.int32),
        value=pos,
    )


class OnlineForest(ClassifierMixin, BaseEstimator):
    """Random forest retrained a few trees at a time on a bounded dataset.

    Every hyperparameter left as "auto" takes the value of ``variant``
    (see :data:`VARIANT_DEFAULTS`): ``"paper"`` = 50 trees, 500 samples per
    frame, dataset capped at 100,000 (random removal), 4 trees retrained per
    update on a random 70% of the dataset, sqrt(d) features per node;
    ``"reference"`` = the authors' code: 1 tree per update on the whole
    dataset, no cap, depth 10, nodes of fewer than 10 samples not split, all
    features at each node.

    Args:
        n_trees: trees in the ensemble.
        samples_per_frame: random samples kept from each ``partial_fit`` call
            (None: all).
        max_samples: dataset cap; beyond it random old samples are replaced
            (None: no cap).
        trees_per_update: trees retrained by each ``partial_fit``.
        subsample: fraction of the dataset each retrained tree sees (without
            replacement).
        max_depth: tree depth limit (None: none).
        min_samples_leaf: smallest leaf.
        min_samples_split: smallest node that is split.
        max_features: features tried per node: "sqrt", an int, or None (all).
        variant: "paper" or "reference".
        tree_method: "hist" (binned trees, fast) or "exact" (scikit-learn trees).
        n_bins: quantile bins per feature for "hist" (a power of two, 2..256).
        feature_sampling: "hist" trees draw ``max_features`` per tree level
            ("level", fast) or per node ("node", the classic forest).
        random_state: seed.
    """

    def __init__(
        self,
        n_trees: int | Auto = "auto",
        samples_per_frame: int | Auto | None = "auto",
        max_samples: int | Auto | None = "auto",
        trees_per_update: int | Auto = "auto",
        subsample: float | Auto = "auto",
        max_depth: int | Auto | None = "auto",
        min_samples_leaf: int | Auto = "auto",
        min_samples_split: int | Auto = "auto",
        max_features: int | str | None = "auto",
        variant: Variant = "paper",
        tree_method: TreeMethod = "hist",
        n_bins: int = 64,
        feature_sampling: Literal["level", "node"] = "level",
        random_state: int | None = None,
    ) -> None:
        self.n_trees = n_trees
        self.samples_per_frame = samples_per_frame
        self.max_samples = max_samples
        self.trees_per_update = trees_per_update
        self.subsample = subsample
        self.max_depth = max_depth
        self.min_samples_leaf = min_samples_leaf
        self.min_samples_split = min_samples_split
        self.max_features = max_features
        self.variant = variant
        self.tree_method = tree_method
        self.n_bins = n_bins
        self.feature_sampling = feature_sampling
        self.random_state = random_state

    # -- hyperparameters --------------------------------------------------

    def resolved_params(self) -> dict[str, Any]:
        """The hyperparameters in force: explicit values, else the variant's."""
        if self.variant not in VARIANT_DEFAULTS:
            msg = f"Expected variant 'paper' or 'reference', but got {self.variant!r}"
            raise EvaluationError(msg)
        if self.tree_method not in ("hist", "exact"):
            msg = f"Expected tree_method 'hist' or 'exact', but got {self.tree_method!r}"
            raise EvaluationError(msg)
        if self.n_bins not in (2, 4, 8, 16, 32, 64, 128, 256):
            msg = f"Expected n_bins a power of two in 2..256, but got {self.n_bins}"
            raise EvaluationError(msg)
        out = dict(VARIANT_DEFAULTS[self.variant])
        for key in out:
            val = getattr(self, key)
            if not (isinstance(val, str) and val == "auto"):
                out[key] = val
        if not 0.0 < float(out["subsample"]) <= 1.0:
            msg = f"Expected subsample in (0, 1], but got {out['subsample']}"
            raise EvaluationError(msg)
        return out

    def _n_max_features(self, n_features: int, spec: int | str | None) -> int:
        if spec is None:
            return n_features
        if spec == "sqrt":
            return max(1, int(np.sqrt(n_features)))
        if isinstance(spec, int) and spec > 0:
            return min(spec, n_features)
        msg = f"Expected max_features 'sqrt', a positive int or None, but got {spec!r}"
        raise EvaluationError(msg)

    # -- learning ---------------------------------------------------------

    @property
    def n_samples_(self) -> int:
        """Samples in the dataset now."""
        return int(getattr(self, "_n", 0))

    def dataset(self) -> tuple[np.ndarray, np.ndarray]:
        """The current dataset (X n x d float32, y n uint8), views into the buffers."""
        n = self.n_samples_
        if n == 0:
            return np.empty((0, 0), np.float32), np.empty(0, np.uint8)
        return self._X[:n], self._y[:n]

    def partial_fit(self, X: np.ndarray, y: np.ndarray) -> OnlineForest:
        """Add one frame's samples to the dataset and retrain a few trees.

        Args:
            X: n x d features (any float), one row per labelled pixel.
            y: n labels in {0, 1} (1 = salient).

        Returns:
            self.
        """
        self.add_samples(X, y)
        return self.retrain()

    def add_samples(self, X: np.ndarray, y: np.ndarray) -> OnlineForest:
        """Add one frame's samples (at most ``samples_per_frame``, drawn at random); no training."""
        p = self.resolved_params()
        X = np.asarray(X, dtype=np.float32)
        y = np.asarray(y)
        if X.ndim != 2 or y.shape != (X.shape[0],):
            msg = f"Expected X of n x d and y of n, but got {X.shape} and {y.shape}"
            raise EvaluationError(msg)
        if y.size and not np.isin(y, (0, 1)).all():
            msg = "Expected labels in {0, 1} (1 = salient), but got other values"
            raise EvaluationError(msg)
        if not hasattr(self, "rng_"):
            self._init_state(X.shape[1], int(p["n_trees"]))
        elif X.shape[1] != self.n_features_in_:
            msg = f"Expected {self.n_features_in_} features, but got {X.shape[1]}"
            raise EvaluationError(msg)
        spf = p["samples_per_frame"]
        if spf is not None and X.shape[0] > spf:
            keep = self.rng_.choice(X.shape[0], size=int(spf), replace=False)
            X, y = X[keep], y[keep]
        if X.shape[0]:
            self._append(X, y.astype(np.uint8), p["max_samples"])
        return self

    def retrain(self) -> OnlineForest:
        """Retrain ``trees_per_update`` random trees on random ``subsample`` of the dataset."""
        p = self.resolved_params()
        if not hasattr(self, "rng_") or self._n == 0:
            return self
        self._retrain(p)
        self.n_updates_ += 1
        return self

    def _init_state(self, n_features: int, n_trees: int) -> None:
        self.rng_ = np.random.default_rng(self.random_state)
        self.n_features_in_ = n_features
        self.classes_ = np.array([0, 1])
        self.trees_: list[TreeArrays | None] = [None] * n_trees
        self.n_updates_ = 0
        self.n_seen_ = 0
        self._n = 0
        self._X = np.empty((0, n_features), dtype=np.float32)
        self._y = np.empty(0, dtype=np.uint8)
        self._codes: np.ndarray | None = None
        self._edges: np.ndarray | None = None
        self._binned_at = 0

    # -- persistence ------------------------------------------------------

    def get_state(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """Learned state as (JSON-able dict, arrays by name), for saving."""
        if not hasattr(self, "rng_"):
            return {"fitted": False}, {}
        meta: dict[str, Any] = {
            "fitted": True,
            "rng": self.rng_.bit_generator.state,
            "n_features_in": int(self.n_features_in_),
            "n_trees": len(self.trees_),
            "n_updates": int(self.n_updates_),
            "n_seen": int(self.n_seen_),
            "binned_at": int(self._binned_at),
            "trees": [t is not None for t in self.trees_],
        }
        X, y = self.dataset()
        arrays: dict[str, np.ndarray] = {"X": np.ascontiguousarray(X), "y": np.ascontiguousarray(y)}
        if self._codes is not None and self._edges is not None:
            arrays["codes"] = np.ascontiguousarray(self._codes[:, : self._n])
            arrays["edges"] = self._edges
        for i, tree in enumerate(self.trees_):
            if tree is not None:
                for field in ("feature", "threshold", "left", "right", "value"):
                    arrays[f"tree{i}_{field}"] = getattr(tree, field)
        return meta, arrays

    def set_state(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> OnlineForest:
        """Restore what :meth:`get_state` returned; returns self."""
        if not meta.get("fitted"):
            return self
        self._init_state(int(meta["n_features_in"]), int(meta["n_trees"]))
        self.rng_.bit_generator.state = meta["rng"]
        self.n_updates_ = int(meta["n_updates"])
        self.n_seen_ = int(meta["n_seen"])
        self._binned_at = int(meta["binned_at"])
        X, y = arrays["X"], arrays["y"]
        self._n = X.shape[0]
        self._X, self._y = X.astype(np.float32), y.astype(np.uint8)
        if "codes" in arrays:
            self._codes, self._edges = arrays["codes"].copy(), arrays["edges"]
        for i, present in enumerate(meta["trees"]):
            if present:
                self.trees_[i] = TreeArrays(
                    *(
                        arrays[f"tree{i}_{f}"]
                        for f in ("feature", "threshold", "left", "right", "value")
                    )
                )
        return self

    def _append(self, X: np.ndarray, y: np.ndarray, cap: int | None) -> None:
        n_new = X.shape[0]
        self.n_seen_ += n_new
        if cap is not None and n_new > cap:
            keep = self.rng_.choice(n_new, size=cap, replace=False)
            X, y, n_new = X[keep], y[keep], cap
        n_old = self._n
        total = n_old + n_new if cap is None else min(n_old + n_new, cap)
        if total > self._X.shape[0]:
            size = max(total, 2 * self._X.shape[0], 1024)
            size = size if cap is None else min(size, cap)
            self._grow(size)
        n_free = total - n_old
        slots = np.arange(n_old, total)
        if n_free < n_new:  # full: new samples replace random old ones
            slots = np.concatenate([slots, self.rng_.choice(n_old, n_new - n_free, replace=False)])
        self._X[slots] = X
        self._y[slots] = y
        self._n = total
        if self.tree_method == "hist":
            self._update_codes(slots)

    def _grow(self, size: int) -> None:
        X = np.empty((size, self._X.shape[1]), dtype=np.float32)
        y = np.empty(size, dtype=np.uint8)
        X[: self._n] = self._X[: self._n]
        y[: self._n] = self._y[: self._n]
        self._X, self._y = X, y
        if self._codes is not None:
            codes = np.empty((X.shape[1], size), dtype=np.uint8)
            codes[:, : self._n] = self._codes[:, : self._n]
            self._codes = codes

    def _update_codes(self, slots: np.ndarray) -> None:
        # Bin edges are refitted each time the number of samples seen doubles
        # (amortised O(1) per sample); between refits new rows use the edges.
        if self._edges is None or self.n_seen_ >= 2 * self._binned_at:
            n = self._n
            sample = self._X[:n]
            if n > 20_000:
                sample = sample[self.rng_.choice(n, 20_000, replace=False)]
            self._edges = quantile_edges(sample, self.n_bins)
            self._codes = np.empty((self._X.shape[1], self._X.shape[0]), dtype=np.uint8)
            bin_codes(self._X[:n], self._edges, out=self._codes[:, :n])
            self._binned_at = self.n_seen_
        else:
            assert self._codes is not None
            self._codes[:, slots] = bin_codes(self._X[slots], self._edges)

    def _retrain(self, p: dict[str, Any]) -> None:
        n = self._n
        if n == 0:
            return
        n_trees = len(self.trees_)
        k = min(int(p["trees_per_update"]), n_trees)
        which = self.rng_.choice(n_trees, size=k, replace=False)
        m = self._n_max_features(self.n_features_in_, p["max_features"])
        n_rows = max(1, round(float(p["subsample"]) * n))
        for t in which:
            rows = self.rng_.choice(n, size=n_rows, replace=False) if n_rows < n else np.arange(n)
            self.trees_[int(t)] = self._fit_tree(rows, m, p)

    def _fit_tree(self, rows: np.ndarray, m: int, p: dict[str, Any]) -> TreeArrays:
        if self.tree_method == "exact":
            from sklearn.tree import DecisionTreeClassifier

            clf = DecisionTreeClassifier(
                max_features=m,
                max_depth=p["max_depth"],
                min_samples_leaf=p["min_samples_leaf"],
                min_samples_split=p["min_samples_split"],
                random_state=int(self.rng_.integers(2**31 - 1)),
            )
            y = self._y[rows]
            clf.fit(self._X[rows], y)
            return _from_sklearn(clf, clf.classes_)
        assert self._codes is not None and self._edges is not None
        return grow_hist_tree(
            self._codes[:, : self._n],
            self._y[: self._n],
            rows,
            self._edges,
            self.rng_,
            max_features=m,
            max_depth=p["max_depth"],
            min_samples_leaf=int(p["min_samples_leaf"]),
            min_samples_split=int(p["min_samples_split"]),
            n_bins=self.n_bins,
            feature_sampling=self.feature_sampling,
        )

    # -- prediction -------------------------------------------------------

    @property
    def fitted_trees_(self) -> list[TreeArrays]:
        """The trees trained so far (the others are still empty)."""
        return [t for t in getattr(self, "trees_", []) if t is not None]

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        """n x 2 class probabilities [not salient, salient] (mean over fitted trees)."""
        trees = self.fitted_trees_
        if not trees:
            msg = "This OnlineForest has no fitted tree yet; call partial_fit first"
            raise NotFittedError(msg)
        X = np.asarray(X, dtype=np.float32)
        if X.ndim != 2 or X.shape[1] != self.n_features_in_:
            msg = f"Expected X of n x {self.n_features_in_}, but got {X.shape}"
            raise EvaluationError(msg)
        p = np.zeros(X.shape[0], dtype=np.float64)
        for tree in trees:
            p += tree.predict(X)
        p /= len(trees)
        return np.stack([1.0 - p, p], axis=1)

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Class labels (1 = salient) by the 0.5 rule."""
        return (self.predict_proba(X)[:, 1] >= 0.5).astype(np.int64)


__all__ = [
    "VARIANT_DEFAULTS",
    "OnlineForest",
    "TreeArrays",
    "bin_codes",
    "grow_hist_tree",
    "quantile_edges",
]
