"""Exploration strategies in one registry (PAPER.md 8 and the baselines of V-B).

A strategy picks the next region (a state index of an :class:`ActionTable`)
from the current one and the learning progress of every region. Add one by
subclassing :class:`Strategy` and decorating it with
``@STRATEGIES.register("name")``; the CLI lists the registry.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, cast

import networkx as nx
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from rliac_data.errors import EvaluationError
from rliac_data.registry import Registry
from rliac_eval.exploration import _planning
from rliac_eval.exploration.navigation import ActionTable

#: Known variants: the paper's parameters, or the reference C++ code's.
VARIANTS = ("paper", "reference")
#: RL-IAC's planners: the paper's simulated episodes, exact value iteration, or the episodes
#: in lockstep (this code's planner before issue 21, kept for the benchmark's ablation).
PLANNERS = ("episodes", "exact", "lockstep")


@dataclass(frozen=True)
class StrategyOptions:
    """Switches of the strategies beyond their variant (the benchmark's ablations).

    Attributes:
        planner: RL-IAC's planner: ``"episodes"`` (the paper's 1000 simulated
            episodes) or ``"exact"`` (discounted value iteration over the known
            graph with the same rewards and gamma, :func:`plan_exact`) or
            ``"lockstep"`` (the episodes advanced together, ``plan_q_learning(...,
            lockstep=True)``: this code before issue 21).
        random_jumps: RL-IAC's random decisions and Schmidhuber's random
            positions go to a random region reachable in the whole graph, as
            the reference code's ``select_random`` (``RL_IAC/ActionSelectionM.cpp``);
            False: one random edge instead (this code before issue 21).
    """

    planner: str = "episodes"
    random_jumps: bool = True

    def __post_init__(self) -> None:
        if self.planner not in PLANNERS:
            msg = f"Expected planner in {PLANNERS}, but got {self.planner!r}"
            raise EvaluationError(msg)


class Strategy(ABC):
    """Base class: chooses where to go next.

    Args:
        table: the navigation graph as arrays.
        rng: the run's random generator (the only source of randomness).
        variant: ``"paper"`` or ``"reference"``.
        options: planner and random-jump switches (:class:`StrategyOptions`).

    Class attributes:
        name: registry name.
        plans: True when the strategy runs Q-learning planning before each
            move (the cost model charges the planning time).
        offline: True for the constant offline model (no exploration).
    """

    name: ClassVar[str] = ""
    plans: ClassVar[bool] = False
    offline: ClassVar[bool] = False

    def __init__(
        self,
        table: ActionTable,
        rng: np.random.Generator,
        variant: str = "paper",
        options: StrategyOptions | None = None,
    ) -> None:
        if variant not in VARIANTS:
            msg = f"Expected variant in {VARIANTS}, but got {variant!r}"
            raise EvaluationError(msg)
        self.table = table
        self.rng = rng
        self.variant = variant
        self.options = options or StrategyOptions()
        valid = table.valid
        self._n_valid = valid.sum(axis=1)
        # Per state, the valid action columns first (stable order).
        self._valid_first = np.argsort(~valid, axis=1, kind="stable")
        self._component = _components(table)

    def random_region(self, state: int) -> int:
        """A uniformly random region reachable from ``state`` in the graph, ``state`` included.

        The reference code's ``select_random`` over
        ``WorldMapGraph::get_reachable_regions``: a jump anywhere in the
        connected graph, not one edge (the move is costed by the loop like
        every other, from the frame's position to the next one).
        """
        reachable = np.flatnonzero(self._component == self._component[state])
        return int(reachable[self.rng.integers(reachable.size)])

    def summary(self) -> dict[str, Any]:
        """What the strategy measured during the run (JSON-able; empty by default)."""
        return {}

    def random_action(self, state: int) -> int:
        """A uniformly random available action of ``state``, -1 when it has none."""
        n = int(self._n_valid[state])
        if n == 0:
            return -1
        return int(self._valid_first[state, self.rng.integers(n)])

    def move(self, state: int, action: int) -> int:
        """State reached by ``action`` (``state`` itself for -1)."""
        return state if action < 0 else int(self.table.next_state[state, action])

    @abstractmethod
    def next_region(self, current: int, progress: np.ndarray) -> int:
        """State index of the region to visit next.

        Args:
            current: state index of the robot's region.
            progress: learning progress (reward) of every state.
        """


#: Exploration strategies by name.
STRATEGIES: Registry[type[Strategy]] = Registry(
    "strategy", error=EvaluationError, group="rliac.strategies"
)


def make_strategy(
    name: str,
    table: ActionTable,
    rng: np.random.Generator,
    variant: str = "paper",
    options: StrategyOptions | None = None,
) -> Strategy:
    """Instantiate the registered strategy ``name``."""
    return STRATEGIES.get(name)(table, rng, variant, options)


def _components(table: ActionTable) -> np.ndarray:
    """Connected-component label of every state of the navigation graph."""
    s, a = np.nonzero(table.valid)
    adjacency = coo_matrix(
        (np.ones(s.size), (s, table.next_state[s, a])), shape=(table.n_states, table.n_states)
    )
    return connected_components(adjacency, directed=False)[1]


def plan_exact(
    table: ActionTable,
    rewards: np.ndarray,
    *,
    gamma: float = 0.9,
    tol: float = 1e-12,
    max_iter: int = 100_000,
) -> np.ndarray:
    """Exact Q-values of the navigation graph: discounted value iteration.

    The fixed point of Q(s, a) = r(s') + gamma max Q(s', .) (s' the state
    ``a`` reaches), the values the paper's episodes estimate by sampling,
    with the same rewards and the same gamma and no episode budget: the
    graph is known and deterministic, so every (s, a) is backed up at each
    sweep. Iterates until no value moves by more than ``tol`` x (1 + the
    largest value), which the contraction by ``gamma`` < 1 reaches in about
    log(tol) / log(gamma) sweeps.

    Args:
        table: the navigation graph.
        rewards: reward of arriving in each state (learning progress).
        gamma: discount factor, in [0, 1).
        tol: relative convergence tolerance.
        max_iter: most sweeps.

    Returns:
        NxA Q-matrix, -inf for unavailable actions.
    """
    if not 0.0 <= gamma < 1.0:
        msg = f"Expected gamma in [0, 1) for value iteration, but got {gamma}"
        raise EvaluationError(msg)
    valid = table.valid
    nxt = np.where(valid, table.next_state, 0)
    r = np.asarray(rewards, dtype=np.float64)[nxt]
    has_action = valid.any(axis=1)
    v = np.zeros(table.n_states)
    q = np.where(valid, r, -np.inf)
    for _ in range(max_iter):
        q = np.where(valid, r + gamma * v[nxt], -np.inf)
        new_v = np.where(has_action, q.max(axis=1, initial=-np.inf), 0.0)
        done = np.abs(new_v - v).max(initial=0.0) <= tol * (1.0 + np.abs(new_v).max(initial=0.0))
        v = new_v
        if done:
            break
    return q


def plan_q_learning(
    table: ActionTable,
    rewards: np.ndarray,
    start: int,
    rng: np.random.Generator,
    *,
    episodes: int = 1000,
    max_distance_m: float = 1000.0,
    epsilon: float = 0.1,
    gamma: float = 0.9,
    running_average: bool = False,
    q_init_high: float = 1e-6,
    lockstep: bool = False,
    compiled: bool = True,
) -> np.ndarray:
    """Batch Q-learning on the navigation graph with rewards held constant.

    Every episode starts in ``start`` and follows an epsilon-greedy policy
    until its travelled distance (sum of edge weights) exceeds
    ``max_distance_m``. The update is Q(s, a) = r(s') + gamma max Q(s', .)
    (``running_average``: Q(s, a) is the mean of all such targets, as the
    reference code).

    The episodes run one after the other (default; each step sees every
    earlier write, as Q-learning does; a compiled loop, ``compiled=False``
    the same in plain Python, bit for bit, about 100 times slower).

    ``lockstep`` (this code's planner before issue 21, kept to measure it):
    the episodes advance together, one compiled step for all of them. Within
    a step every episode reads Q as it was before the step (its greedy
    action and its target max Q(s', .)), then all write: a synchronous
    update of the batch, like a Jacobi sweep. A later episode never sees
    what an earlier one learnt, so all 1000 leave the start region in the
    first steps, before anything far away is known, and values come back
    towards it only when an episode happens to return: on the long
    corridor's chains the start's Q towards regions still at R-MAX 8 hops
    away stays at a third of its exact value whatever the budget
    (docs/exploration.md, "Why the episodes missed far regions"). With one
    episode the two are the same.

    Args:
        table: the navigation graph.
        rewards: reward of arriving in each state (learning progress).
        start: state index of the robot.
        rng: random generator.
        episodes: number of simulated episodes.
        max_distance_m: an episode stops once it has travelled more (m).
        epsilon: probability of a random action.
        gamma: discount factor.
        running_average: average the targets instead of overwriting.
        q_init_high: Q starts uniform in [0, q_init_high) (breaks ties).
        lockstep: advance the episodes together (see above) instead of one after the other.
        compiled: the sequential episodes in compiled code (False: plain Python).

    Returns:
        NxA Q-matrix, -inf for unavailable actions.
    """
    nxt_table = table.next_state
    cost = table.cost_m
    n, n_act = nxt_table.shape
    rewards = np.asarray(rewards, dtype=np.float64)
    q = rng.uniform(0.0, q_init_high, size=(n, n_act))
    q[~table.valid] = -np.inf
    n_valid = table.valid.sum(axis=1)
    valid_first = np.argsort(~table.valid, axis=1, kind="stable")
    if n_valid[start] == 0:
        return q
    # Flat (state * n_act + action) indexing keeps each lockstep to a few 1-D gathers.
    q_flat = q.reshape(-1)
    nxt_flat = nxt_table.reshape(-1)
    cost_flat = cost.reshape(-1)
    first_flat = valid_first.reshape(-1)
    sums = np.zeros(n * n_act)
    counts = np.zeros(n * n_act)
    if not lockstep and compiled:
        # One episode after the other, compiled; random numbers drawn in blocks, then the
        # generator is put where drawing 2 a step would have left it (as the Python loop).
        before = rng.bit_generator.state
        where = np.array([float(start), 0.0])
        u = np.empty(1 << 15)
        left, used, drawn = episodes, u.size, 0
        nxt64, cost64 = nxt_flat.astype(np.int64), cost_flat.astype(np.float64)
        first64, valid64 = first_flat.astype(np.int64), n_valid.astype(np.int64)
        while left:
            if used + 2 > u.size:
                drawn += used
                rest = u.size - used
                u[:rest] = u[used:]
                rng.random(out=u[rest:])
                used = 0
            left, used = _planning.sequential(
                q, sums, counts, rewards, nxt64, cost64, first64, valid64, int(start), where,
                left, u, used, float(epsilon), float(gamma), float(max_distance_m),
                bool(running_average),
            )  # fmt: skip
        _rewind(rng, before, drawn + used - u.size)
        return q
    if not lockstep:
        # The same draws and rules, one episode at a time, each step seeing every write.
        for _ in range(episodes):
            s, travelled = start, 0.0
            while travelled <= max_distance_m:
                u = rng.random(2)
                base = s * n_act
                if u[0] < epsilon:
                    a = int(first_flat[base + int(u[1] * n_valid[s])])
                else:
                    a = int(q[s].argmax())
                after = int(nxt_flat[base + a])
                target = rewards[after] + gamma * q[after].max()
                if running_average:
                    sums[base + a] += target
                    counts[base + a] += 1.0
                    q_flat[base + a] = sums[base + a] / counts[base + a]
                else:
                    q_flat[base + a] = target
                travelled += cost_flat[base + a]
                s = after
        return q
    # A lockstep of m running episodes takes 2m uniforms of the stream (explore?, which
    # action): the compiled loop reads them from blocks drawn ahead, and the generator is
    # then put where drawing 2m a step would have left it (same Q, same stream after).
    before = rng.bit_generator.state
    state = np.full(episodes, start, dtype=np.int64)
    dist = np.zeros(episodes)
    u = np.empty(max(4 * episodes, 1 << 15))  # refilled in place: stays in cache
    m, used, drawn = episodes, u.size, 0
    while m:
        if used + 2 * m > u.size:  # move the unused tail to the front, draw the rest
            drawn += used
            rest = u.size - used
            u[:rest] = u[used:]
            rng.random(out=u[rest:])
            used = 0
        m, used = _planning.lockstep(
            q, sums, counts, rewards, nxt_flat.astype(np.int64), cost_flat.astype(np.float64),
            first_flat.astype(np.int64), n_valid.astype(np.int64), state, dist, m, u, used,
            float(epsilon), float(gamma), float(max_distance_m), bool(running_average),
        )  # fmt: skip
    _rewind(rng, before, drawn + used - u.size)
    return q


def _rewind(rng: np.random.Generator, state: Mapping[str, Any], n_doubles: int) -> None:
    """Put ``rng`` where ``n_doubles`` calls of ``random()`` from ``state`` leave it."""
    bit_gen = rng.bit_generator
    bit_gen.state = state
    if isinstance(bit_gen, np.random.PCG64 | np.random.PCG64DXSM):
        bit_gen.advance(n_doubles)  # a double is one 64-bit step of these generators
        after = dict(bit_gen.state)  # advance drops the buffered 32-bit half, which doubles keep
        after["has_uint32"], after["uinteger"] = state["has_uint32"], state["uinteger"]
        bit_gen.state = cast(Any, after)  # the generator's own state layout
    else:
        rng.random(n_doubles)


@STRATEGIES.register("rliac")
class RlIac(Strategy):
    """RL-IAC: Q-learning planning before every move (PAPER.md 8).

    Paper: 1000 episodes of 1 km, epsilon 0.1, gamma 0.9, 10% random real
    decisions. Reference: episodes of 100 weight units, epsilon 0.5, gamma
    0.3, running-average Q re-drawn from U(0, 0.001) at each decision,
    rewards under half the maximum set to 0.

    A random decision is drawn first, as the reference's ``select_RLIAC``
    does, and goes to a random reachable region (``options.random_jumps``)
    without planning. ``options.planner = "exact"`` replaces the episodes by
    :func:`plan_exact` (same rewards, same gamma). With the episodes, every
    planned decision with a choice is also solved exactly, to count how often
    the episodes' action is one of the exact best ones (:meth:`summary`).

    Attributes:
        q_: the last plan's Q-matrix.
        decisions_: planned decisions with more than one available action.
        agreed_: those whose action is one of the exact plan's best.
    """

    plans = True

    def __init__(
        self,
        table: ActionTable,
        rng: np.random.Generator,
        variant: str = "paper",
        options: StrategyOptions | None = None,
    ) -> None:
        super().__init__(table, rng, variant, options)
        self.episodes = 1000
        self.random_moves = 0.1
        if variant == "paper":
            self.max_distance_m, self.epsilon, self.gamma = 1000.0, 0.1, 0.9
        else:
            self.max_distance_m, self.epsilon, self.gamma = 100.0, 0.5, 0.3
        self.q_: np.ndarray | None = None
        self.decisions_ = 0
        self.agreed_ = 0

    def rewards(self, progress: np.ndarray) -> np.ndarray:
        """The planner's rewards: the progress (the reference zeroes those under max / 2)."""
        rewards = np.asarray(progress, dtype=np.float64)
        if self.variant == "reference":
            rewards = np.where(rewards < rewards.max() / 2.0, 0.0, rewards)
        return rewards

    def plan(self, current: int, progress: np.ndarray) -> np.ndarray:
        """Q-matrix for the current rewards (also kept in ``q_``)."""
        rewards = self.rewards(progress)
        if self.options.planner == "exact":
            self.q_ = plan_exact(self.table, rewards, gamma=self.gamma)
            return self.q_
        reference = self.variant == "reference"
        self.q_ = plan_q_learning(
            self.table,
            rewards,
            current,
            self.rng,
            episodes=self.episodes,
            max_distance_m=self.max_distance_m,
            epsilon=self.epsilon,
            gamma=self.gamma,
            running_average=reference,
            q_init_high=1e-3 if reference else 1e-6,
            lockstep=self.options.planner == "lockstep",
        )
        return self.q_

    def next_region(self, current: int, progress: np.ndarray) -> int:
        if self._n_valid[current] == 0:
            return current
        if self.rng.random() < self.random_moves:
            if self.options.random_jumps:
                return self.random_region(current)
            return self.move(current, self.random_action(current))
        q = self.plan(current, progress)
        action = int(q[current].argmax())
        if self.options.planner != "exact" and self._n_valid[current] > 1:
            exact = plan_exact(self.table, self.rewards(progress), gamma=self.gamma)[current]
            best = exact.max()
            self.decisions_ += 1
            self.agreed_ += bool(exact[action] >= best - 1e-9 * (1.0 + abs(best)))
        return self.move(current, action)

    def summary(self) -> dict[str, Any]:
        """The planner and, for the episodes, their agreement with the exact plan."""
        out: dict[str, Any] = {"planner": self.options.planner}
        if self.options.planner != "exact":
            out["planner_decisions"] = self.decisions_
            out["planner_agreement"] = self.agreed_ / self.decisions_ if self.decisions_ else None
        return out


@STRATEGIES.register("iac")
class Iac(Strategy):
    """IAC: go to the region of highest progress, wherever it is (10% random)."""

    def __init__(
        self,
        table: ActionTable,
        rng: np.random.Generator,
        variant: str = "paper",
        options: StrategyOptions | None = None,
    ) -> None:
        super().__init__(table, rng, variant, options)
        self.random_moves = 0.1

    def next_region(self, current: int, progress: np.ndarray) -> int:
        if self.rng.random() < self.random_moves:
            return int(self.rng.integers(self.table.n_states))
        best = np.flatnonzero(progress == progress.max())
        return int(self.rng.choice(best))


@STRATEGIES.register("uniform")
class Uniform(Strategy):
    """Uniform coverage: a TSP tour over all regions, repeated (networkx Christofides)."""

    def __init__(
        self,
        table: ActionTable,
        rng: np.random.Generator,
        variant: str = "paper",
        options: StrategyOptions | None = None,
    ) -> None:
        super().__init__(table, rng, variant, options)
        self.tour_ = tsp_tour(table)
        self._pos: int | None = None

    def next_region(self, current: int, progress: np.ndarray) -> int:
        tour = self.tour_
        if len(tour) == 1:
            return tour[0]
        if self._pos is None or tour[self._pos] != current:
            self._pos = tour.index(current) if current in tour else 0
        self._pos = (self._pos + 1) % len(tour)
        return tour[self._pos]


def tsp_tour(table: ActionTable) -> list[int]:
    """A closed walk visiting every state (state indices, start not repeated at the end).

    Consecutive states are graph neighbours (networkx's TSP approximation
    walks shortest paths between the cities of its tour).
    """
    g = nx.Graph()
    g.add_nodes_from(range(table.n_states))
    for s, a in zip(*np.nonzero(table.valid), strict=True):
        g.add_edge(int(s), int(table.next_state[s, a]), weight=float(table.cost_m[s, a]))
    if table.n_states == 1:
        return [0]
    if not nx.is_connected(g):
        msg = "Expected a connected navigation graph for the uniform (TSP) strategy"
        raise EvaluationError(msg)
    tour = nx.approximation.traveling_salesman_problem(g, weight="weight", cycle=True)
    return [int(s) for s in tour[:-1]]


@STRATEGIES.register("schmidhuber")
class Schmidhuber(Strategy):
    """One Q-matrix kept across steps, one update per arrival, 50% random actions.

    As the reference's ``select_Schmidhuber``, 10 % of the decisions
    (``RLIAC_RANDOM_POS_EPS``) are a random position: a jump to a random
    reachable region (``options.random_jumps``; without it there are no such
    decisions, as in this code before issue 21). A jump is no action, so
    the arrival after it updates nothing.
    """

    def __init__(
        self,
        table: ActionTable,
        rng: np.random.Generator,
        variant: str = "paper",
        options: StrategyOptions | None = None,
    ) -> None:
        super().__init__(table, rng, variant, options)
        self.epsilon = 0.5
        self.random_positions = 0.1
        self.gamma = 0.9
        self.q_ = rng.uniform(0.0, 1e-6, size=table.next_state.shape)
        self.q_[~table.valid] = -np.inf
        self._last: tuple[int, int] | None = None

    def next_region(self, current: int, progress: np.ndarray) -> int:
        if self._last is not None:
            s, a = self._last
            if self.table.next_state[s, a] == current:
                best = self.q_[current].max() if self._n_valid[current] else 0.0
                self.q_[s, a] = progress[current] + self.gamma * best
        self._last = None
        if self._n_valid[current] == 0:
            return current
        if self.options.random_jumps and self.rng.random() < self.random_positions:
            return self.random_region(current)
        if self.rng.random() < self.epsilon:
            action = self.random_action(current)
        else:
            action = int(self.q_[current].argmax())
        self._last = (current, action)
        return self.move(current, action)


@STRATEGIES.register("random")
class RandomActions(Strategy):
    """A random action along the graph, then a random position."""

    def next_region(self, current: int, progress: np.ndarray) -> int:
        return self.move(current, self.random_action(current))


@STRATEGIES.register("offline")
class Offline(Strategy):
    """The model trained once on all training frames: a constant line, no exploration."""

    offline = True

    def next_region(self, current: int, progress: np.ndarray) -> int:
        return current


__all__ = [
    "PLANNERS",
    "STRATEGIES",
    "VARIANTS",
    "Iac",
    "Offline",
    "RandomActions",
    "RlIac",
    "Schmidhuber",
    "Strategy",
    "StrategyOptions",
    "Uniform",
    "make_strategy",
    "plan_exact",
    "plan_q_learning",
    "tsp_tour",
]
