"""Publishing benchmark targets (issue 16): the report's time, reproduce --quick, Dask, the full run.

    .venv/bin/python benchmarks/reproduce.py --demo demo          # rliac-eval report on make demo's results
    .venv/bin/python benchmarks/reproduce.py --quick               # reproduce --quick, 1 process vs 2 Dask workers
    .venv/bin/python benchmarks/reproduce.py --full-parts          # one part of each heavy kind at full size,
                                                                   # and the full run extrapolated from them
    .venv/bin/python benchmarks/reproduce.py                       # (make bench) --quick, and --demo demo
                                                                   # when make demo's output is there

Figures are wall times of this machine, which other engineers share: the
load at the start of each figure is printed beside it.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import report

from rliac_eval.reproduce import ReproduceOptions, reproduce
from rliac_eval.reproduce.parts import PartTask, run_part
from rliac_eval.reproduce.plan import FULL, STRATEGIES, plan


def load() -> str:
    """The 1-minute load average (the machine is shared)."""
    return f"load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"


def demo_report(demo: Path) -> bool:
    """``rliac-eval report`` of make demo's results with its gallery (target 10 s)."""
    from rliac_eval.report import GalleryOptions, write_report

    gallery = GalleryOptions(
        datasets=(
            demo / "office.mcap",
            demo / "office.gt.mcap",
            demo / "office.seg.mcap",
            demo / "results" / "boxes" / "proposals.mcap",
        ),
        maps=(("isl", demo / "maps" / "isl"), ("bms", None)),
    )
    print(f"report of {demo}/results ({load()})")
    t0 = time.perf_counter()
    out = write_report([demo / "results"], demo / "report.bench.html", gallery_options=gallery)
    seconds = time.perf_counter() - t0
    print(f"  {out}: {out.stat().st_size / 1e6:.1f} MB")
    return report(
        "rliac-eval report on the demo results", seconds, "s", 10.0, higher_is_better=False
    )


def quick(root: Path, seeds: int) -> bool:
    """reproduce --quick in one process, then on a local Dask cluster of 2 workers."""
    from distributed import Client, LocalCluster

    times = {}
    for mode in ("serial", "dask-2"):
        out = root / mode
        shutil.rmtree(out, ignore_errors=True)
        print(f"reproduce --quick --seeds {seeds}, {mode} ({load()})")
        t0 = time.perf_counter()
        if mode == "serial":
            summary = reproduce(ReproduceOptions(out=out, quick=True, seeds=seeds))
        else:
            with (
                LocalCluster(
                    n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
                ) as cluster,
                Client(cluster) as client,
            ):
                summary = reproduce(
                    ReproduceOptions(
                        out=out, quick=True, seeds=seeds, scheduler=client.scheduler.address
                    )
                )
        times[mode] = time.perf_counter() - t0
        walls = ", ".join(f"{k} {v:.0f} s" for k, v in summary.wall_s.items())
        print(
            f"  {times[mode]:.0f} s ({walls}); {sum(1 for c in summary.claims if c.holds)} claims hold"
        )
    ok = report("reproduce --quick, 1 process", times["serial"], "s", 600.0, higher_is_better=False)
    ok &= report(
        "reproduce --quick, 2 Dask workers", times["dask-2"], "s", 600.0, higher_is_better=False
    )
    speedup = times["serial"] / times["dask-2"]
    print(f"speed-up on 2 Dask workers: {speedup:.2f}x")
    return ok


