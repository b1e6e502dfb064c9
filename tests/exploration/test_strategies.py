from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from rliac_data.errors import EvaluationError
from rliac_eval.exploration.navigation import ActionTable, graph_from_edges
from rliac_eval.exploration.strategies import (
    STRATEGIES,
    Strategy,
    StrategyOptions,
    make_strategy,
    plan_exact,
    plan_q_learning,
    tsp_tour,
)


def line_table(n: int, spacing: float = 5.0) -> ActionTable:
    cent = {i: (i * spacing, 0.0) for i in range(n)}
    return ActionTable.from_graph(
        graph_from_edges(cent, [(i, i + 1, "right") for i in range(n - 1)])
    )


def lattice_table(rows: int, cols: int) -> ActionTable:
    cent, edges = {}, []
    for r in range(rows):
        for c in range(cols):
            i = r * cols + c
            cent[i] = (5.0 * c, 5.0 * r)
            if c + 1 < cols:
                edges.append((i, i + 1, "right"))
            if r + 1 < rows:
                edges.append((i, i + cols, "up"))
    return ActionTable.from_graph(graph_from_edges(cent, edges))


def test_q_learning_converges_to_the_rewarding_region() -> None:
    t = line_table(6)
    rewards = np.zeros(6)
    rewards[5] = 1.0
    q = plan_q_learning(t, rewards, start=0, rng=np.random.default_rng(0))
    # from every state on the way, the greedy action heads right (column 3)
    for s in range(5):
        assert q[s].argmax() == 3
    # the fixed point of Q(s, right) = r(s+1) + 0.9 max Q(s+1, .) with the 5 <-> 4 loop
    q45 = q[4, 3]
    assert q45 == pytest.approx(1.0 + 0.9 * q[5, 2], rel=1e-6)
    assert q[5, 2] == pytest.approx(0.0 + 0.9 * q45, rel=1e-6)


def test_q_learning_matches_value_iteration_on_a_lattice() -> None:
    t = lattice_table(3, 4)
    rng = np.random.default_rng(3)
    rewards = rng.random(t.n_states)
    q = plan_q_learning(t, rewards, start=0, rng=rng, max_distance_m=5000.0)
    # value iteration on the same Bellman equation (every pair reachable)
    ref = np.where(t.valid, 0.0, -np.inf)
    for _ in range(500):
        nxt = np.maximum(t.next_state, 0)
        ref = np.where(t.valid, rewards[nxt] + 0.9 * ref.max(axis=1)[nxt], -np.inf)
    # the greedy values and actions agree (a rarely visited corner's last write may lag
    # behind its neighbours' later values: 5.957 against 5.976 here)
    assert np.allclose(q.max(axis=1), ref.max(axis=1), rtol=1e-2)
    # actions agree where the exact best is more than 1 % above the runner-up
    ranked = np.sort(ref, axis=1)
    clear = ranked[:, -1] > 1.01 * ranked[:, -2]
    assert clear.sum() >= 6 and (q.argmax(axis=1) == ref.argmax(axis=1))[clear].all()


def test_rliac_heads_towards_high_progress() -> None:
    t = line_table(5)
    progress = np.array([0.0, 0.0, 0.0, 0.0, 0.9])
    edges = make_strategy(
        "rliac", t, np.random.default_rng(0), options=StrategyOptions(random_jumps=False)
    )
    moves = Counter(edges.next_region(2, progress) for _ in range(200))
    assert moves[3] > 150  # 10% random moves at most go left
    assert set(moves) <= {1, 3}
    # the reference's random decisions: a jump to any reachable region, itself included
    s = make_strategy("rliac", t, np.random.default_rng(0))
    moves = Counter(s.next_region(2, progress) for _ in range(2000))
    jumps = (2000 - moves[3]) * 5 / 4  # a fifth of the jumps land on 3 too
    assert set(moves) == {0, 1, 2, 3, 4} and 0.07 < jumps / 2000 < 0.13
    assert all(moves[r] > 0.1 / 5 * 2000 * 0.5 for r in (0, 1, 2, 4))


def test_random_jumps_stay_in_the_reachable_part_of_the_graph() -> None:
    cent = {i: (5.0 * i, 0.0) for i in range(6)}
    two_parts = ActionTable.from_graph(
        graph_from_edges(cent, [(0, 1, "right"), (1, 2, "right"), (3, 4, "right"), (4, 5, "right")])
    )
    for name in ("rliac", "schmidhuber"):
        s = make_strategy(name, two_parts, np.random.default_rng(1))
        assert {s.random_region(4) for _ in range(200)} == {3, 4, 5}
        assert {s.next_region(0, np.zeros(6)) for _ in range(300)} <= {0, 1, 2}
    # Schmidhuber jumps 10 % of the time, and a jump is no action: the arrival updates nothing
    s = make_strategy("schmidhuber", line_table(5), np.random.default_rng(2))
    moves = Counter(s.next_region(2, np.zeros(5)) for _ in range(3000))
    assert moves[0] + moves[2] + moves[4] == pytest.approx(3000 * 0.1 * 3 / 5, rel=0.25)


