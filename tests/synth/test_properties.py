"""Property tests of the small pure helpers (frame budgets, spreads, region JSON)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rliac_data.regions import EdgeSet, RegionLayout
from rliac_data.synth.building import _distribute, _spread
from rliac_data.synth.layouts import SequenceSpec


@given(
    st.lists(st.tuples(st.integers(1, 500), st.integers(1, 20)), min_size=1, max_size=10),
    st.integers(0, 3000),
)
def test_distribute_hits_the_total_and_keeps_minima(specs: list, extra: int) -> None:
    seqs = [SequenceSpec(f"s{i}", "walk", 0, d, m) for i, (d, m) in enumerate(specs)]
    total = sum(m for _, m in specs) + extra
    counts = _distribute(total, seqs)
    assert sum(counts) == total
    assert all(c >= m for c, (_, m) in zip(counts, specs, strict=True))


@given(st.integers(1, 2000), st.integers(1, 200))
def test_spread_is_sorted_unique_in_range(n: int, m: int) -> None:
    idx = _spread(n, m)
    assert idx == sorted(set(idx))
    assert all(0 <= i < n for i in idx)
    assert len(idx) == min(n, m) or m > n


@settings(max_examples=30)
@given(st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50)), min_size=2, max_size=25))
def test_edge_sets_keep_one_neighbour_per_direction_and_connect(points: list) -> None:
    centroids = {i: p for i, p in enumerate(points)}
    edges = EdgeSet(centroids)
    for a in range(len(points) - 1):
        if a % 3:  # leave gaps: several components for connect_all to join
            edges.add(a, a + 1)
    edges.connect_all()
    layout = RegionLayout({}, {i: "x" for i in centroids}, edges.edges(), centroids)
    for r in layout.regions:
        nb = layout.neighbours(r)
        assert len(nb) <= 4
        assert len(set(nb.values())) == len(nb)
    assert len(edges.components()) == 1
    again = RegionLayout.from_json(layout.to_json())
    assert again.edges == layout.edges
    assert np.allclose(
        [again.centroids_m[k] for k in sorted(centroids)],
        [layout.centroids_m[k] for k in sorted(centroids)],
    )
