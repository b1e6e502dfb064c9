"""The compiled planners against the numpy lockstep and the Python sequential loop: same Q, same stream after."""

from __future__ import annotations

import numpy as np
import pytest

from rliac_eval.exploration.navigation import ActionTable, graph_from_edges
from rliac_eval.exploration.strategies import plan_q_learning


def numpy_lockstep(
    table: ActionTable, rewards: np.ndarray, start: int, rng: np.random.Generator, *,
    episodes: int = 1000, max_distance_m: float = 1000.0, epsilon: float = 0.1,
    gamma: float = 0.9, running_average: bool = False, q_init_high: float = 1e-6,
) -> np.ndarray:  # fmt: skip
    """One numpy step for all running episodes, drawing their 2m uniforms per step."""
    n, n_act = table.next_state.shape
    q = rng.uniform(0.0, q_init_high, size=(n, n_act))
    q[~table.valid] = -np.inf
    n_valid = table.valid.sum(axis=1)
    first = np.argsort(~table.valid, axis=1, kind="stable").reshape(-1)
    if n_valid[start] == 0:
        return q
    q_flat, nxt, cost = q.reshape(-1), table.next_state.reshape(-1), table.cost_m.reshape(-1)
    sums, counts = np.zeros(n * n_act), np.zeros(n * n_act)
    state, dist = np.full(episodes, start), np.zeros(episodes)
    while state.size:
        value = rewards + gamma * q.max(axis=1)
        u = rng.random((2, state.size))
        base = state * n_act
        explore = first[base + (u[1] * n_valid[state]).astype(np.int64)]
        flat = base + np.where(u[0] < epsilon, explore, q.argmax(axis=1)[state])
        after = nxt[flat]
        if running_average:
            np.add.at(sums, flat, value[after])
            np.add.at(counts, flat, 1.0)
            q_flat[flat] = sums[flat] / counts[flat]
        else:
            q_flat[flat] = value[after]
        dist += cost[flat]
        state, dist = after[dist <= max_distance_m], dist[dist <= max_distance_m]
    return q


def random_table(rows: int, cols: int, seed: int) -> ActionTable:
    rng = np.random.default_rng(seed)
    cent, edges = {}, []
    for r in range(rows):
        for c in range(cols):
            i = r * cols + c
            cent[i] = (c * 5.0 + rng.normal(), r * 5.0 + rng.normal())
            if c + 1 < cols and rng.random() < 0.85:
                edges.append((i, i + 1, "right"))
            if r + 1 < rows and rng.random() < 0.85:
                edges.append((i, i + cols, "up"))
    return ActionTable.from_graph(graph_from_edges(cent, edges))


REFERENCE = {
    "max_distance_m": 100.0, "epsilon": 0.5, "gamma": 0.3, "running_average": True,
    "q_init_high": 1e-3,
}  # fmt: skip


@pytest.mark.parametrize("bit_generator", [np.random.PCG64, np.random.MT19937])
@pytest.mark.parametrize("variant", [{}, REFERENCE, {"max_distance_m": 40.0, "episodes": 7}])
@pytest.mark.parametrize("shape", [(1, 4), (3, 3), (6, 5)])
def test_compiled_lockstep_equals_numpy(
    bit_generator: type, variant: dict[str, object], shape: tuple[int, int]
) -> None:
    table = random_table(*shape, seed=shape[0])
    for seed in range(3):
        rewards = np.random.default_rng(seed).random(table.n_states)
        if seed == 2:
            rewards[:] = 1.0  # R-MAX: every region ties
        start = seed % table.n_states
        a = np.random.Generator(bit_generator(seed))
        b = np.random.Generator(bit_generator(seed))
        a.integers(10), b.integers(10)  # a buffered 32-bit half in the generators' state
        q_ref = numpy_lockstep(table, rewards, start, a, **variant)  # type: ignore[arg-type]
        q = plan_q_learning(table, rewards, start, b, lockstep=True, **variant)  # type: ignore[arg-type]
        np.testing.assert_array_equal(q, q_ref)
        # the stream goes on where the numpy planner left it, 32-bit half included
        np.testing.assert_array_equal(b.integers(1 << 20, size=9), a.integers(1 << 20, size=9))
        np.testing.assert_array_equal(b.random(9), a.random(9))


def test_nan_rewards_propagate_as_in_numpy() -> None:
    table = random_table(3, 3, seed=4)
    rewards = np.random.default_rng(0).random(table.n_states)
    s, a = np.argwhere(table.valid)[0]
    rewards[s] = -np.inf  # LPs of vertical line fits (reference variant): -inf + inf = NaN
    rewards[table.next_state[s, a]] = np.inf
    with np.errstate(invalid="ignore"):
        q_ref = numpy_lockstep(table, rewards, 0, np.random.default_rng(1), **REFERENCE)  # type: ignore[arg-type]
    q = plan_q_learning(table, rewards, 0, np.random.default_rng(1), lockstep=True, **REFERENCE)  # type: ignore[arg-type]
    assert np.isnan(q_ref).any()
    np.testing.assert_array_equal(q, q_ref)
    with np.errstate(invalid="ignore"):
        slow = plan_q_learning(
            table, rewards, 0, np.random.default_rng(1), compiled=False, **REFERENCE
        )  # type: ignore[arg-type]
    fast = plan_q_learning(table, rewards, 0, np.random.default_rng(1), **REFERENCE)  # type: ignore[arg-type]
    assert np.isnan(slow).any()
    np.testing.assert_array_equal(fast, slow)


@pytest.mark.parametrize("bit_generator", [np.random.PCG64, np.random.MT19937])
@pytest.mark.parametrize("variant", [{"episodes": 30}, {**REFERENCE, "episodes": 30}])
@pytest.mark.parametrize("shape", [(1, 4), (6, 5)])
def test_compiled_sequential_equals_python(
    bit_generator: type, variant: dict[str, object], shape: tuple[int, int]
) -> None:
    table = random_table(*shape, seed=shape[0])
    for seed in range(3):
        rewards = np.random.default_rng(seed).random(table.n_states)
        if seed == 2:
            rewards[:] = 1.0
        start = seed % table.n_states
        a = np.random.Generator(bit_generator(seed))
        b = np.random.Generator(bit_generator(seed))
        a.integers(10), b.integers(10)
        q_ref = plan_q_learning(table, rewards, start, a, compiled=False, **variant)  # type: ignore[arg-type]
        q = plan_q_learning(table, rewards, start, b, **variant)  # type: ignore[arg-type]
        np.testing.assert_array_equal(q, q_ref)
        np.testing.assert_array_equal(b.integers(1 << 20, size=9), a.integers(1 << 20, size=9))
        np.testing.assert_array_equal(b.random(9), a.random(9))
