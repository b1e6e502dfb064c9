"""Benchmark of ``rliac-data convert`` on a generated ENSTA-style ROS 1 bag.

Figures (each printed with its ratio to the target):

1. wall time of ``rliac-data convert BAG OUT.mcap`` (decode, pair, tf lookup,
   re-encode, zstd chunks compressed on a worker thread) against
   ``rosbags-convert --src BAG --dst DIR --dst-storage mcap --compress zstd
   --compress-mode storage`` (rosbag1 -> rosbag2 MCAP with zstd chunks) on
   the same bag; target ratio >= 1.0 (issue 17). The two run interleaved,
   ``--runs`` times each (default 3), and the median and spread (min-max) of
   each are printed, so that a shared machine's load hits both alike. Also
   shown: CPU time (user + sys of the process), our ``--compression lz4`` and
   ``none``, and rosbags-convert writing plain MCAP (the old anchor).
2. peak RSS of converting the N-frame bag against the N/10-frame bag; target
   ratio <= 1.3 (memory bounded, not growing with the bag).

The bag is made from ``--render`` frames rendered by the generator, driven
round the same loop until it holds ``--frames`` frames (rendering 2000 frames
would dominate the run); stamps advance at 5 Hz throughout.

Usage::

    .venv/bin/python benchmarks/convert.py            # 2000 vs 200 frames, 320x240, 3 runs
    .venv/bin/python benchmarks/convert.py --quick    # 400 vs 40 frames, 160x120
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

VENV_BIN = Path(sys.executable).parent
PERIOD_NS = 200_000_000

_MEASURE = r"""
import json, resource, subprocess, sys, time
t = time.perf_counter()
proc = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
wall = time.perf_counter() - t
ru = resource.getrusage(resource.RUSAGE_CHILDREN)
print(json.dumps({"rc": proc.returncode, "wall_s": wall, "cpu_s": ru.ru_utime + ru.ru_stime,
                  "maxrss_mib": ru.ru_maxrss / 1024, "stderr": proc.stderr[-2000:]}))
