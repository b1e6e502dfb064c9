"""Exploration strategies in one registry (PAPER.md 8 and the baselines of V-B).

A strategy picks the next region (a state index of an :class:`ActionTable`)
from the current one and the learning progress of every region. Add one by
subclassing :class:`Strategy` and decorating it with
``@STRATEGIES.register("name")``; the CLI lists the registry.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any, ClassVar, cast

import networkx as nx
import numpy as np

from rliac_data.errors import EvaluationError
from rliac_data.registry import Registry
from rliac_eval.exploration import _planning
from rliac_eval.exploration.navigation import ActionTable

#: Known variants: the paper's parameters, or the reference C++ code's.
VARIANTS = ("paper", "reference")


class Strategy(ABC):
    """Base class: chooses where to go next.

    Args:
        table: the navigation graph as arrays.
        rng: the run's random generator (the only source of randomness).
        variant: ``"paper"`` or ``"reference"``.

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
        self, table: ActionTable, rng: np.random.Generator, variant: str = "paper"
    ) -> None:
        if variant not in VARIANTS:
            msg = f"Expected variant in {VARIANTS}, but got {variant!r}"
            raise EvaluationError(msg)
        self.table = table
        self.rng = rng
        self.variant = variant
        valid = table.valid
        self._n_valid = valid.sum(axis=1)
        # Per state, the valid action columns first (stable order).
        self._valid_first = np.argsort(~valid, axis=1, kind="stable")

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
    name: str, table: ActionTable, rng: np.random.Generator, variant: str = "paper"
) -> Strategy:
    """Instantiate the registered strategy ``name``."""
    return STRATEGIES.get(name)(table, rng, variant)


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
    lockstep: bool = True,
) -> np.ndarray:
    """Batch Q-learning on the navigation graph with rewards held constant.

    Every episode starts in ``start`` and follows an epsilon-greedy policy
    until its travelled distance (sum of edge weights) exceeds
    ``max_distance_m``. The update is Q(s, a) = r(s') + gamma max Q(s', .)
    (``running_average``: Q(s, a) is the mean of all such targets, as the
    reference code).

    ``lockstep`` (default): the episodes advance together, one compiled step
    for all of them. Within a step every episode reads Q as it was before
    the step (its greedy action and its target max Q(s', .)), then all write:
    a synchronous update of the batch, like a Jacobi sweep. Two writes to
    one (s, a) in a step carry the same target (the graph is deterministic
    and the reads are shared), so the order of the writes does not matter,
    but the result is *not* that of running the episodes one after the
    other: a later episode does not see what an earlier one learnt in the
    same step. With one episode the two are the same. ``lockstep=False``
    runs the episodes one after the other (each step sees every earlier
    write; plain Python, about 100 times slower), to measure the difference
    (``benchmarks/exploration.py``).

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
        lockstep: advance the episodes together (see above) or one after the other.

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
    actions. Reference: episodes of 100 weight units, epsilon 0.5, gamma 0.3,
    running-average Q re-drawn from U(0, 0.001) at each decision, rewards
    under half the maximum set to 0.
    """

    plans = True

    def __init__(
        self, table: ActionTable, rng: np.random.Generator, variant: str = "paper"
    ) -> None:
        super().__init__(table, rng, variant)
        self.episodes = 1000
        self.random_moves = 0.1
        if variant == "paper":
            self.max_distance_m, self.epsilon, self.gamma = 1000.0, 0.1, 0.9
        else:
            self.max_distance_m, self.epsilon, self.gamma = 100.0, 0.5, 0.3
        self.q_: np.ndarray | None = None

    def plan(self, current: int, progress: np.ndarray) -> np.ndarray:
        """Q-matrix for the current rewards (also kept in ``q_``)."""
        rewards = np.asarray(progress, dtype=np.float64)
        reference = self.variant == "reference"
        if reference:
            rewards = np.where(rewards < rewards.max() / 2.0, 0.0, rewards)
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
        )
        return self.q_

    def next_region(self, current: int, progress: np.ndarray) -> int:
        q = self.plan(current, progress)
        if self._n_valid[current] == 0:
            return current
        if self.rng.random() < self.random_moves:
            return self.move(current, self.random_action(current))
        return self.move(current, int(q[current].argmax()))


@STRATEGIES.register("iac")
class Iac(Strategy):
    """IAC: go to the region of highest progress, wherever it is (10% random)."""

    def __init__(
        self, table: ActionTable, rng: np.random.Generator, variant: str = "paper"
    ) -> None:
        super().__init__(table, rng, variant)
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
        self, table: ActionTable, rng: np.random.Generator, variant: str = "paper"
    ) -> None:
        super().__init__(table, rng, variant)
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
    """One Q-matrix kept across steps, one update per arrival, 50% random actions."""

    def __init__(
        self, table: ActionTable, rng: np.random.Generator, variant: str = "paper"
    ) -> None:
        super().__init__(table, rng, variant)
        self.epsilon = 0.5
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
        if self._n_valid[current] == 0:
            return current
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
    "STRATEGIES",
    "VARIANTS",
    "Iac",
    "Offline",
    "RandomActions",
    "RlIac",
    "Schmidhuber",
    "Strategy",
    "Uniform",
    "make_strategy",
    "plan_q_learning",
    "tsp_tour",
]
