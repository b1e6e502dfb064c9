"""Compiled (numba) loops of the batch Q-learning planner.

:func:`sequential` runs the episodes one after the other, each step reading
and writing the one Q-matrix (the paper's Q-learning; the same arithmetic and
random numbers as the plain-Python loop of ``plan_q_learning``).

:func:`lockstep` advances every running episode by one step at a time, as the
numpy formulation in :func:`rliac_eval.exploration.strategies.plan_q_learning`
documents, with the same float64 arithmetic and the same random numbers
(drawn in Python, ``2 m`` per step for ``m`` running episodes), so the Q-matrix
and the generator's state come out bit for bit the same; only the dozen numpy
calls a step (hundreds of steps a plan) are gone.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def lockstep(
    q: np.ndarray,
    sums: np.ndarray,
    counts: np.ndarray,
    rewards: np.ndarray,
    nxt_flat: np.ndarray,
    cost_flat: np.ndarray,
    first_flat: np.ndarray,
    n_valid: np.ndarray,
    state: np.ndarray,
    dist: np.ndarray,
    m: int,
    u: np.ndarray,
    used: int,
    epsilon: float,
    gamma: float,
    max_distance: float,
    running_average: bool,
) -> tuple[int, int]:
    """Run lockstep steps while the random numbers ``u[used:]`` suffice.

    Per step, from the Q-matrix ``q`` (N x A) at its start: value(s) =
    rewards(s) + gamma max_a Q(s, a) and the greedy action argmax_a Q(s, a)
    (numpy's max and argmax, NaN first); episode e of the ``m`` running ones
    (``state[:m]``, ``dist[:m]``) takes ``u[used + e]`` (explore when below
    epsilon) and ``u[used + m + e]`` (which valid action), writes the target
    value(s') into Q(s, a) (or its running mean), adds the edge's cost and
    keeps running while its distance is at most ``max_distance``; running
    episodes keep their order.

    Returns:
        (episodes still running, random numbers used).
    """
    n, n_act = q.shape
    q_flat = q.reshape(-1)
    value = np.empty(n)
    greedy = np.empty(n, dtype=np.int64)
    while m > 0 and used + 2 * m <= u.shape[0]:
        for s in range(n):
            best = q[s, 0]
            arg = 0
            if best == best:
                for a in range(1, n_act):
                    v = q[s, a]
                    if v != v:  # NaN wins, as in numpy
                        best = v
                        arg = a
                        break
                    if v > best:
                        best = v
                        arg = a
            value[s] = rewards[s] + gamma * best
            greedy[s] = arg
        kept = 0
        for e in range(m):
            s = state[e]
            base = s * n_act
            if u[used + e] < epsilon:
                action = first_flat[base + np.int64(u[used + m + e] * n_valid[s])]
            else:
                action = greedy[s]
            flat = base + action
            after = nxt_flat[flat]
            target = value[after]
            if running_average:
                sums[flat] += target
                counts[flat] += 1.0
                q_flat[flat] = sums[flat] / counts[flat]
            else:
                q_flat[flat] = target
            d = dist[e] + cost_flat[flat]
            if d <= max_distance:
                state[kept] = after
                dist[kept] = d
                kept += 1
        used += 2 * m
        m = kept
    return m, used


@njit(cache=True, nogil=True)
def sequential(
    q: np.ndarray,
    sums: np.ndarray,
    counts: np.ndarray,
    rewards: np.ndarray,
    nxt_flat: np.ndarray,
    cost_flat: np.ndarray,
    first_flat: np.ndarray,
    n_valid: np.ndarray,
    start: int,
    where: np.ndarray,
    left: int,
    u: np.ndarray,
    used: int,
    epsilon: float,
    gamma: float,
    max_distance: float,
    running_average: bool,
) -> tuple[int, int]:
    """Run episodes one after the other while the random numbers ``u[used:]`` suffice.

    ``where`` = [state, travelled distance] of the running episode (resumed
    on the next call); ``left`` episodes remain, the running one included.
    Each step takes ``u[used]`` (explore when below epsilon) and ``u[used +
    1]`` (which valid action), reads the greedy action argmax Q(s, .) and the
    target r(s') + gamma max Q(s', .) from ``q`` as the earlier steps left it
    (numpy's argmax and max, NaN first), writes Q(s, a) (or its running mean)
    and adds the edge's cost; an episode ends once its distance exceeds
    ``max_distance``, and the next one starts in ``start``.

    Returns:
        (episodes left, random numbers used).
    """
    n_act = q.shape[1]
    q_flat = q.reshape(-1)
    s = np.int64(where[0])
    d = where[1]
    while left > 0 and used + 2 <= u.shape[0]:
        base = s * n_act
        if u[used] < epsilon:
            action = first_flat[base + np.int64(u[used + 1] * n_valid[s])]
        else:
            action = 0
            best = q[s, 0]
            if best == best:
                for a in range(1, n_act):
                    v = q[s, a]
                    if v != v:
                        action = a
                        break
                    if v > best:
                        best = v
                        action = a
        used += 2
        flat = base + action
        after = nxt_flat[flat]
        top = q[after, 0]
        if top == top:
            for a in range(1, n_act):
                v = q[after, a]
                if v != v:
                    top = v
                    break
                if v > top:
                    top = v
        target = rewards[after] + gamma * top
        if running_average:
            sums[flat] += target
            counts[flat] += 1.0
            q_flat[flat] = sums[flat] / counts[flat]
        else:
            q_flat[flat] = target
        d += cost_flat[flat]
        if d <= max_distance:
            s = after
        else:
            left -= 1
            s = np.int64(start)
            d = 0.0
    where[0] = s
    where[1] = d
    return left, used


__all__ = ["lockstep", "sequential"]
