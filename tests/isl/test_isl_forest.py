"""The online forest: sklearn conventions, cap, subsample, variants, tree builders."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.exceptions import NotFittedError
from sklearn.tree import DecisionTreeClassifier

from rliac_data.errors import EvaluationError
from rliac_eval.isl.forest import (
    VARIANT_DEFAULTS,
    OnlineForest,
    _from_sklearn,
    bin_codes,
    grow_hist_tree,
    quantile_edges,
)


def blobs(n: int, d: int = 6, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Two classes separated along features 0 and 1 (others noise)."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d)).astype(np.float32)
    y = ((X[:, 0] + 0.5 * X[:, 1]) > 0.2).astype(np.uint8)
    return X, y


def test_sklearn_conventions() -> None:
    X, y = blobs(600)
    forest = OnlineForest(n_trees=5, random_state=0)
    assert forest.get_params()["n_trees"] == 5  # __init__ only stores
    with pytest.raises(NotFittedError):
        forest.predict_proba(X)
    assert forest.partial_fit(X, y) is forest
    proba = forest.predict_proba(X)
    assert proba.shape == (600, 2)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    assert ((proba >= 0) & (proba <= 1)).all()
    np.testing.assert_array_equal(forest.classes_, [0, 1])
    assert forest.n_features_in_ == 6
    assert (forest.predict(X) == y).mean() > 0.9
    with pytest.raises(EvaluationError, match="Expected 6 features"):
        forest.partial_fit(X[:, :3], y)
    with pytest.raises(EvaluationError, match=r"labels in \{0, 1\}"):
        forest.partial_fit(X, y * 255)


def test_paper_defaults_and_update_counts() -> None:
    p = OnlineForest().resolved_params()
    assert p["n_trees"] == 50 and p["samples_per_frame"] == 500
    assert p["max_samples"] == 100_000 and p["trees_per_update"] == 4
    assert p["subsample"] == 0.7 and p["max_features"] == "sqrt"
    X, y = blobs(2000)
    forest = OnlineForest(random_state=0).partial_fit(X, y)
    assert forest.n_samples_ == 500  # 500 random samples of the frame kept
    assert len(forest.fitted_trees_) == 4  # 4 trees retrained per update
    forest.partial_fit(*blobs(2000, seed=1))
    assert forest.n_samples_ == 1000
    assert 4 < len(forest.fitted_trees_) <= 8


def test_cap_replaces_random_old_samples() -> None:
    forest = OnlineForest(n_trees=3, samples_per_frame=None, max_samples=250, random_state=0)
    X1 = np.zeros((200, 2), np.float32)
    forest.partial_fit(X1, np.zeros(200, np.uint8))
    X2 = np.ones((100, 2), np.float32)
    forest.partial_fit(X2, np.ones(100, np.uint8))
    X, y = forest.dataset()
    assert X.shape == (250, 2)
    assert (X[:, 0] == 1).sum() == 100  # every new sample is kept
    assert (y == 1).sum() == 100
    assert forest.n_seen_ == 300


def test_subsample_fraction_of_the_dataset() -> None:
    X, y = blobs(1000)
    forest = OnlineForest(n_trees=6, samples_per_frame=None, trees_per_update=3, random_state=0)
    seen: list[np.ndarray] = []
    fit_tree = forest._fit_tree

    def spy(rows: np.ndarray, m: int, p: dict[str, object]) -> object:
        seen.append(rows)
        return fit_tree(rows, m, p)

    forest._fit_tree = spy  # type: ignore[method-assign]
    forest.partial_fit(X, y)
    assert len(seen) == 3
    for rows in seen:
        assert rows.size == 700 and np.unique(rows).size == 700  # 70 %, no repeats
    assert not np.array_equal(np.sort(seen[0]), np.sort(seen[1]))


def test_reference_variant() -> None:
    forest = OnlineForest(variant="reference", random_state=0)
    p = forest.resolved_params()
    assert p["trees_per_update"] == 1 and p["max_samples"] is None
    assert p["max_depth"] == 10 and p["min_samples_split"] == 10
    assert p["max_features"] is None and p["samples_per_frame"] is None
    assert p == VARIANT_DEFAULTS["reference"]
    X, y = blobs(3000)
    forest.partial_fit(X, y)
    assert forest.n_samples_ == 3000  # no per-frame draw, no cap
    assert len(forest.fitted_trees_) == 1
    assert forest.fitted_trees_[0].depth() <= 10
    # an explicit value wins over the variant's
    assert OnlineForest(variant="reference", max_depth=3).resolved_params()["max_depth"] == 3
    with pytest.raises(EvaluationError, match="variant"):
        OnlineForest(variant="other").resolved_params()  # type: ignore[arg-type]


def test_hand_computed_split() -> None:
    # feature 1 separates perfectly at 0.5; feature 0 is useless
    X = np.array([[0, 0.1], [1, 0.2], [0, 0.3], [1, 0.7], [0, 0.8], [1, 0.9]], np.float32)
    y = np.array([0, 0, 0, 1, 1, 1], np.uint8)
    edges = quantile_edges(X, 4)
    codes = bin_codes(X, edges)
    tree = grow_hist_tree(
        codes, y, np.arange(6), edges, np.random.default_rng(0), max_features=2,
        max_depth=None, min_samples_leaf=1, min_samples_split=2, n_bins=4,
    )  # fmt: skip
    assert tree.node_count == 3
    assert tree.feature[0] == 1 and 0.3 <= tree.threshold[0] < 0.7
    np.testing.assert_array_equal(tree.predict(X), y)
    np.testing.assert_allclose(tree.value, [0.5, 0.0, 1.0])


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(20, 300),
    d=st.integers(1, 8),
    n_bins=st.sampled_from([4, 16, 64]),
    seed=st.integers(0, 10_000),
    sampling=st.sampled_from(["level", "node"]),
)
def test_hist_tree_leaves_hold_their_training_fractions(
    n: int, d: int, n_bins: int, seed: int, sampling: str
) -> None:
    """Thresholds in raw units route every training row to the leaf its codes built."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d)).astype(np.float32).round(1)  # ties included
    y = (rng.random(n) < 0.4).astype(np.uint8)
    edges = quantile_edges(X, n_bins)
    codes = bin_codes(X, edges)
    rows = rng.choice(n, size=max(1, n // 2), replace=False)
    tree = grow_hist_tree(
        codes, y, rows, edges, rng, max_features=max(1, d // 2), max_depth=6,
        min_samples_leaf=2, min_samples_split=4, n_bins=n_bins, feature_sampling=sampling,
    )  # fmt: skip
    leaves = tree.apply(X[rows])
    assert (tree.feature[leaves] == -1).all()
    for leaf in np.unique(leaves):
        at = leaves == leaf
        assert tree.value[leaf] == pytest.approx(y[rows][at].mean(), abs=1e-6)
        assert at.sum() >= 2  # min_samples_leaf
    assert tree.depth() <= 6


def test_exact_trees_match_sklearn() -> None:
    X, y = blobs(800)
    X = np.round(X, 2)  # many ties: thresholds fall between close float32 values
    ref = DecisionTreeClassifier(max_depth=8, min_samples_leaf=2, random_state=0).fit(X, y)
    tree = _from_sklearn(ref, ref.classes_)
    Xt = np.round(blobs(3000, seed=4)[0], 2)
    np.testing.assert_allclose(tree.predict(Xt), ref.predict_proba(Xt)[:, 1], rtol=1e-6)
    np.testing.assert_array_equal(tree.apply(Xt), ref.apply(Xt))
    forest = OnlineForest(n_trees=3, trees_per_update=3, tree_method="exact", random_state=0)
    forest.partial_fit(X, y)
    assert len(forest.fitted_trees_) == 3
    assert (forest.predict(X) == y).mean() > 0.9


def test_hist_forest_close_to_exact_forest() -> None:
    X, y = blobs(4000, d=10)
    Xt, yt = blobs(2000, d=10, seed=9)
    acc = {}
    for method in ("hist", "exact"):
        forest = OnlineForest(n_trees=10, trees_per_update=10, tree_method=method, random_state=0)
        for k in range(8):
            forest.partial_fit(X[k * 500 : (k + 1) * 500], y[k * 500 : (k + 1) * 500])
        acc[method] = (forest.predict(Xt) == yt).mean()
    assert acc["exact"] > 0.9
    assert acc["hist"] > acc["exact"] - 0.03


def test_one_class_only() -> None:
    X, _ = blobs(100)
    forest = OnlineForest(n_trees=2, random_state=0).partial_fit(X, np.zeros(100, np.uint8))
    np.testing.assert_array_equal(forest.predict_proba(X)[:, 1], 0.0)
    exact = OnlineForest(n_trees=2, tree_method="exact", random_state=0)
    exact.partial_fit(X, np.ones(100, np.uint8))
    np.testing.assert_array_equal(exact.predict_proba(X)[:, 1], 1.0)


def test_same_seed_same_forest() -> None:
    X, y = blobs(1500)
    a = OnlineForest(random_state=3).partial_fit(X, y)
    b = OnlineForest(random_state=3).partial_fit(X, y)
    np.testing.assert_array_equal(a.predict_proba(X), b.predict_proba(X))


def test_state_round_trip() -> None:
    X, y = blobs(1500)
    a = OnlineForest(random_state=3).partial_fit(X, y)
    meta, arrays = a.get_state()
    b = OnlineForest(random_state=3).set_state(meta, arrays)
    np.testing.assert_array_equal(a.predict_proba(X), b.predict_proba(X))
    X2, y2 = blobs(700, seed=5)
    a.partial_fit(X2, y2)
    b.partial_fit(X2, y2)  # the generator state came along: same draws
    np.testing.assert_array_equal(a.predict_proba(X), b.predict_proba(X))


def brute_force_split(
    codes: np.ndarray, y: np.ndarray, rows: np.ndarray, n_bins: int, min_leaf: int
) -> tuple[float, float]:
    """(best, parent) of p_l^2/n_l + p_r^2/n_r over every feature and bin (float64 loops)."""
    n, p = rows.size, float(y[rows].sum())
    best = -np.inf
    for f in range(codes.shape[0]):
        for b in range(n_bins - 1):
            left = codes[f, rows] <= b
            n_l, p_l = int(left.sum()), float(y[rows][left].sum())
            if min(n_l, n - n_l) < min_leaf:
                continue
            best = max(best, p_l**2 / n_l + (p - p_l) ** 2 / (n - n_l))
    return best, p * p / n


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), d=st.integers(1, 5), min_leaf=st.integers(5, 30))
def test_hist_tree_splits_are_the_brute_force_best(seed: int, d: int, min_leaf: int) -> None:
    """Every node takes a best Gini split (all features tried), or none when none helps."""
    rng = np.random.default_rng(seed)
    # 8 bins and nodes of >= 2 x 5 rows: no bins merged, so the brute force sees the same bins
    n, n_bins, max_depth = 1200, 8, 3
    X = rng.normal(size=(n, d)).astype(np.float32).round(1)
    y = (X[:, 0] + rng.normal(size=n) > 0.2).astype(np.uint8)
    edges = quantile_edges(X, n_bins)
    codes = bin_codes(X, edges)
    tree = grow_hist_tree(
        codes, y, np.arange(n), edges, rng, max_features=d, max_depth=max_depth,
        min_samples_leaf=min_leaf, min_samples_split=2, n_bins=n_bins,
    )  # fmt: skip
    node_rows, depth = {0: np.arange(n)}, {0: 0}
    for node in range(tree.node_count):
        rows = node_rows[node]
        best, parent = brute_force_split(codes, y, rows, n_bins, min_leaf)
        f = tree.feature[node]
        if f < 0:
            if depth[node] < max_depth and y[rows].min() != y[rows].max():
                assert best <= parent * (1 + 1e-6) + 1e-9  # no split helps
            continue
        go_left = X[rows, f] <= tree.threshold[node]
        n_l, p_l = int(go_left.sum()), float(y[rows][go_left].sum())
        n_r, p_r = rows.size - n_l, float(y[rows].sum()) - p_l
        assert min(n_l, n_r) >= min_leaf
        assert p_l**2 / n_l + p_r**2 / n_r == pytest.approx(best, rel=1e-6)
        assert best > parent
        for child, at in ((int(tree.left[node]), go_left), (int(tree.right[node]), ~go_left)):
            node_rows[child], depth[child] = rows[at], depth[node] + 1
            assert tree.value[child] == pytest.approx(y[rows][at].mean())


@settings(max_examples=30, deadline=None)
@given(
    n=st.integers(1, 400),
    d=st.integers(1, 6),
    n_bins=st.sampled_from([2, 16, 256]),
    seed=st.integers(0, 10_000),
    dtype=st.sampled_from([np.float32, np.float64]),
)
def test_bin_codes_are_searchsorted(n: int, d: int, n_bins: int, seed: int, dtype: type) -> None:
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d)).round(1).astype(dtype)
    edges = quantile_edges(rng.normal(size=(50, d)).astype(np.float32).round(1), n_bins)
    X[rng.random((n, d)) < 0.1] = np.nan  # numpy sorts NaN after every number
    X[:, 0] = edges[0, rng.integers(edges.shape[1], size=n)]  # values on the edges
    codes = bin_codes(X, edges)
    for j in range(d):
        np.testing.assert_array_equal(codes[j], np.searchsorted(edges[j], X[:, j], side="left"))


