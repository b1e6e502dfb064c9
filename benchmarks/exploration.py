"""Exploration benchmark targets (issues 8, 15): planning, meta-learner, run time, Dask, findings.

Prints each figure with its ratio to the target (ratio = measured / target:
<= 1 meets a time target, >= 1 meets the speed-up target) and, where the
paper gives one, how many times faster than the paper's timing it is.

    .venv/bin/python benchmarks/exploration.py            # planning, meta, run, dask (~2 min)
    .venv/bin/python benchmarks/exploration.py --quick    # smaller run and Dask parts
    .venv/bin/python benchmarks/exploration.py --parts speed  # issue 17: vs the baseline commit
    .venv/bin/python benchmarks/exploration.py --parts lockstep
    .venv/bin/python benchmarks/exploration.py --findings --jobs 2   # issue 21 item 5 (hours)
    .venv/bin/python benchmarks/exploration.py --ablation --jobs 2
    .venv/bin/python benchmarks/exploration.py --sweep --jobs 2

``--findings``, ``--ablation`` and ``--sweep`` (benchmarks/_findings.py):
the area under the error curve per strategy on the three buildings at the
paper's 10 runs x 3000 steps and learner; the RL-IAC - uniform gap on the
long corridor (5 runs) with each of issue 21's changes switched back; that
gap against the share of rooms made empty. ``--runs``, ``--steps``,
``--frames``, ``--size``, ``--strategies``, ``--buildings`` shrink them,
and every table then says "NOT the paper's sizes".

The other parts' synthetic long-corridor building (300 frames, 160x120) and its
pixel caches are made once under ``--cache`` (default /tmp/rliac-bench-exploration).
Everything runs on one core per process (BLAS/OpenMP threads = 1).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, ClassVar  # noqa: E402

import numpy as np  # noqa: E402
from _exploration_speed import bench_speed  # noqa: E402  (benchmarks/)
from _findings import add_arguments, run_modes  # noqa: E402  (benchmarks/)

from rliac_eval.exploration.environment import Environment, environment_from_dataset  # noqa: E402
from rliac_eval.exploration.experiment import (  # noqa: E402
    ExperimentOptions,
    dataset_paths,
    pixel_cache,
)
from rliac_eval.exploration.learners import LearnerSpec  # noqa: E402
from rliac_eval.exploration.metalearner import MetaLearner  # noqa: E402
from rliac_eval.exploration.navigation import ActionTable, graph_from_edges  # noqa: E402
from rliac_eval.exploration.runner import (  # noqa: E402
    claim_output,
    execute,
    make_specs,
    prepare_output,
    warm_up,
)
from rliac_eval.exploration.simulator import SimulationConfig, simulate  # noqa: E402
from rliac_eval.exploration.strategies import STRATEGIES, RlIac, plan_q_learning  # noqa: E402
from rliac_eval.metrics.f1 import f1_error  # noqa: E402

PLANNING_TARGET_S = 0.025
PLANNING_PAPER_S = (0.250, 0.300)
META_TARGET_S = 0.010
META_PAPER_S = (0.100, 0.150)
RUN_TARGET_S = 20 * 60.0
SPEEDUP_TARGET = 1.7

#: The lighter ISL forest of the Dask runs (see docs/exploration.md): on this
#: shared 2-core machine 20 runs of the paper's forest (50 trees, 4 retrained per frame on
#: up to 100,000 samples) do not fit in an hour.
LIGHT_FOREST = {"n_trees": 10, "trees_per_update": 1, "max_samples": 5000}
#: Pixels learnt per frame in the Dask and lockstep runs (paper 500).
LIGHT_SAMPLES_PER_FRAME = 100


def show(
    name: str, value: float, unit: str, target: float, paper: tuple[float, float] | None = None
) -> None:
    """Print one figure with its ratio to the target (and to the paper's range)."""
    line = (
        f"{name:<48} {value:10.4g} {unit:<4} target {target:g} {unit}  ratio {value / target:6.3f}"
    )
    if paper is not None:
        line += f"  (paper {paper[0]:g}-{paper[1]:g} {unit}: x{paper[0] / value:.1f}-{paper[1] / value:.1f} faster)"
    print(line, flush=True)


def lattice(rows: int, cols: int, spacing_m: float = 5.0) -> ActionTable:
    """A rows x cols lattice of regions, edges ``spacing_m`` long."""
    cent, edges = {}, []
    for r in range(rows):
        for c in range(cols):
            i = r * cols + c
            cent[i] = (c * spacing_m, r * spacing_m)
            if c + 1 < cols:
                edges.append((i, i + 1, "right"))
            if r + 1 < rows:
                edges.append((i, i + cols, "up"))
    return ActionTable.from_graph(graph_from_edges(cent, edges))


def bench_planning(repeats: int) -> dict[str, float]:
    """1000 episodes of 1 km on a 30-region graph (6x5 lattice, 5 m edges)."""
    table = lattice(5, 6)
    rng = np.random.default_rng(0)
    rewards = rng.random(table.n_states)
    plan_q_learning(table, rewards, 0, rng)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        plan_q_learning(table, rewards, int(rng.integers(30)), rng)
        times.append(time.perf_counter() - t0)
    med = statistics.median(times)
    show("Q-learning planning, 1000 episodes, 30 regions", med * 1e3, "ms", PLANNING_TARGET_S * 1e3,
         (PLANNING_PAPER_S[0] * 1e3, PLANNING_PAPER_S[1] * 1e3))  # fmt: skip
    ref = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        plan_q_learning(table, rewards, 0, rng, max_distance_m=100.0, epsilon=0.5, gamma=0.3,
                        running_average=True, q_init_high=1e-3)  # fmt: skip
        ref.append(time.perf_counter() - t0)
    print(
        f"{'  (reference variant: 100 m episodes, running mean)':<48} {statistics.median(ref) * 1e3:10.4g} ms"
    )
    return {"planning_ms": med * 1e3, "planning_reference_ms": statistics.median(ref) * 1e3}


def setup(
    cache: Path, frames: int, size: tuple[int, int]
) -> tuple[Environment, Any, ExperimentOptions]:
    """The long-corridor environment and its pixel cache (made once under ``cache``)."""
    options = ExperimentOptions(
        env="long-corridor", out=cache, frames=frames, size=size, quiet=True
    )
    t0 = time.perf_counter()
    paths = dataset_paths(options)
    env = environment_from_dataset(paths)
    claim_output(cache, env, force=True)  # the cache folder follows the building asked for
    pixels = pixel_cache(paths, env, options)
    prepare_output(cache, env)
    print(f"setup: {env.summary()} ({time.perf_counter() - t0:.1f} s)", flush=True)
    return env, pixels, options


def bench_meta(env: Environment, pixels: Any, repeats: int) -> dict[str, float]:
    """Step 1 of an iteration: predict a frame with the ISL forest, 1 - F1, learning progress."""
    learner = LearnerSpec("isl").build(0)
    rng = np.random.default_rng(0)
    train = [f for r in env.region_frames for f in r]
    for f in rng.choice(train, size=200, replace=False):  # a dataset at the paper's cap
        x, y = pixels.samples(int(f))
        learner.partial_fit(x, y)
    meta = MetaLearner(env.n_regions)
    times, lp_times = [], []
    for k in range(repeats):
        f = int(train[k % len(train)])
        x, y = pixels.samples(f)
        x, y = x[:500], y[:500]  # SimulationConfig.meta_pixels
        t0 = time.perf_counter()
        err = f1_error(y, learner.predict_proba(x)[:, 1] >= 0.5)
        t1 = time.perf_counter()
        meta.update(int(env.frame_region[f]), err)
        t2 = time.perf_counter()
        times.append(t2 - t0)
        lp_times.append(t2 - t1)
    med = statistics.median(times)
    show("meta-learner update (predict frame + F1 + LP)", med * 1e3, "ms", META_TARGET_S * 1e3,
         (META_PAPER_S[0] * 1e3, META_PAPER_S[1] * 1e3))  # fmt: skip
    print(f"{'  (LP regression alone)':<48} {statistics.median(lp_times) * 1e6:10.4g} us")
    return {"meta_ms": med * 1e3, "meta_lp_us": statistics.median(lp_times) * 1e6}


def bench_run(env: Environment, pixels: Any, steps: int) -> dict[str, float]:
    """An RL-IAC run with the paper's ISL forest, extrapolated to 3000 steps.

    The learner's dataset is full (100,000 samples) after 200 frames, after
    which an iteration costs about the same; the last fifth of the measured
    steps gives that cost (runs shorter than ~250 steps underestimate it).
    """
    config = SimulationConfig("rliac", seed=0, steps=steps, eval_pixels=300)
    stamps: list[float] = []
    t0 = time.perf_counter()
    simulate(
        env,
        pixels,
        LearnerSpec("isl").build(0),
        config,
        on_step=lambda _s: stamps.append(time.perf_counter()),
    )
    total = time.perf_counter() - t0
    tail = max(1, steps // 5)
    per_step = (stamps[-1] - stamps[-1 - tail]) / tail
    estimate = total + (3000 - steps) * per_step
    print(
        f"{'  measured run':<48} {steps} steps in {total:.1f} s; {per_step * 1e3:.0f} ms/step at the end"
    )
    show(
        "3000-step RL-IAC run, long-corridor (extrapolated)",
        estimate / 60,
        "min",
        RUN_TARGET_S / 60,
    )
    return {
        "run_steps": steps,
        "run_measured_s": total,
        "run_per_step_s": per_step,
        "run_3000_est_s": estimate,
    }


def bench_dask(cache: Path, runs: int, steps: int) -> dict[str, float]:
    """The same runs on a LocalCluster of 1 then 2 single-threaded workers.

    The runs must be long against the cluster's hand-overs: since the
    compiled forest a 100-step run of the light forest takes about 0.4 s,
    and 4 of them showed no speed-up (1.09x), so the runs have 1000 steps.
    """
    from distributed import Client, LocalCluster

    out: dict[str, float] = {}
    for workers in (1, 2):
        folder = cache / f"dask{workers}"
        if folder.exists():
            for p in (folder / "runs").glob("*"):
                p.unlink()
        folder.mkdir(exist_ok=True)
        for name in ("environment.pkl", "environment.sha256", "pixels.npz"):
            (folder / name).write_bytes((cache / name).read_bytes())
        specs = make_specs(["random"], runs=runs, seed=1, learner=LearnerSpec("isl", LIGHT_FOREST),
                           steps=steps, eval_pixels=300,
                           samples_per_frame=LIGHT_SAMPLES_PER_FRAME)  # fmt: skip
        with (
            LocalCluster(
                n_workers=workers, threads_per_worker=1, dashboard_address=None
            ) as cluster,
            Client(cluster) as client,
        ):
            client.run(warm_up, str(folder))  # workers load the environment and pixels first
            t0 = time.perf_counter()
            execute(specs, folder, scheduler=client)
            out[f"dask_{workers}_s"] = time.perf_counter() - t0
        print(f"{'  Dask LocalCluster, ' + str(workers) + ' worker(s)':<48} {out[f'dask_{workers}_s']:10.4g} s "
              f"({runs} runs x {steps} steps)", flush=True)  # fmt: skip
    speedup = out["dask_1_s"] / out["dask_2_s"]
    show("speed-up of 2 Dask workers over 1", speedup, "x", SPEEDUP_TARGET)
    print(f"  (host: {os.cpu_count()} CPUs, shared; load average {os.getloadavg()[0]:.1f})")
    out["dask_speedup"] = speedup
    return out


class _ComparedRlIac(RlIac):
    """RL-IAC that also plans each decision with the episodes one after the other (logged)."""

    log: ClassVar[list[dict[str, Any]]] = []

    def next_region(self, current: int, progress: np.ndarray) -> int:
        kw: dict[str, Any] = {
            "episodes": self.episodes, "max_distance_m": self.max_distance_m,
            "epsilon": self.epsilon, "gamma": self.gamma,
        }  # fmt: skip
        lock = plan_q_learning(self.table, progress, current, self.rng, lockstep=True, **kw)
        k = len(self.log)
        seq = plan_q_learning(
            self.table, progress, current, np.random.default_rng(k), lockstep=False, **kw
        )
        again = plan_q_learning(
            self.table, progress, current, np.random.default_rng(10**6 + k), lockstep=True, **kw
        )
        best = {
            name: int(q[current].argmax())
            for name, q in (("lock", lock), ("seq", seq), ("again", again))
        }
        self.log.append(
            {"n_valid": int(self._n_valid[current]), "rmax": int((progress >= 1.0).sum()), **best}
        )
        if self._n_valid[current] == 0:
            return current
        if self.rng.random() < self.random_moves:
            return self.move(current, self.random_action(current))
        return self.move(current, best["lock"])


def bench_lockstep(env: Environment, pixels: Any, steps: int, seeds: int) -> dict[str, Any]:
    """How often lockstep planning picks the action that sequential planning picks.

    Along real RL-IAC runs (light forest, fixed costs; the runs follow the
    lockstep planner), each decision is also planned with the same 1000
    episodes run one after the other (another random stream) and once more in
    lockstep with another stream: that second agreement is the planner's own
    noise floor, what any two plans of the same kind share.
    """
    STRATEGIES.add("rliac-compared", _ComparedRlIac)
    _ComparedRlIac.log = []
    cpu0 = time.process_time()
    try:
        for k in range(seeds):
            config = SimulationConfig("rliac-compared", seed=k, steps=steps, eval_every=steps,
                                      eval_pixels=300, samples_per_frame=LIGHT_SAMPLES_PER_FRAME)  # fmt: skip
            simulate(env, pixels, LearnerSpec("isl", LIGHT_FOREST).build(k), config)
    finally:
        STRATEGIES.remove("rliac-compared")
    log = [d for d in _ComparedRlIac.log if d["n_valid"] > 1]  # a real choice
    late = [d for d in log if d["rmax"] <= 0.1 * env.n_regions]  # R-MAX phase (mostly) over

    def agree(rows: list[dict[str, Any]], other: str) -> float:
        return float(np.mean([d["lock"] == d[other] for d in rows])) if rows else float("nan")

    cpu = time.process_time() - cpu0
    print(f"lockstep vs sequential planning: {len(log)} decisions with a choice "
          f"({seeds} RL-IAC runs x {steps} steps, {env.n_regions} regions; {cpu:.0f} s CPU)")  # fmt: skip
    print(f"  same greedy action as the sequential planner: {agree(log, 'seq'):.3f} "
          f"(lockstep with another random stream: {agree(log, 'again'):.3f})")  # fmt: skip
    print(f"  once at most 10 % of the regions are in R-MAX ({len(late)} decisions): {agree(late, 'seq'):.3f} "
          f"(lockstep again: {agree(late, 'again'):.3f})", flush=True)  # fmt: skip
    return {
        "lockstep_decisions": len(log),
        "lockstep_agree_sequential": agree(log, "seq"),
        "lockstep_agree_lockstep": agree(log, "again"),
        "lockstep_late_decisions": len(late),
        "lockstep_late_agree_sequential": agree(late, "seq"),
        "lockstep_late_agree_lockstep": agree(late, "again"),
        "lockstep_cpu_s": cpu,
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="smaller run and Dask parts")
    parser.add_argument("--cache", type=Path, default=Path("/tmp/rliac-bench-exploration"))
    parser.add_argument(
        "--frames", type=int, default=None,
        help="building frames (findings: each building's own; the other parts: 300)",
    )  # fmt: skip
    parser.add_argument("--size", default="160x120")
    parser.add_argument(
        "--run-steps",
        type=int,
        default=None,
        help="steps of the timed run (default 240, quick 120)",
    )
    parser.add_argument(
        "--steps", type=int, default=3000, help="steps of the findings runs (paper 3000)"
    )
    parser.add_argument(
        "--lockstep-steps", type=int, default=150, help="steps of each run of the lockstep part"
    )
    parser.add_argument("--jobs", type=int, default=2, help="processes of the findings runs")
    add_arguments(parser)
    parser.add_argument(
        "--parts",
        default="planning,meta,run,dask",
        help="which figures (comma list; also: lockstep)",
    )
    parser.add_argument(
        "--dask-steps",
        type=int,
        default=None,
        help="steps of each Dask run (default 1000, quick 300)",
    )
    parser.add_argument(
        "--speed-rounds", type=int, default=3, help="rounds of the speed part (baseline, today)"
    )
    parser.add_argument("--speed-steps", type=int, default=300, help="steps of its timed runs")
    parser.add_argument(
        "--long-baseline", action="store_true", help="speed: also run the baseline's 3000 steps"
    )
    parser.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = parser.parse_args()
    try:
        w, h = (int(v) for v in args.size.split("x"))
    except ValueError:
        parser.error(f"--size: expected WxH, e.g. 160x120, but got {args.size!r}")
    args.cache.mkdir(parents=True, exist_ok=True)
    figures: dict[str, Any] = {}
    if args.findings or args.ablation or args.sweep:
        figures.update(run_modes(args))
    else:
        env, pixels, _ = setup(args.cache, args.frames or 300, (w, h))
        parts = set(args.parts.split(","))
        if "planning" in parts:
            figures.update(bench_planning(repeats=10 if args.quick else 30))
        if "meta" in parts:
            figures.update(bench_meta(env, pixels, repeats=30 if args.quick else 100))
        if "run" in parts:
            figures.update(bench_run(env, pixels, args.run_steps or (120 if args.quick else 240)))
        if "dask" in parts:
            figures.update(
                bench_dask(
                    args.cache, runs=4, steps=args.dask_steps or (300 if args.quick else 1000)
                )
            )
        if "lockstep" in parts:
            figures.update(bench_lockstep(env, pixels, steps=args.lockstep_steps, seeds=2))
        if "speed" in parts:  # issue 17: today's code against the baseline commit, interleaved
            figures.update(
                bench_speed(
                    args.cache,
                    rounds=args.speed_rounds,
                    steps=args.speed_steps,
                    cli=not args.quick,
                    long_steps=0 if args.quick else 3000,
                    long_baseline=args.long_baseline,
                )
            )
    if args.json:
        args.json.write_text(json.dumps(figures, indent=1, default=str))


if __name__ == "__main__":
    main()
