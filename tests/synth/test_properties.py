"""Property tests of the small pure helpers (frame budgets, spreads)."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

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