def test_forest_prediction_is_the_mean_of_its_trees() -> None:
    X, y = blobs(3000, d=8)
    Xt = blobs(500, d=8, seed=2)[0].astype(np.float64)  # compared in float32, as documented
    forest = OnlineForest(n_trees=7, trees_per_update=3, tree_method="exact", random_state=0)
    for k in range(3):
        forest.partial_fit(X[k * 1000 : (k + 1) * 1000], y[k * 1000 : (k + 1) * 1000])
    trees = forest.fitted_trees_
    assert 3 < len(trees) < 7  # some trees never trained: left out of the mean
    expected = np.zeros(len(Xt))
    for tree in trees:
        expected += tree.predict(Xt.astype(np.float32))
    np.testing.assert_array_equal(forest.predict_proba(Xt)[:, 1], expected / len(trees))


def test_cached_rows_rerun_only_retrained_trees(monkeypatch: pytest.MonkeyPatch) -> None:
    import rliac_eval.isl.forest as forest_module

    X, y = blobs(6000, d=5)
    Xt = blobs(400, d=5, seed=3)[0]
    forest = OnlineForest(n_trees=10, trees_per_update=3, random_state=1)
    cached = forest.cached_rows(Xt)
    with pytest.raises(NotFittedError):
        cached.predict_salient()
    calls = []
    predict = forest_module.TreeArrays.predict

    def spy(self: object, X: np.ndarray) -> np.ndarray:
        calls.append(X.shape[0])
        return predict(self, X)  # type: ignore[arg-type]

    monkeypatch.setattr(forest_module.TreeArrays, "predict", spy)
    for k in range(8):
        forest.partial_fit(X[k * 500 : (k + 1) * 500], y[k * 500 : (k + 1) * 500])
        calls.clear()
        got = cached.predict_salient()
        assert len(calls) <= 3  # the trees this update replaced, no others
        np.testing.assert_array_equal(got, forest.predict_proba(Xt)[:, 1])
    calls.clear()
    cached.predict_salient()
    assert calls == []


