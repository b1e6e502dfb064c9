"""Where an exploration step's CPU time goes, and the full reproduce's exploration extrapolated (issue 21 item 6).

Runs one exploration run in this process (``rliac-eval exploration`` with the
paper's learner: 50 trees, 4 retrained on 70 % of up to 100,000 samples, 500
pixels a frame) on a building at its default size, and times each phase of
every step in CPU seconds (``time.process_time``: load inflates it less than
wall), in blocks of 100 steps: the forest's retraining, adding the frame's
samples (with their binning), predicting the held-out pixels (overall error,
every step), predicting the grabbed frame (meta-learner) and the strategy's
choice (RL-IAC's planner). It prints each block and the dataset's size, then
extrapolates a 3000-step run from the last blocks (the cost a step is flat
once the dataset is full) and the full ``reproduce``'s exploration (2
corridors x 4 strategies x 5 runs on ``--jobs 2``) from the strategies timed.

The target (issue 21 item 6): the whole full ``reproduce`` within 3 h wall on
a 2-core machine with ``--jobs 2``; this script measures the exploration's
share of it (target printed: <= 1.5 h, half the budget, since the ISL and
data waves take most of the rest; see docs/benchmarks.md).

    .venv/bin/python benchmarks/exploration_phases.py                # RL-IAC and uniform, 1000 steps
    .venv/bin/python benchmarks/exploration_phases.py --out /tmp/lc --strategy rliac --steps 500

The first call generates the building and its pixel cache into ``--out``
(about 1 min CPU for the long corridor's 2780 frames); later calls reuse them.
"""

from __future__ import annotations

import argparse
import inspect
import json
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import report, single_core

single_core()

from rliac_eval.exploration import runner, strategies  # noqa: E402
from rliac_eval.exploration.experiment import ExperimentOptions, run_experiment  # noqa: E402
from rliac_eval.isl import forest  # noqa: E402

PHASES = (
    "forest retrain (4 trees)",
    "add samples + binning",
    "held-out prediction",
    "meta: predict the frame",
    "strategy (planner)",
)
#: Runs of the full reproduce per corridor and strategy, and its worker processes.
RUNS, JOBS, STEPS = 5, 2, 3000
#: The exploration's share of the 3 h budget.
TARGET_H = 1.5


