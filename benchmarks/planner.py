"""Why RL-IAC's episode planner misses far regions (issue 21 item 2).

On the generated long corridor (its region layout), rewards as late in an
R-MAX phase: the regions within H hops of the robot visited (progress 0.02),
the others still at R-MAX (1). For 5 start regions (the graph's most
eccentric one and 4 random ones) x 20 seeds, the episodes' greedy action at
the start is compared with exact value iteration (same rewards, gamma 0.9),
one factor changed at a time: the episode budget, epsilon, the reference's
1/n running average, lockstep against one episode after the other, more
episodes. Prints, per case, how often the action is an exact best one, the
episodes' Q of the exact best action against its exact value, and the time
a plan takes.

    .venv/bin/python benchmarks/planner.py            # about 2 min on a quiet core
    .venv/bin/python benchmarks/planner.py --hops 8 --frames 300
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np

from rliac_eval.exploration.environment import environment_from_dataset
from rliac_eval.exploration.experiment import generated_dataset
from rliac_eval.exploration.navigation import ActionTable
from rliac_eval.exploration.strategies import plan_exact, plan_q_learning

FACTORS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("paper: 1 km, eps 0.1, one after the other", {}),
    ("lockstep (this code before issue 21)", {"lockstep": True}),
    ("10 km episodes", {"max_distance_m": 10_000.0}),
    ("100 m episodes", {"max_distance_m": 100.0}),
    ("eps 0.5", {"epsilon": 0.5}),
    ("1/n running average (reference)", {"running_average": True}),
    ("10,000 episodes", {"episodes": 10_000}),
)


def case(
    g: nx.Graph, t: ActionTable, start: int, hops: int, seeds: int, **kw: Any
) -> tuple[float, float, float]:
    """(share of exact best actions, mean Q of the exact best action, its exact value)."""
    index = {n: i for i, n in enumerate(t.nodes)}
    far = nx.single_source_shortest_path_length(g, start)
    rewards = np.array([0.02 if far[n] <= hops else 1.0 for n in t.nodes])
    s = index[start]
    exact = plan_exact(t, rewards)[s]
    best = float(exact.max())
    agree, q_best = 0, []
    for k in range(seeds):
        q = plan_q_learning(t, rewards, s, np.random.default_rng(k), **kw)[s]
        agree += bool(exact[int(q.argmax())] >= best - 1e-9 * (1.0 + abs(best)))
        q_best.append(float(q[int(exact.argmax())]))
    return agree / seeds, float(np.mean(q_best)), best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300, help="frames of the building")
    parser.add_argument("--hops", default="2,5,8", help="R-MAX beyond these hops (comma list)")
    parser.add_argument("--seeds", type=int, default=20, help="plans per start region")
    parser.add_argument("--cache", type=Path, default=Path("/tmp/rliac-bench-planner"))
    args = parser.parse_args()
    path = generated_dataset(
        "long-corridor", args.cache, frames=args.frames, size=(160, 120), seed=0, quiet=True
    )
    g = environment_from_dataset([path], use_layout=True).graph
    t = ActionTable.from_graph(g)
    w = np.array([d["weight"] for _, _, d in g.edges(data=True)])
    ecc = nx.eccentricity(g)
    print(
        f"long corridor: {t.n_states} regions, {len(w)} edges of {w.mean():.2f} m on average "
        f"({w.min():.2f}-{w.max():.2f}; 1 km = about {1000 / w.mean():.0f} moves), "
        f"diameter {max(ecc.values())} hops"
    )
    rng = np.random.default_rng(0)
    starts = [max(ecc, key=lambda n: ecc[n]), *rng.choice(list(g.nodes), 4, replace=False)]
    for hops in (int(h) for h in args.hops.split(",")):
        for name, kw in FACTORS:
            t0 = time.perf_counter()
            rows = [case(g, t, int(n), hops, args.seeds, **kw) for n in starts]
            ms = (time.perf_counter() - t0) / (len(starts) * args.seeds) * 1000
            agree, q_best, exact = (float(np.mean([r[i] for r in rows])) for i in range(3))
            print(
                f"R-MAX beyond {hops} hops | {name:42s} | exact best action {agree:.2f} | "
                f"its Q {q_best:.3f} (exact {exact:.3f}) | {ms:.0f} ms a plan",
                flush=True,
            )


if __name__ == "__main__":
    main()