def test_exact_plan_is_the_linear_program_optimum() -> None:
    # independent reference: the MDP's optimal values as a linear program (scipy's HiGHS):
    # min sum V s.t. V(s) >= r(s') + gamma V(s') for every edge s -> s'
    from scipy.optimize import linprog

    t = lattice_table(3, 4)
    rng = np.random.default_rng(5)
    rewards = rng.random(t.n_states)
    gamma = 0.9
    rows, rhs = [], []
    for s_, a in zip(*np.nonzero(t.valid), strict=True):
        nxt = t.next_state[s_, a]
        row = np.zeros(t.n_states)
        row[s_] -= 1.0
        row[nxt] += gamma
        rows.append(row)
        rhs.append(-rewards[nxt])
    lp = linprog(np.ones(t.n_states), A_ub=np.array(rows), b_ub=np.array(rhs), bounds=(None, None))
    assert lp.success
    q = plan_exact(t, rewards, gamma=gamma)
    assert np.allclose(q.max(axis=1), lp.x, atol=1e-6)
    nxt = np.maximum(t.next_state, 0)
    assert np.allclose(q[t.valid], (rewards[nxt] + gamma * lp.x[nxt])[t.valid], atol=1e-6)
    assert np.isneginf(q[~t.valid]).all()
    with pytest.raises(EvaluationError, match="gamma"):
        plan_exact(t, rewards, gamma=1.0)


def test_exact_planner_reaches_far_progress_the_episodes_record_their_agreement() -> None:
    t = line_table(30)
    progress = np.zeros(30)
    progress[29] = 1.0  # one region of high progress 28 hops away
    progress[0] = 0.05  # a little next door
    exact = make_strategy("rliac", t, np.random.default_rng(0), options=StrategyOptions("exact"))
    moves = Counter(exact.next_region(1, progress) for _ in range(300))
    assert moves[2] > 0.85 * 300  # 0.9^27 * 1 / (1 - 0.81) > 0.05 / (1 - 0.81): go right
    assert exact.summary() == {"planner": "exact"}
    episodes = make_strategy("rliac", t, np.random.default_rng(0))
    for _ in range(20):
        episodes.next_region(1, progress)
    summary = episodes.summary()
    assert summary["planner"] == "episodes" and 0 < summary["planner_decisions"] <= 20
    assert 0.0 <= summary["planner_agreement"] <= 1.0


def test_lockstep_planner_is_the_episodes_in_lockstep() -> None:
    """``--planner lockstep`` (issue 21's ablation) plans as this code did before issue 21."""
    t = line_table(12)
    progress = np.where(np.arange(12) > 6, 1.0, 0.02)
    s = make_strategy("rliac", t, np.random.default_rng(3), options=StrategyOptions("lockstep"))
    q = s.plan(0, progress)
    ref = plan_q_learning(t, progress, 0, np.random.default_rng(3), lockstep=True)
    assert np.array_equal(q, ref)
    assert not np.array_equal(q, plan_q_learning(t, progress, 0, np.random.default_rng(3)))
    for _ in range(5):
        s.next_region(1, progress)
    assert s.summary()["planner"] == "lockstep" and "planner_agreement" in s.summary()


def test_reference_rliac_runs_with_its_parameters() -> None:
    s = make_strategy("rliac", lattice_table(2, 3), np.random.default_rng(0), variant="reference")
    assert (s.max_distance_m, s.epsilon, s.gamma) == (100.0, 0.5, 0.3)
    target = s.next_region(0, np.array([0.0, 0.0, 0.0, 0.0, 0.0, 50.0]))
    assert target in (1, 3)
    assert np.isfinite(s.q_[0, [0, 3]]).all()


def test_tsp_tour_covers_all_regions_with_adjacent_steps() -> None:
    t = lattice_table(3, 3)
    tour = tsp_tour(t)
    assert set(tour) == set(range(9))
    for a, b in zip(tour, tour[1:] + tour[:1], strict=True):
        assert b in t.next_state[a]


def test_uniform_repeats_its_tour() -> None:
    t = lattice_table(2, 3)
    s = make_strategy("uniform", t, np.random.default_rng(0))
    seq, cur = [], 0
    for _ in range(2 * len(s.tour_)):
        cur = s.next_region(cur, np.zeros(6))
        seq.append(cur)
    n = len(s.tour_)
    assert seq[:n] == seq[n:]
    assert set(seq) == set(range(6))


def test_iac_picks_the_highest_progress_anywhere() -> None:
    s = make_strategy("iac", line_table(6), np.random.default_rng(0))
    picks = Counter(s.next_region(0, np.array([0, 0, 0, 0, 0, 1.0])) for _ in range(200))
    assert picks[5] > 170


