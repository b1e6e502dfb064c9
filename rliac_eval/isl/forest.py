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
  split search done by histograms. Split thresholds are stored as raw
  feature values (the bin's upper edge), so trees never depend on the
  current binning and prediction needs no binning.
- ``tree_method="exact"``: scikit-learn's :class:`~sklearn.tree.DecisionTreeClassifier`
  on the raw float32 features, the reference for accuracy and speed.

The loops over rows (histograms, partitions, binning, tree traversal) are
compiled with numba (:mod:`rliac_eval.isl._kernels`); random draws stay in
numpy, so a seed gives the same forest as the numpy formulation that came
before (float32 scores, first best split in draw order).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.exceptions import NotFittedError

from rliac_data.errors import EvaluationError
from rliac_eval.isl import _kernels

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
        X = np.asarray(X)
        if X.ndim != 2:
            msg = f"Expected X of n x d, but got {X.shape}"
            raise EvaluationError(msg)
        return _kernels.tree_leaves(
            np.ascontiguousarray(X), self.feature, self.threshold, self.left, self.right
        )

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Positive fraction of the leaf reached by each row of ``X``."""
        return self.value[self.apply(X)]


def pack_trees(
    trees: list[TreeArrays],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The trees one after the other: (roots, feature, threshold, left, right, value).

    Child indices are absolute in the packed arrays; ``roots[t]`` is tree t's root.
    """
    sizes = np.array([t.node_count for t in trees], dtype=np.int64)
    roots = np.zeros(len(trees), dtype=np.int64)
    np.cumsum(sizes[:-1], out=roots[1:])

    def children(side: str) -> np.ndarray:
        return np.concatenate(
            [
                np.where(getattr(t, side) >= 0, getattr(t, side) + r, -1)
                for t, r in zip(trees, roots, strict=True)
            ]
        ).astype(np.int64)

    return (
        roots,
        np.concatenate([t.feature for t in trees]),
        np.concatenate([t.threshold for t in trees]),
        children("left"),
        children("right"),
        np.concatenate([t.value for t in trees]),
    )


class CachedRows:
    """Salient probability of fixed rows under a changing forest.

    :meth:`predict_salient` equals ``forest.predict_proba(X)[:, 1]`` for the
    forest as it is at the call, but only runs the trees retrained since the
    previous call (a retrained tree is a new :class:`TreeArrays` object): the
    exploration loop predicts the same held-out pixels after every update,
    and an update retrains 4 of the 50 trees.

    Args:
        forest: the forest (trained or not yet).
        X: n x d rows.
    """

    def __init__(self, forest: OnlineForest, X: np.ndarray) -> None:
        self.forest = forest
        self.X = np.ascontiguousarray(X, dtype=np.float32)
        self._trees: list[TreeArrays | None] = []
        self._values = np.empty((0, self.X.shape[0]), dtype=np.float32)

    def predict_salient(self) -> np.ndarray:
        """n float64 probabilities of "salient" (mean over the fitted trees)."""
        forest = self.forest
        trees = getattr(forest, "trees_", [])
        if not any(t is not None for t in trees):
            msg = "This OnlineForest has no fitted tree yet; call partial_fit first"
            raise NotFittedError(msg)
        if self.X.ndim != 2 or self.X.shape[1] != forest.n_features_in_:
            msg = f"Expected X of n x {forest.n_features_in_}, but got {self.X.shape}"
            raise EvaluationError(msg)
        if len(self._trees) != len(trees):
            self._trees = [None] * len(trees)
            self._values = np.empty((len(trees), self.X.shape[0]), dtype=np.float32)
        p = np.zeros(self.X.shape[0], dtype=np.float64)
        n = 0
        for i, tree in enumerate(trees):
            if tree is None:
                continue
            if self._trees[i] is not tree:
                self._values[i] = tree.predict(self.X)
                self._trees[i] = tree
            p += self._values[i]  # in tree order, as predict_proba sums
            n += 1
        p /= n
        return p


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
    rows = np.arange(n)
    _kernels.bin_rows(np.ascontiguousarray(X), rows, edges, codes, rows)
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
    best split from histograms (:func:`rliac_eval.isl._kernels.level_splits`:
    the first best Gini score over the drawn features in draw order, then
    bins). Nodes with few samples use coarser bins (adjacent bins merged),
    since they cannot use the resolution anyway: about one bin a sample.

    Args:
        codes_t: d x n uint8 bin codes of the whole dataset (feature-major).
        y: n labels in {0, 1}.
        rows: indices of the training rows of this tree.
        edges: d x (n_bins - 1) float32 bin edges (thresholds come from them).
        rng: random generator (feature draws).
        max_features: features drawn without replacement per level or node.
        max_depth: depth limit, None for none.
        min_samples_leaf: smallest child a split may leave (>= 1).
        min_samples_split: smallest node that may be split.
        n_bins: number of bins of the codes, a power of two.
        feature_sampling: "level" or "node".

    Returns:
        The tree, thresholds in raw feature units.
    """
    n_features = codes_t.shape[0]
    m = max_features
    per_level = feature_sampling == "level" or m >= n_features
    log_bins = int(np.log2(n_bins))
    rows = np.sort(rows).astype(np.int64)
    yrows = np.ascontiguousarray(y[rows], dtype=np.uint8)
    out_rows = np.empty_like(rows)
    out_y = np.empty_like(yrows)
    smallest = max(min_samples_split, 2 * min_samples_leaf, 2)
    cnt = np.array([rows.size], dtype=np.int64)
    npos = np.array([int(yrows.sum(dtype=np.int64))], dtype=np.int64)
    offsets = np.array([0, rows.size], dtype=np.int64)
    levels: list[tuple[np.ndarray, ...]] = []
    n_nodes = 0  # nodes of the levels before this one
    depth = 0
    while True:
        k = cnt.size
        can = (cnt >= smallest) & (npos > 0) & (npos < cnt)
        if max_depth is not None and depth >= max_depth:
            can[:] = False
        best_f = np.full(k, -1, dtype=np.int64)
        best_b = np.zeros(k, dtype=np.int64)
        cand = np.flatnonzero(can)
        child_cnt = np.zeros(2 * cand.size, dtype=np.int64)
        child_pos = np.zeros(2 * cand.size, dtype=np.int64)
        n_split = 0
        if cand.size:
            per_node = float(cnt[cand].sum()) / cand.size
            shift = max(0, log_bins - int(np.ceil(np.log2(max(per_node, 2.0)))))
            if per_level:
                feats = np.sort(rng.choice(n_features, size=m, replace=False))[None, :]
            else:
                draw = rng.random((cand.size, n_features))
                feats = np.argpartition(draw, m - 1, axis=1)[:, :m]
            f_c = np.empty(cand.size, dtype=np.int64)
            b_c = np.empty(cand.size, dtype=np.int64)
            n_split = _kernels.level_splits(
                codes_t, rows, yrows, offsets, cand, cnt, npos,
                np.ascontiguousarray(feats, dtype=np.int64), n_bins >> shift, shift,
                int(min_samples_leaf), out_rows, out_y, f_c, b_c, child_cnt, child_pos,
            )  # fmt: skip
            best_f[cand], best_b[cand] = f_c, b_c
        split = best_f >= 0
        thr = np.zeros(k, dtype=np.float32)
        thr[split] = edges[best_f[split], best_b[split]]
        lch = np.full(k, -1, dtype=np.int64)
        lch[split] = n_nodes + k + 2 * np.arange(n_split)
        levels.append((best_f, thr, lch, npos / np.maximum(cnt, 1)))
        if not n_split:
            break
        cnt, npos = child_cnt[: 2 * n_split], child_pos[: 2 * n_split]
        offsets = np.zeros(cnt.size + 1, dtype=np.int64)
        np.cumsum(cnt, out=offsets[1:])
        rows, out_rows = out_rows, rows
        yrows, out_y = out_y, yrows
        n_nodes += k
        depth += 1
    # node ids: levels are numbered consecutively, children in order of their parents
    feature = np.concatenate([lv[0] for lv in levels]).astype(np.int32)
    threshold = np.concatenate([lv[1] for lv in levels])
    left = np.concatenate([lv[2] for lv in levels]).astype(np.int32)
    right = np.where(left >= 0, left + 1, -1).astype(np.int32)
    value = np.concatenate([lv[3] for lv in levels]).astype(np.float32)
    return TreeArrays(feature, threshold, left, right, value)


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


def _checked_samples(X: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """X as n x d float32 and y as n labels in {0, 1}, or one clear error."""
    X = np.asarray(X, dtype=np.float32)
    y = np.asarray(y)
    if X.ndim != 2 or y.shape != (X.shape[0],):
        msg = f"Expected X of n x d and y of n, but got {X.shape} and {y.shape}"
        raise EvaluationError(msg)
    if y.size and not np.isin(y, (0, 1)).all():
        msg = "Expected labels in {0, 1} (1 = salient), but got other values"
        raise EvaluationError(msg)
    return X, y


class OnlineForest(ClassifierMixin, BaseEstimator):
    """Random forest retrained a few trees at a time on a bounded dataset.

    Every hyperparameter left as "auto" takes the value of ``variant``
    (see :data:`VARIANT_DEFAULTS`): ``"paper"`` = 50 trees, 500 samples per
    frame, dataset capped at 100,000 (random removal), 4 trees retrained per
    update on a random 70% of the dataset, sqrt(d) features drawn once per
    tree level and shared by its nodes (``feature_sampling="level"``; per node
    with ``"node"``, the classic forest);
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
        max_features: features tried at a split: "sqrt", an int, or None (all);
            drawn per tree level or per node (``feature_sampling``).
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
        if int(out["min_samples_leaf"]) < 1:
            msg = f"Expected min_samples_leaf >= 1, but got {out['min_samples_leaf']}"
            raise EvaluationError(msg)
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
        X, y = _checked_samples(X, y)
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

    def fit(self, X: np.ndarray, y: np.ndarray) -> OnlineForest:
        """Train the whole forest once on the dataset ``(X, y)``: the offline model.

        Earlier samples and trees are dropped. The rows enter the dataset as
        one batch: beyond ``max_samples`` rows are removed at random, so each
        row is equally likely to be kept whatever its place in ``X``
        (``samples_per_frame`` does not apply: ``X`` is a dataset, not a
        frame). Then every one of the ``n_trees`` trees is grown on its own
        random ``subsample`` of the dataset, as the reference trains its
        offline model once after feeding it every input
        (``run_offline_learning``).

        Args:
            X: n x d features (any float), one row per labelled pixel.
            y: n labels in {0, 1} (1 = salient).

        Returns:
            self.
        """
        p = self.resolved_params()
        X, y = _checked_samples(X, y)
        self._init_state(X.shape[1], int(p["n_trees"]))
        if X.shape[0]:
            self._append(X, y.astype(np.uint8), p["max_samples"])
            self._retrain(p, len(self.trees_))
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
        self._pack: tuple[list[TreeArrays], tuple[np.ndarray, ...]] | None = None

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
            slots = slots.astype(np.int64)
            _kernels.bin_rows(self._X, slots, self._edges, self._codes, slots)

    def _retrain(self, p: dict[str, Any], k: int | None = None) -> None:
        # k trees (default: trees_per_update) drawn at random are regrown.
        n = self._n
        if n == 0:
            return
        n_trees = len(self.trees_)
        k = min(int(p["trees_per_update"]) if k is None else k, n_trees)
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
        p = np.empty(X.shape[0], dtype=np.float64)
        roots, feature, threshold, left, right, value = self._packed(trees)
        _kernels.forest_sum(
            np.ascontiguousarray(X), roots, feature, threshold, left, right, value, p
        )
        p /= len(trees)
        return np.stack([1.0 - p, p], axis=1)

    def cached_rows(self, X: np.ndarray) -> CachedRows:
        """A predictor of the fixed rows ``X`` that re-runs only retrained trees (:class:`CachedRows`)."""
        return CachedRows(self, X)

    def _packed(self, trees: list[TreeArrays]) -> tuple[np.ndarray, ...]:
        # Packed once per set of trees (an update replaces a few tree objects).
        cached = getattr(self, "_pack", None)
        if (
            cached is None
            or len(cached[0]) != len(trees)
            or any(a is not b for a, b in zip(cached[0], trees, strict=True))
        ):
            cached = (list(trees), pack_trees(trees))
            self._pack = cached
        return cached[1]

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Class labels (1 = salient) by the 0.5 rule."""
        return (self.predict_proba(X)[:, 1] >= 0.5).astype(np.int64)


__all__ = [
    "VARIANT_DEFAULTS",
    "CachedRows",
    "OnlineForest",
    "TreeArrays",
    "bin_codes",
    "grow_hist_tree",
    "pack_trees",
    "quantile_edges",
]
