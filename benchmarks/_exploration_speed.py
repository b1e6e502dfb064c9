"""Exploration speed of today's code against the baseline commit, interleaved (issue 17).

Part ``speed`` of ``benchmarks/exploration.py``. Three figures, each from
``rounds`` rounds that run the baseline and today's code one after the other
in fresh single-threaded processes (the order alternates between rounds), so
both see the same machine and load; times are the children's CPU time:

- ``simulate``: one RL-IAC run of ``steps`` steps with the paper's ISL forest
  on the benchmark's long corridor (same environment file, same pixel cache):
  total CPU, CPU a step over the last fifth (the forest full at 100,000
  samples) and whether the two logs are equal record for record;
- ``cli``: the command of issue 17, ``rliac-eval exploration long-corridor
  --strategy rliac --runs 1 --steps 300`` into a fresh folder (generation,
  pixel cache, run, report), CPU of the process, and whether the two runs'
  CSV logs are equal;
- ``3000``: today's code runs 3000 steps; the baseline's 3000 steps are
  extrapolated from its ``simulate`` runs (measured steps + the rest at its
  end-of-run cost a step, which stays flat once the dataset is full), or run
  with ``long_baseline`` (about 20 CPU minutes) and its curve compared.
"""

from __future__ import annotations

import csv
import statistics
import tempfile
from pathlib import Path
from typing import Any

from _baseline import BASELINE, baseline_tree, run_child, spread

SPEEDUP_TARGET = 3.0

SIMULATE = r"""
import json, sys, time
c0 = time.process_time()
from pathlib import Path
from rliac_eval.exploration.environment import environment_from_dataset
from rliac_eval.exploration.learners import LearnerSpec
from rliac_eval.exploration.pixels import PixelCache
from rliac_eval.exploration.simulator import SimulationConfig, simulate
cache, steps = Path(sys.argv[1]), int(sys.argv[2])
env = environment_from_dataset(sorted(cache.glob("long-corridor-*.mcap"))[0])
pixels = PixelCache.load(cache / "pixels.npz")
config = SimulationConfig("rliac", seed=0, steps=steps, eval_pixels=300)
learner = LearnerSpec("isl").build(0)
stamps = []
c1 = time.process_time()
res = simulate(env, pixels, learner, config, on_step=lambda s: stamps.append(time.process_time()))
c2 = time.process_time()
rows = [[r.step, r.time_s, r.region, r.frame, r.error, r.region_error, r.progress] for r in res.records]
tail = max(1, steps // 5)
print(json.dumps({"setup_s": c1 - c0, "run_s": c2 - c1, "tail_step_s": (stamps[-1] - stamps[-1 - tail]) / tail,
                  "records": rows}))
"""

CLI = r"""
import json, sys, time
c0 = time.process_time()
from rliac_eval.cli import main
try:
    main(sys.argv[1:], standalone_mode=False)
finally:
    print(json.dumps({"cpu_s": time.process_time() - c0}))
"""


def _first_difference(a: list[Any], b: list[Any]) -> int | None:
    for k, (x, y) in enumerate(zip(a, b, strict=False)):
        if x != y:
            return k
    return None if len(a) == len(b) else min(len(a), len(b))


def _curve(folder: Path) -> list[list[str]]:
    """step, time, region, frame and error of the run's CSV log (columns both versions write)."""
    [path] = sorted((folder / "runs").glob("rliac-run*.csv"))
    with path.open() as fh:
        return [
            [r["step"], r["time_s"], r["region"], r["frame"], r["error"]]
            for r in csv.DictReader(fh)
        ]


