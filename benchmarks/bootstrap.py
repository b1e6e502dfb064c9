"""Benchmark of the paired frame bootstrap (issue 25).

Figures:

1. 1000 resamples of 300 frames for one method (pooled AUC, max-F and MAE of
   640x480 8-bit maps, from the per-frame histograms; target <= 2 s, the
   issue's anchor), best of 3, with the ratio to the anchor;
2. the same for a pair of methods (both intervals and the paired
   difference), informative;
3. 16-bit maps: 1000 resamples of ``--frames16`` frames (default 60) of
   640x480 16-bit maps, with the per-frame state's memory, informative
   (per-frame histograms of 65536 bins: 512 KiB a frame).

The histograms are computed once, before the clock starts: the bootstrap
reads no pixel. BLAS is pinned to one thread, so the figures are per core.

Run: ``.venv/bin/python benchmarks/bootstrap.py [--quick]``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _common import best_of, report, single_core  # noqa: E402

single_core()

W, H = 640, 480
ANCHOR_S = 2.0


def metrics_of(n: int, dtype: type, seed: int) -> object:
    """SaliencyMetrics over ``n`` frames of blurred noisy maps against a disc of truth."""
    import cv2

    from rliac_eval.metrics import SaliencyMetrics

    rng = np.random.default_rng(seed)
    top = 255 if dtype == np.uint8 else 65535
    yy, xx = np.mgrid[0:H, 0:W]
    metric = SaliencyMetrics()
    for k in range(n):
        cx, cy, r = rng.uniform(100, 540), rng.uniform(100, 380), rng.uniform(30, 90)
        target = (xx - cx) ** 2 + (yy - cy) ** 2 < r * r
        smap = cv2.GaussianBlur(rng.normal(0.35, 0.2, (H, W)).astype(np.float32), (5, 5), 0)
        smap = np.clip(smap + 0.15 * target, 0, 1)
        metric.update((smap * top).astype(dtype), target, frame=f"seq/frame_{k:04d}")
    return metric


def main() -> None:
    from rliac_eval.stats import frame_bootstrap, saliency_sample

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer 16-bit frames")
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--resamples", type=int, default=1000)
    parser.add_argument("--frames16", type=int, default=None)
    args = parser.parse_args()
    n, b = args.frames, args.resamples
    frames16 = args.frames16 or (20 if args.quick else 60)
    one = metrics_of(n, np.uint8, 0)
    two = metrics_of(n, np.uint8, 1)
    print(f"paired frame bootstrap: {b} resamples of {n} frames of {W}x{H} 8-bit maps, 1 thread")

    def single() -> None:
        frame_bootstrap({"a": saliency_sample(one)}, resamples=b)  # type: ignore[arg-type]

    def pair() -> None:
        frame_bootstrap(
            {"a": saliency_sample(one), "b": saliency_sample(two)},  # type: ignore[arg-type]
            resamples=b,
        )

    t1 = best_of(3, single)
    ok = report(
        f"bootstrap, 1 method ({b} x {n} frames)", t1, "s", ANCHOR_S, higher_is_better=False
    )
    boot = frame_bootstrap({"a": saliency_sample(one)}, resamples=b)  # type: ignore[arg-type]
    iv = boot.intervals["a"]["auc"]
    print(f"  pooled AUC {iv.estimate:.4f}, 95% interval [{iv.low:.4f}, {iv.high:.4f}]")
    t2 = best_of(3, pair)
    print(f"bootstrap, 2 methods + their difference:   {t2:7.3f} s (informative)")
    m16 = metrics_of(frames16, np.uint16, 2)
    state = m16.frames_state  # type: ignore[attr-defined]
    mib = sum(c.nbytes for c in state.counts) / 2**20
    t16 = best_of(1, lambda: frame_bootstrap({"a": saliency_sample(m16)}, resamples=b))  # type: ignore[arg-type]
    codes = state.compact()[1].size
    print(
        f"16-bit maps, {b} resamples of {frames16} frames: {t16:7.3f} s "
        f"({codes} codes in use; per-frame state {mib:.0f} MiB, {mib / frames16:.2f} MiB a frame)"
    )
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