"""


class LoopedBuilding:
    """A generated building whose rendered views repeat until ``frames`` frames."""

    def __init__(self, building: Any, frames: int) -> None:
        self._b = building
        self._views = list(building.views())
        self.frame_count = frames

    def __getattr__(self, name: str) -> Any:
        return getattr(self._b, name)

    def views(self) -> Any:
        first = self._views[0].frame.stamp_ns
        for i in range(self.frame_count):
            lap, k = divmod(i, len(self._views))
            view = self._views[k]
            frame = dataclasses.replace(
                view.frame, name=f"lap{lap}/{view.frame.name}", stamp_ns=first + i * PERIOD_NS
            )
            yield dataclasses.replace(view, frame=frame)


def measure(cmd: list[str]) -> dict[str, Any]:
    """Wall time, CPU time and peak RSS of one command run in a fresh process."""
    out = subprocess.run(
        [sys.executable, "-c", _MEASURE, *cmd], capture_output=True, text=True, check=True
    )
    result: dict[str, Any] = json.loads(out.stdout)
    if result["rc"] != 0:
        msg = f"{' '.join(cmd)} failed:\n{result['stderr']}"
        raise RuntimeError(msg)
    return result


def make_bags(work: Path, *, frames: int, small: int, render: int, size: tuple[int, int]) -> None:
    from rliac_data.converters import write_native
    from rliac_data.synth import generate

    t = time.perf_counter()
    building = generate("office", frames=render, seed=0, size=size)
    for n, name in ((frames, "big"), (small, "small")):
        (work / name).mkdir()
        looped = LoopedBuilding(building, n)
        write_native("ensta-rosbag", looped, work / name / "ensta.bag", quiet=True)
    print(f"made the bags ({frames} and {small} frames) in {time.perf_counter() - t:.0f} s")


def _median_spread(values: list[float]) -> tuple[float, float, float]:
    ordered = sorted(values)
    return statistics.median(ordered), ordered[0], ordered[-1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=2000, help="frames of the big bag")
    parser.add_argument("--size", default="320x240", help="image size WxH")
    parser.add_argument("--render", type=int, default=50, help="distinct rendered frames")
    parser.add_argument("--runs", type=int, default=3, help="interleaved runs of each command")
    parser.add_argument("--quick", action="store_true", help="400 vs 40 frames at 160x120")
    parser.add_argument("--keep", type=Path, help="work in this folder and keep it")
    args = parser.parse_args()
    if args.quick:
        args.frames, args.size, args.render = 400, "160x120", 40
    small = max(20, args.frames // 10)
    width, height = (int(v) for v in args.size.split("x"))
    work = args.keep or Path(tempfile.mkdtemp(prefix="rliac-bench-convert-"))
    work.mkdir(parents=True, exist_ok=True)
    big, little = work / "big" / "ensta.bag", work / "small" / "ensta.bag"
    rliac = [str(VENV_BIN / "rliac-data"), "convert", "--quiet", "--force"]
    rosbags = [str(VENV_BIN / "rosbags-convert"), "--src", str(big), "--dst-storage", "mcap"]
    commands = {
        "rliac-data convert (zstd)": [*rliac, str(big), str(work / "big.mcap")],
        "rosbags-convert (mcap, zstd)": [
            *rosbags, "--dst", str(work / "r2z"), "--compress", "zstd", "--compress-mode", "storage"
        ],
        "rliac-data convert --compression lz4": [
            *rliac, str(big), str(work / "lz4.mcap"), "--compression", "lz4"
        ],
        "rliac-data convert --compression none": [
            *rliac, str(big), str(work / "none.mcap"), "--compression", "none"
        ],
        "rosbags-convert (mcap)": [*rosbags, "--dst", str(work / "r2")],
    }  # fmt: skip
    results: dict[str, list[dict[str, Any]]] = {label: [] for label in commands}
    try:
        if not (big.is_file() and little.is_file()):
            make_bags(
                work, frames=args.frames, small=small, render=args.render, size=(width, height)
            )
        for run in range(args.runs):
            for label, cmd in commands.items():
                for out in (work / "r2", work / "r2z"):
                    shutil.rmtree(out, ignore_errors=True)
                results[label].append(measure(cmd))
            print(f"run {run + 1}/{args.runs} done")
        ours_small = measure([*rliac, str(little), str(work / "small.mcap")])
        bag_mib = big.stat().st_size / 2**20
        sizes = {
            "zstd": (work / "big.mcap").stat().st_size / 2**20,
            "lz4": (work / "lz4.mcap").stat().st_size / 2**20,
            "none": (work / "none.mcap").stat().st_size / 2**20,
        }
    finally:
        if args.keep is None:
            shutil.rmtree(work, ignore_errors=True)
    report(args.frames, small, (width, height), bag_mib, results, ours_small, sizes)


def _verdict(ok: bool) -> str:
    return "met" if ok else "NOT met"


def report(
    n: int,
    small: int,
    size: tuple[int, int],
    bag_mib: float,
    results: dict[str, list[dict[str, Any]]],
    ours_small: dict[str, Any],
    sizes: dict[str, float],
) -> None:
    """Print every figure (median and spread over the runs) with its ratio to the target."""
    runs = len(next(iter(results.values())))
    print(f"bag: {n} frames of {size[0]}x{size[1]}, {bag_mib:.0f} MiB; {runs} interleaved runs")
    print(f"load average before the report: {os.getloadavg()[0]:.1f} (2 cores)")
    for label, ms in results.items():
        wall = _median_spread([m["wall_s"] for m in ms])
        cpu = _median_spread([m["cpu_s"] for m in ms])
        print(
            f"{label:38s} wall {wall[0]:6.2f} s ({wall[1]:.2f}-{wall[2]:.2f}), "
            f"{n / wall[0]:6.1f} frames/s; CPU {cpu[0]:6.2f} s ({cpu[1]:.2f}-{cpu[2]:.2f})"
        )
    ours, anchor = results["rliac-data convert (zstd)"], results["rosbags-convert (mcap, zstd)"]
    ratios = [a["wall_s"] / o["wall_s"] for o, a in zip(ours, anchor, strict=True)]
    cpu_ratios = [a["cpu_s"] / o["cpu_s"] for o, a in zip(ours, anchor, strict=True)]
    wall_r, cpu_r = _median_spread(ratios), _median_spread(cpu_ratios)
    print(
        f"speed ratio vs rosbags-convert zstd, wall: {wall_r[0]:.2f} "
        f"({wall_r[1]:.2f}-{wall_r[2]:.2f}; target >= 1.0: {_verdict(wall_r[0] >= 1.0)})"
    )
    print(
        f"speed ratio vs rosbags-convert zstd, CPU:  {cpu_r[0]:.2f} ({cpu_r[1]:.2f}-{cpu_r[2]:.2f})"
    )
    plain = _median_spread(
        [
            a["wall_s"] / o["wall_s"]
            for o, a in zip(ours, results["rosbags-convert (mcap)"], strict=True)
        ]
    )
    print(f"speed ratio vs rosbags-convert plain mcap, wall: {plain[0]:.2f}")
    print(
        "output size: "
        + ", ".join(
            f"{k} {v:.0f} MiB ({bag_mib / v:.2f}x smaller than the bag)" for k, v in sizes.items()
        )
    )
    big_mib = statistics.median(m["maxrss_mib"] for m in ours)
    small_mib = ours_small["maxrss_mib"]
    mem = big_mib / small_mib
    print(f"peak RSS: {big_mib:.0f} MiB for {n} frames, {small_mib:.0f} MiB for {small} frames")
    print(f"memory ratio: {mem:.2f} (target <= 1.3: {_verdict(mem <= 1.3)})")


if __name__ == "__main__":
    main()