def bench_speed(
    cache: Path, *, rounds: int = 3, steps: int = 300, cli: bool = True, long_steps: int = 3000,
    long_baseline: bool = False, rev: str = BASELINE,
) -> dict[str, Any]:  # fmt: skip
    """Print the figures (see the module docstring) and return them."""
    old_tree = baseline_tree(rev)
    print(
        f"speed: baseline {rev[:10]} (extracted to {old_tree}) against today's code, {rounds} rounds"
    )
    sims: dict[str, list[dict[str, Any]]] = {"old": [], "new": []}
    for k in range(rounds):
        for side in ("old", "new") if k % 2 == 0 else ("new", "old"):
            tree = old_tree if side == "old" else None
            sims[side].append(run_child(SIMULATE, [str(cache), str(steps)], tree))
            r = sims[side][-1]
            print(f"  round {k + 1} {side}: {steps} steps {r['run_s']:.1f} s CPU, "
                  f"{r['tail_step_s'] * 1e3:.0f} ms a step at the end", flush=True)  # fmt: skip
    same = [
        _first_difference(o["records"], n["records"])
        for o, n in zip(sims["old"], sims["new"], strict=True)
    ]
    out: dict[str, Any] = {"speed_rounds": rounds, "speed_steps": steps}
    for key, label in (
        ("run_s", f"{steps}-step run, CPU s"),
        ("tail_step_s", "CPU s a step, last fifth"),
    ):
        old = [r[key] for r in sims["old"]]
        new = [r[key] for r in sims["new"]]
        ratios = [o / n for o, n in zip(old, new, strict=True)]
        print(f"{label:<34} baseline {spread(old)}  today {spread(new)}  "
              f"speed-up {spread(ratios)}  target >= {SPEEDUP_TARGET:g}  "
              f"{'ok' if statistics.median(ratios) >= SPEEDUP_TARGET else 'MISSED'}")  # fmt: skip
        out[f"speed_{key}_old"], out[f"speed_{key}_new"], out[f"speed_{key}_ratio"] = (
            old,
            new,
            ratios,
        )
    print(f"  logs equal record for record in every round: {all(d is None for d in same)}"
          + ("" if all(d is None for d in same) else f" (first difference at step {same})"))  # fmt: skip
    out["speed_logs_equal"] = all(d is None for d in same)

    if cli:
        cpu: dict[str, list[float]] = {"old": [], "new": []}
        curves: dict[str, list[list[str]]] = {}
        for k in range(rounds):
            for side in ("old", "new") if k % 2 == 0 else ("new", "old"):
                with tempfile.TemporaryDirectory() as tmp:
                    args = ["exploration", "long-corridor", "--strategy", "rliac", "--runs", "1",
                            "--steps", "300", "--out", tmp, "--quiet"]  # fmt: skip
                    r = run_child(CLI, args, old_tree if side == "old" else None)
                    cpu[side].append(r["cpu_s"])
                    curves[side] = _curve(Path(tmp))
                print(
                    f"  round {k + 1} {side}: the issue's command {r['cpu_s']:.1f} s CPU",
                    flush=True,
                )
        ratios = [o / n for o, n in zip(cpu["old"], cpu["new"], strict=True)]
        print(f"{'issue command (300 steps), CPU s':<34} baseline {spread(cpu['old'])}  "
              f"today {spread(cpu['new'])}  speed-up {spread(ratios)}")  # fmt: skip
        diff = _first_difference(curves["old"], curves["new"])
        print(
            f"  its CSV logs equal: {diff is None}"
            + ("" if diff is None else f" (from row {diff})")
        )
        out.update(cli_cpu_old=cpu["old"], cli_cpu_new=cpu["new"], cli_ratio=ratios,
                   cli_logs_equal=diff is None)  # fmt: skip

    if long_steps:
        new_long = run_child(SIMULATE, [str(cache), str(long_steps)])
        old_est = [r["run_s"] + (long_steps - steps) * r["tail_step_s"] for r in sims["old"]]
        est = statistics.median(old_est)
        print(f"{long_steps}-step run: today {new_long['run_s'] / 60:.1f} min CPU measured; baseline "
              f"{est / 60:.1f} min extrapolated ({spread([e / 60 for e in old_est])}); "
              f"speed-up {est / new_long['run_s']:.2f}")  # fmt: skip
        out.update(long_new_s=new_long["run_s"], long_old_estimate_s=old_est)
        if long_baseline:
            old_long = run_child(SIMULATE, [str(cache), str(long_steps)], old_tree)
            diff = _first_difference(old_long["records"], new_long["records"])
            print(f"  baseline measured: {old_long['run_s'] / 60:.1f} min CPU, speed-up "
                  f"{old_long['run_s'] / new_long['run_s']:.2f}; logs equal: {diff is None}")  # fmt: skip
            out.update(long_old_s=old_long["run_s"], long_logs_equal=diff is None)
    return out
