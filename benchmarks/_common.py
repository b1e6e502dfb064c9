"""Helpers shared by the benchmark scripts: timing, peak memory, reporting."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any


def single_core() -> None:
    """Pin BLAS/OpenMP pools to one thread so figures are per core."""
    for var in (
        "OMP_NUM_THREADS",
        "OPENBLAS_NUM_THREADS",
        "MKL_NUM_THREADS",
        "NUMEXPR_NUM_THREADS",
    ):
        os.environ.setdefault(var, "1")


def best_of(repeats: int, func: Callable[[], Any]) -> float:
    """Smallest wall time (s) of ``repeats`` calls: the least noisy estimate."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - t0)
    return best


def peak_rss_mib(code: str) -> float:
    """Peak resident memory (MiB) of a fresh Python process running ``code``."""
    # VmHWM of the new address space: ru_maxrss would carry the parent's peak across exec
    script = (
        code
        + "\nimport json, re\n"
        + "hwm = re.search(r'VmHWM:\\s+(\\d+) kB', open('/proc/self/status').read()).group(1)\n"
        + "print(json.dumps(int(hwm) / 1024))\n"
    )
    out = subprocess.run([sys.executable, "-c", script], check=True, capture_output=True, text=True)
    return float(json.loads(out.stdout.strip().splitlines()[-1]))


def report(name: str, value: float, unit: str, target: float, *, higher_is_better: bool) -> bool:
    """Print one figure with its target and ratio; return whether it meets the target."""
    ratio = value / target if higher_is_better else target / value if value else float("inf")
    ok = value >= target if higher_is_better else value <= target
    sign = ">=" if higher_is_better else "<="
    print(
        f"{name:<44} {value:10.3f} {unit:<8} target {sign} {target:g} {unit:<8} "
        f"ratio {ratio:6.2f}  {'ok' if ok else 'MISSED'}"
    )
    return ok
