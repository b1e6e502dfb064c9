"""Nearest-stamp pairing against a brute-force reference."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from rliac_data.ros.pairing import StreamPairer, pair_nearest


def reference(
    left: list[int], right: list[int], tol: int
) -> tuple[list[tuple[int, int]], list[int]]:
    """Greedy in left order: each left takes the nearest free right (ties: earlier right)."""
    free = set(range(len(right)))
    pairs, unmatched = [], []
    for i, t in enumerate(left):
        cands = [j for j in sorted(free) if abs(right[j] - t) <= tol]
        if not cands:
            unmatched.append(i)
            continue
        j = min(cands, key=lambda j: (abs(right[j] - t), j))
        free.remove(j)
        pairs.append((i, j))
    return pairs, unmatched


def test_hand_computed_case() -> None:
    ms = 1_000_000
    left = [0, 200 * ms, 400 * ms, 600 * ms]
    right = [3 * ms, 195 * ms, 205 * ms, 650 * ms]
    result = pair_nearest(left, right, 20 * ms)
    assert result.pairs == ((0, 0), (1, 1))  # 650 ms is 50 ms from 600 ms: too far
    assert result.unmatched_left == (2, 3)
    assert sorted(result.unmatched_right) == [2, 3]


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.integers(0, 2000), max_size=25),
    st.lists(st.integers(0, 2000), max_size=25),
    st.integers(0, 100),
)
def test_matches_brute_force(left: list[int], right: list[int], tol: int) -> None:
    left, right = sorted(left), sorted(right)
    result = pair_nearest(left, right, tol)
    pairs, unmatched = reference(left, right, tol)
    assert list(result.pairs) == pairs
    assert list(result.unmatched_left) == unmatched
    taken = {j for _, j in pairs}
    assert sorted(result.unmatched_right) == [j for j in range(len(right)) if j not in taken]


def test_streaming_decides_once_a_later_right_arrived_and_bounds_memory() -> None:
    p: StreamPairer[str, str] = StreamPairer(10, slack_ns=100)
    assert p.add_left(100, "rgb0") == []
    assert p.add_right(104, "d0") == []  # a nearer depth could still come up to 110
    out = p.add_right(111, "d1")
    assert [(x.left, x.right) for x in out] == [("rgb0", "d0")]
    for k in range(50):  # depth keeps coming with no rgb: old ones are dropped
        p.add_right(200 + 10 * k, f"x{k}")
    assert p.pending < 15
    assert p.finish() == []
    assert p.unmatched_right == 51 and p.dropped_right == []  # counted, payloads not kept