def test_schmidhuber_updates_once_per_arrival() -> None:
    t = line_table(3)
    s = make_strategy("schmidhuber", t, np.random.default_rng(0))
    before = s.q_.copy()
    nxt = s.next_region(1, np.array([0.0, 0.0, 0.0]))
    assert np.array_equal(s.q_, before)  # nothing to update before the first move
    s.next_region(nxt, np.array([0.5, 0.0, 0.5]))
    changed = np.argwhere(s.q_ != before)
    assert len(changed) == 1 and next(iter(changed[0])) == 1


def test_random_moves_along_edges() -> None:
    t = lattice_table(2, 2)
    s = make_strategy("random", t, np.random.default_rng(0))
    for _ in range(50):
        assert s.next_region(0, np.zeros(4)) in (1, 2)


def test_registry_accepts_a_user_strategy() -> None:
    @STRATEGIES.register("test-stay")
    class Stay(Strategy):
        def next_region(self, current: int, progress: np.ndarray) -> int:
            return current

    try:
        assert (
            make_strategy("test-stay", line_table(2), np.random.default_rng(0)).next_region(
                1, np.zeros(2)
            )
            == 1
        )
        STRATEGIES.register("test-stay")(Stay)  # the same class again: a no-op

        class Other(Stay):
            pass

        with pytest.raises(EvaluationError, match="already registered"):
            STRATEGIES.register("test-stay")(Other)
    finally:
        STRATEGIES.remove("test-stay")
    with pytest.raises(EvaluationError, match="Unknown strategy"):
        make_strategy("nope", line_table(2), np.random.default_rng(0))


def test_lockstep_reads_q_from_before_the_step_one_episode_is_sequential() -> None:
    t = lattice_table(3, 4)
    rewards = np.random.default_rng(4).random(t.n_states)
    for kw in ({}, {"running_average": True, "epsilon": 0.5, "gamma": 0.3, "max_distance_m": 60.0}):
        one = [
            plan_q_learning(
                t, rewards, 5, np.random.default_rng(9), episodes=1, lockstep=mode, **kw
            )
            for mode in (True, False)
        ]
        assert np.array_equal(one[0], one[1])  # one episode: lockstep is sequential
    # Two episodes, no exploration, on a line 0 - 1 - 2 with a reward in 2, 5 m edges, 10 m
    # each: in lockstep both take the same first step on the Q of before (Q(0, right) =
    # r(1) + 0.9 max Q(1, .) = 0 + 0.9 * 0), so episode 2 cannot use episode 1's
    # Q(1, right) = 1 yet; one after the other, episode 2 writes Q(0, right) = 0.9 * 1.
    line = line_table(3)
    r = np.array([0.0, 0.0, 1.0])
    kw = {"episodes": 2, "epsilon": 0.0, "max_distance_m": 9.0, "q_init_high": 1e-9}
    lock = plan_q_learning(line, r, 0, np.random.default_rng(0), lockstep=True, **kw)
    seq = plan_q_learning(line, r, 0, np.random.default_rng(0), **kw)
    assert lock[1, 3] == seq[1, 3] == pytest.approx(1.0)
    assert lock[0, 3] == pytest.approx(0.0, abs=1e-8)
    assert seq[0, 3] == pytest.approx(0.9, rel=1e-6)


def test_compiled_episodes_are_the_python_loop_and_reach_far_on_a_chain() -> None:
    t = lattice_table(3, 4)
    rewards = np.random.default_rng(4).random(t.n_states)
    for kw in ({}, {"running_average": True, "epsilon": 0.5, "gamma": 0.3, "max_distance_m": 60.0}):
        a_rng, b_rng = np.random.default_rng(9), np.random.default_rng(9)
        fast = plan_q_learning(t, rewards, 5, a_rng, episodes=7, **kw)
        slow = plan_q_learning(t, rewards, 5, b_rng, episodes=7, compiled=False, **kw)
        assert np.array_equal(fast, slow)
        assert a_rng.random() == b_rng.random()  # the generator left at the same place
    # A 30-region chain, 5 m edges, the robot at one end, R-MAX (1) beyond 4 hops, 0.02
    # before: the episodes one after the other carry the far values back to the start
    # (5.3 of the exact 6.6); in lockstep all 1000 leave it before anything far is known
    # (2.9; issue 21). Beyond 8 hops both fall short (1.0 and 0.2 of 4.4): epsilon 0.1.
    chain = line_table(30)
    r = np.where(np.arange(30) > 4, 1.0, 0.02)
    exact = plan_exact(chain, r)[0].max()
    seq = np.mean(
        [plan_q_learning(chain, r, 0, np.random.default_rng(k))[0].max() for k in range(5)]
    )
    lock = np.mean(
        [
            plan_q_learning(chain, r, 0, np.random.default_rng(k), lockstep=True)[0].max()
            for k in range(5)
        ]
    )
    assert seq > 0.75 * exact and lock < 0.5 * exact
