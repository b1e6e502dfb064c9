"""Benchmark of ``rliac-data convert`` on a generated ENSTA-style ROS 1 bag.

Figures (each printed with its ratio to the target):

1. frames/s of ``rliac-data convert BAG OUT.mcap`` (decode, pair, tf lookup,
   re-encode, zstd chunks) against ``rosbags-convert --src BAG --dst DIR
   --dst-storage mcap`` (rosbag1 -> rosbag2 MCAP, a copy with ros1_to_cdr) on
   the same bag; target ratio >= 0.8. Also shown against rosbags-convert
   writing zstd-compressed MCAP (like ours), and both on CPU time (user + sys
   of the process), which is steadier than wall time on a shared machine.
2. peak RSS of converting the N-frame bag against the N/10-frame bag; target
   ratio <= 1.3 (memory bounded, not growing with the bag).

The bag is made from ``--render`` frames rendered by the generator, driven
round the same loop until it holds ``--frames`` frames (rendering 2000 frames
would dominate the run); stamps advance at 5 Hz throughout.

Usage::

    .venv/bin/python benchmarks/convert.py            # 2000 vs 200 frames, 320x240
    .venv/bin/python benchmarks/convert.py --quick    # 400 vs 40 frames, 160x120
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=2000, help="frames of the big bag")
    parser.add_argument("--size", default="320x240", help="image size WxH")
    parser.add_argument("--render", type=int, default=50, help="distinct rendered frames")
    parser.add_argument("--quick", action="store_true", help="400 vs 40 frames at 160x120")
    parser.add_argument("--keep", type=Path, help="work in this folder and keep it")
    args = parser.parse_args()
    if args.quick:
        args.frames, args.size, args.render = 400, "160x120", 40
    small = max(20, args.frames // 10)
    width, height = (int(v) for v in args.size.split("x"))
    work = args.keep or Path(tempfile.mkdtemp(prefix="rliac-bench-convert-"))
    work.mkdir(parents=True, exist_ok=True)
    try:
        make_bags(work, frames=args.frames, small=small, render=args.render, size=(width, height))
        big, little = work / "big" / "ensta.bag", work / "small" / "ensta.bag"
        rliac = [str(VENV_BIN / "rliac-data"), "convert", "--quiet", "--force"]
        ours = measure([*rliac, str(big), str(work / "big.mcap")])
        ours_small = measure([*rliac, str(little), str(work / "small.mcap")])
        anchor = measure(
            [str(VENV_BIN / "rosbags-convert"), "--src", str(big), "--dst", str(work / "r2"),
             "--dst-storage", "mcap"]
        )  # fmt: skip
        anchor_zstd = measure(
            [str(VENV_BIN / "rosbags-convert"), "--src", str(big), "--dst", str(work / "r2z"),
             "--dst-storage", "mcap", "--compress", "zstd", "--compress-mode", "storage"]
        )  # fmt: skip
        bag_mib = big.stat().st_size / 2**20
    finally:
        if args.keep is None:
            shutil.rmtree(work, ignore_errors=True)
    report(args.frames, small, (width, height), bag_mib, ours, ours_small, anchor, anchor_zstd)


def _verdict(ok: bool) -> str:
    return "met" if ok else "NOT met"


def report(
    n: int,
    small: int,
    size: tuple[int, int],
    bag_mib: float,
    ours: dict[str, Any],
    ours_small: dict[str, Any],
    anchor: dict[str, Any],
    anchor_zstd: dict[str, Any],
) -> None:
    """Print every figure with its ratio to the target."""
    print(f"bag: {n} frames of {size[0]}x{size[1]}, {bag_mib:.0f} MiB")
    rows = (
        ("rliac-data convert", ours),
        ("rosbags-convert (mcap)", anchor),
        ("rosbags-convert (mcap, zstd)", anchor_zstd),
    )
    for label, m in rows:
        print(
            f"{label:30s} {n / m['wall_s']:7.1f} frames/s wall "
            f"{n / m['cpu_s']:7.1f} frames/s CPU  ({m['wall_s']:.1f} s)"
        )
    wall = anchor["wall_s"] / ours["wall_s"]
    cpu = anchor["cpu_s"] / ours["cpu_s"]
    print(
        f"speed ratio vs rosbags-convert, wall: {wall:.2f} (target >= 0.8: {_verdict(wall >= 0.8)})"
    )
    print(f"speed ratio vs rosbags-convert, CPU:  {cpu:.2f}")
    zwall = anchor_zstd["wall_s"] / ours["wall_s"]
    zcpu = anchor_zstd["cpu_s"] / ours["cpu_s"]
    print(f"speed ratio vs rosbags-convert zstd, wall: {zwall:.2f}, CPU: {zcpu:.2f}")
    big_mib, small_mib = ours["maxrss_mib"], ours_small["maxrss_mib"]
    mem = big_mib / small_mib
    print(f"peak RSS: {big_mib:.0f} MiB for {n} frames, {small_mib:.0f} MiB for {small} frames")
    print(f"memory ratio: {mem:.2f} (target <= 1.3: {_verdict(mem <= 1.3)})")


if __name__ == "__main__":
    main()