def test_min_samples_leaf_must_be_positive() -> None:
    with pytest.raises(EvaluationError, match="min_samples_leaf"):
        OnlineForest(min_samples_leaf=0).resolved_params()


def test_fit_grows_every_tree_on_a_uniform_share_of_the_dataset() -> None:
    X, y = blobs(3000)
    forest = OnlineForest(n_trees=6, max_samples=1000, random_state=0)
    forest.partial_fit(*blobs(400, seed=5))  # earlier samples and trees are dropped
    X[:, 0] = np.arange(3000)  # the row's place in X
    forest.fit(X, y)
    kept, _ = forest.dataset()
    assert kept.shape == (1000, 6) and forest.n_seen_ == 3000  # samples_per_frame does not apply
    assert len(forest.fitted_trees_) == 6 and forest.n_updates_ == 1
    # each third of X keeps about a third of the dataset (binomial sd about 15)
    thirds = np.bincount((kept[:, 0] // 1000).astype(int), minlength=3)
    assert (np.abs(thirds - 1000 / 3) < 60).all()
    # frame by frame, the cap's random replacement keeps mostly the last frames
    online = OnlineForest(n_trees=6, samples_per_frame=None, max_samples=1000, random_state=0)
    for k in range(0, 3000, 100):
        online.partial_fit(X[k : k + 100], y[k : k + 100])
    assert (online.dataset()[0][:, 0] >= 2000).sum() > 600
    same = OnlineForest(n_trees=6, max_samples=1000, random_state=0).fit(X, y)
    assert np.array_equal(same.predict_proba(X), forest.predict_proba(X))