class Phases:
    """Accumulates the CPU time of wrapped methods per 100-step block."""

    def __init__(self) -> None:
        self.acc: dict[str, dict[int, float]] = {}
        self.samples: dict[int, int] = {}
        self.step = 0
        self.total = 0.0

    def wrap(self, owner: Any, name: str, label: str, *, tick: bool = False) -> None:
        """Time ``owner.name`` under ``label``; ``tick``: it runs once a step (counts steps)."""
        func: Callable[..., Any] = getattr(owner, name)

        def timed(obj: Any, *args: Any, **kwargs: Any) -> Any:
            t0 = time.process_time()
            out = func(obj, *args, **kwargs)
            block = self.step // 100
            per = self.acc.setdefault(label, {})
            per[block] = per.get(block, 0.0) + time.process_time() - t0
            if tick:
                self.step += 1
                self.samples[self.step // 100] = obj.forest.n_samples_
            return out

        setattr(owner, name, timed)


def install(phases: Phases) -> Callable[[], None]:
    """Wrap the phases' methods; returns the function that puts them back."""
    saved = [
        (forest.OnlineForest, "retrain", forest.OnlineForest.retrain),
        (forest.OnlineForest, "add_samples", forest.OnlineForest.add_samples),
        (forest.CachedRows, "predict_salient", forest.CachedRows.predict_salient),
        (forest.OnlineForest, "predict_proba", forest.OnlineForest.predict_proba),
    ]
    phases.wrap(forest.OnlineForest, "retrain", PHASES[0])
    phases.wrap(forest.OnlineForest, "add_samples", PHASES[1])
    phases.wrap(forest.CachedRows, "predict_salient", PHASES[2], tick=True)
    phases.wrap(forest.OnlineForest, "predict_proba", PHASES[3])
    for _, cls in inspect.getmembers(strategies, inspect.isclass):
        if "next_region" in cls.__dict__:
            saved.append((cls, "next_region", cls.__dict__["next_region"]))
            phases.wrap(cls, "next_region", PHASES[4])
    original = runner.simulate

    def simulate(*args: Any, **kwargs: Any) -> Any:
        t0 = time.process_time()
        out = original(*args, **kwargs)
        phases.total = time.process_time() - t0
        return out

    runner.simulate = simulate  # type: ignore[assignment]

    def restore() -> None:
        for owner, name, func in saved:
            setattr(owner, name, func)
        runner.simulate = original  # type: ignore[assignment]

    return restore


def time_run(building: str, strategy: str, steps: int, out: Path) -> dict[str, Any]:
    """One run's phases (fresh runs folder each time: a finished run would be reused)."""
    for old in (out / runner.RUNS_DIR).glob(f"*{strategy}*"):
        old.unlink()
    phases = Phases()
    restore = install(phases)
    try:
        run_experiment(
            ExperimentOptions(
                env=building, out=out, strategies=(strategy,), runs=1, steps=steps, quiet=True
            )
        )
    finally:
        restore()
    # Block b holds steps 100 b + 1 .. 100 b + 100; samples[b] is the dataset's size at the
    # last step counted under b. A block is flat when the dataset was already full before it.
    full = phases.samples[max(phases.samples)]
    complete = range(1, steps // 100)
    flat = [b for b in complete if phases.samples.get(b - 1) == full][-5:]
    if not flat:
        msg = (
            f"{strategy}: the learner's dataset ({full} samples at the end) was not full before a "
            f"complete 100-step block of the {steps} steps; run more --steps (500 or more)"
        )
        raise SystemExit(msg)
    per_step = {
        label: sum(phases.acc.get(label, {}).get(b, 0.0) for b in flat) / (100 * len(flat))
        for label in PHASES
    }
    other = (phases.total - sum(sum(v.values()) for v in phases.acc.values())) / steps
    full_step = sum(per_step.values()) + other
    return {
        "strategy": strategy,
        "steps": steps,
        "simulate_cpu_s": round(phases.total, 1),
        "blocks": {
            label: {b: round(v, 2) for b, v in phases.acc.get(label, {}).items()}
            for label in PHASES
        },
        "dataset_size": phases.samples,
        "ms_a_step_dataset_full": {k: round(1000 * v, 2) for k, v in per_step.items()},
        "ms_a_step_other": round(1000 * other, 2),
        "run_3000_cpu_s": round(phases.total + (STEPS - steps) * full_step, 1),
    }


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--building", default="long-corridor")
    ap.add_argument("--strategy", default="rliac,uniform", help="comma-separated")
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument(
        "--out",
        type=Path,
        default=Path(tempfile.gettempdir()) / "rliac-bench-exploration-phases",
        help="folder of the building and its pixel cache (made once, then reused)",
    )
    args = ap.parse_args()
    results = [time_run(args.building, s, args.steps, args.out) for s in args.strategy.split(",")]
    for r in results:
        print(json.dumps(r))
    # The full reproduce runs rliac, uniform, schmidhuber and random 5 times each per corridor;
    # strategies not timed here cost like uniform (no planner), RL-IAC like itself.
    cost = {r["strategy"]: r["run_3000_cpu_s"] for r in results}
    plain = cost.get("uniform", max(cost.values()))
    corridor = RUNS * (cost.get("rliac", plain) + 3 * plain)
    wall_h = corridor / JOBS / 3600
    print(
        f"{args.building}: 20 runs of 3000 steps {corridor:.0f} s CPU, {wall_h:.2f} h on {JOBS} idle "
        "cores; both corridors counted as two of this one (the short one costs about as much a "
        "step: same forest, fewer held-out frames)"
    )
    ok = report(
        "full reproduce's exploration, 2 cores, wall", 2 * wall_h, "h", TARGET_H,
        higher_is_better=False,
    )  # fmt: skip
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