def full_parts(root: Path, seeds: int) -> bool:
    """One part of each heavy kind at the full sizes; the full run extrapolated from them."""
    waves = plan(FULL, 1)
    parts = {p.name: p for wave in waves.values() for p in wave}
    seconds: dict[str, float] = {}
    evaluation_parts = (
        "saliency-ensta-bottom-up",
        "boxes-ensta-static",
        "saliency-ensta-isl-seed0",
        "boxes-ensta-isl-seed0",
        "evolution-ensta-seed0",
    )
    for name in (
        "data-ensta",
        "data-rgbd-scenes",
        "data-ciptadi",
        "isl-ensta-seed0",
        *evaluation_parts,
    ):
        print(f"{name} at full size ({load()})")
        done = run_part(PartTask(parts[name], str(root)))
        seconds[name] = float(done["seconds"])
        print(f"  {seconds[name]:.0f} s{' (reused)' if done['reused'] else ''}")
    from rliac_eval.exploration.experiment import ExperimentOptions, run_experiment

    explore: dict[str, float] = {}
    for building in ("short-corridor", "long-corridor"):
        p = parts[f"exploration-{building}"].params
        out = root / f"explore-one-{building}"
        common: dict[str, Any] = {
            "env": building,
            "out": out,
            "frames": p["frames"],
            "size": tuple(p["size"]),
            "learner_params": p["learner_params"],
            "samples_per_frame": p["samples_per_frame"],
            "quiet": True,
        }
        print(f"{building}: building and pixel cache ({load()})")
        shutil.rmtree(out, ignore_errors=True)  # the set-up is part of the run's cost
        t0 = time.perf_counter()
        run_experiment(ExperimentOptions(strategies=("random",), runs=1, steps=1, **common))
        setup = time.perf_counter() - t0
        runs: dict[str, float] = {}
        for strategy in STRATEGIES:  # the strategies' costs differ (RL-IAC plans at every step)
            shutil.rmtree(out / "runs", ignore_errors=True)
            t0 = time.perf_counter()
            run_experiment(
                ExperimentOptions(strategies=(strategy,), runs=1, steps=p["steps"], **common)
            )
            runs[strategy] = time.perf_counter() - t0
        explore[building] = setup + sum(runs.values()) * seeds
        each = ", ".join(f"{k} {v:.0f} s" for k, v in runs.items())
        print(f"  set-up {setup:.0f} s; one run of {p['steps']} steps: {each} ({load()})")
    # ISL on RGB-D scenes: the ENSTA part's seconds per training frame times its training frames
    ensta_train = FULL.frames["ensta"] * 0.9
    rgbd = seconds["isl-ensta-seed0"] / ensta_train * FULL.frames["rgbd-scenes"] * 0.9
    isl = (seconds["isl-ensta-seed0"] + rgbd) * seeds
    data = sum(v for k, v in seconds.items() if k.startswith("data-"))
    # ENSTA's evaluation parts measured; RGB-D scenes scaled by its frames (no evolution
    # there), Ciptadi's saliency (all its frames, as many as ENSTA's eval split) as ENSTA's
    static = seconds["saliency-ensta-bottom-up"] + seconds["boxes-ensta-static"]
    per_seed = seconds["saliency-ensta-isl-seed0"] + seconds["boxes-ensta-isl-seed0"]
    ratio = FULL.frames["rgbd-scenes"] / FULL.frames["ensta"]
    evaluation = (
        static
        + (per_seed + seconds["evolution-ensta-seed0"]) * seeds
        + (static + per_seed * seeds) * ratio
        + seconds["saliency-ensta-bottom-up"] * (1 + seeds)
    )
    serial = data + isl + evaluation + sum(explore.values())
    print(
        json.dumps(
            {"data_s": data, "isl_s": isl, "evaluation_s": evaluation, "exploration_s": explore},
            indent=1,
        )
    )
    print(
        f"full run, {seeds} seeds, one process, extrapolated: {serial / 3600:.2f} h; on 2 workers about {serial / 2 / 3600:.2f} h"
    )
    return report(
        "full run (5 seeds), 2 workers, extrapolated",
        serial / 2 / 3600,
        "h",
        3.0,
        higher_is_better=False,
    )


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--demo", type=Path, help="make demo's output folder (times the report)")
    parser.add_argument(
        "--quick", action="store_true", help="reproduce --quick, serial vs 2 Dask workers"
    )
    parser.add_argument(
        "--full-parts", action="store_true", help="full-size parts and the extrapolation"
    )
    parser.add_argument("--seeds", type=int, default=None, help="seeds (quick: 2, full: 5)")
    parser.add_argument("--root", type=Path, default=Path("/tmp/rliac-bench-reproduce"))
    args = parser.parse_args()
    if not (args.demo or args.quick or args.full_parts):  # `make bench`: what runs in minutes
        args.quick = True
        args.demo = Path("demo") if (Path("demo") / "results").is_dir() else None
        print(
            "no option: --quick" + (", and --demo demo (make demo's output)" if args.demo else "")
        )
    ok = True
    if args.demo:
        ok &= demo_report(args.demo)
    if args.quick:
        ok &= quick(args.root / "quick", args.seeds or 2)
    if args.full_parts:
        ok &= full_parts(args.root / "full", args.seeds or 5)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
