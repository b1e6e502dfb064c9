"""Synthetic generation speed: 640x480 frames per second on one core, per look.

Targets: the plain look at least 20 frames/s (issue 3), the lab look at
least 10 frames/s (issue 18), the ratio lab / plain printed. One core:
Embree runs with ``nthreads=1`` (the renderer's ``threads`` argument) and
the BLAS / OpenMP pools are pinned to one thread through environment
variables set before numpy is imported; with ``--pin`` (Linux) the process
is also bound to one CPU. Rates are given per CPU second of this process
(what an idle core gives; a shared machine does not inflate it) and per
wall-clock second.

``--figure PATH`` also writes a figure of sample frames of the lab look
(RGB, depth, ground truth; one row per building) as a PNG.

Run: ``.venv/bin/python benchmarks/synth.py`` (100 office frames per look) or
``--quick`` (25 frames); ``--style lab`` times one look only.

``--colours`` instead prints the colour statistic of issue 22 on every
building: the share of a frame's pixels that fall in its 50 most frequent
colours (64 levels a channel), median over frames spread along the
building's default recording (``--frames`` a building, 12 with ``--quick``).
Real indoor RGB-D frames give 0.06-0.55 (median 0.35); target <= 0.50 on
every building.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

TARGET_FPS = {"plain": 20.0, "lab": 10.0}
#: The colour statistic: share of pixels in the TOP_COLOURS most frequent colours of LEVELS a channel.
TOP_COLOURS, LEVELS, COLOUR_TARGET = 50, 64, 0.50


def top_colour_share(rgb: object, top: int = TOP_COLOURS, levels: int = LEVELS) -> float:
    """Share of the pixels of an HxWx3 uint8 image in its ``top`` most frequent colours."""
    import numpy as np

    q = np.asarray(rgb, dtype=np.uint8).reshape(-1, 3) // (256 // levels)
    codes = (q[:, 0].astype(np.int64) * levels + q[:, 1]) * levels + q[:, 2]
    counts = np.sort(np.bincount(codes))[::-1]
    return float(counts[:top].sum() / max(len(codes), 1))


def colour_statistics(frames: int, size: tuple[int, int], style: str) -> None:
    """Print the per-building median (and range) of :func:`top_colour_share`."""
    import numpy as np

    from rliac_data.synth import BUILDINGS, generate

    print(
        f"share of pixels in the {TOP_COLOURS} most frequent colours ({LEVELS} levels a channel), "
        f"{frames} frames a building at {size[0]}x{size[1]}, {style} look (real frames 0.06-0.55, "
        f"median 0.35; target <= {COLOUR_TARGET})"
    )
    worst = 0.0
    for building in BUILDINGS:
        b = generate(building, frames=None, seed=0, size=size, threads=1, style=style)
        names = [(s, i) for s in b.sequences for i in range(len(s))]
        pick = np.linspace(0, len(names) - 1, frames).round().astype(int)
        shares = [top_colour_share(names[k][0].view(names[k][1]).frame.rgb) for k in pick]
        med = float(np.median(shares))
        worst = max(worst, med)
        print(
            f"  {building:15s} median {med:.3f}  (min {min(shares):.3f}, max {max(shares):.3f})"
            f"  ratio to target {med / COLOUR_TARGET:.2f}"
        )
    verdict = "met" if worst <= COLOUR_TARGET else "missed"
    print(f"worst building median {worst:.3f}: target {verdict}")


def time_style(building: str, style: str, frames: int, size: tuple[int, int]) -> dict[str, float]:
    """Render ``frames`` frames spread over the default recording; rates and timings."""
    from rliac_data.synth import generate

    t0 = time.perf_counter()
    # The frames sit along the whole default trajectory: every area is in the sample.
    b = generate(building, frames=None, seed=0, size=size, threads=1, style=style)
    build_s = time.perf_counter() - t0
    seq = b.sequences[0]
    step = max(1, len(seq) // frames)
    indices = list(range(0, len(seq), step))[:frames]
    seq.view(indices[0])  # builds the BVH, the textures and the renderer once
    setup_s = time.perf_counter() - t0
    times, cpu = [], []
    for i in indices:
        t, c = time.perf_counter(), time.process_time()
        seq.view(i)
        times.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    trace_cpu = []
    for i in indices:
        c = time.process_time()
        b.renderer.trace(seq.poses[i])
        trace_cpu.append(time.process_time() - c)
    times.sort()
    return {
        "build_s": build_s,
        "setup_s": setup_s,
        "fps": len(times) / sum(times),
        "cpu_fps": len(cpu) / sum(cpu),
        "median_ms": 1e3 * times[len(times) // 2],
        "trace_share": sum(trace_cpu) / sum(cpu),
        "frames": float(len(times)),
        "of": float(len(seq)),
    }


def figure(path: Path, size: tuple[int, int]) -> None:
    """Sample frames of the lab look: RGB, depth (0-4.5 m), ground truth; a row per building."""
    import cv2
    import numpy as np

    from rliac_data.synth import generate

    picks = (("office", 0, 0.30), ("office", 0, 0.62), ("room", 0, 0.4), ("short-corridor", 2, 0.5))
    rows = []
    for name, seq_index, at in picks:
        b = generate(name, frames=None, seed=0, size=size, style="lab")
        seq = b.sequences[seq_index]
        v = seq.view(int(at * (len(seq) - 1)))
        depth = np.clip(v.frame.depth_mm / 4500.0 * 255.0, 0, 255).astype(np.uint8)
        depth = cv2.applyColorMap(depth, cv2.COLORMAP_VIRIDIS)
        depth[v.frame.depth_mm == 0] = 0
        gt = cv2.cvtColor(v.frame.gt_saliency, cv2.COLOR_GRAY2BGR)
        rows.append(np.hstack([v.frame.rgb[:, :, ::-1], depth, gt]))
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), np.vstack(rows))
    print(f"figure: {path} (RGB, depth 0-4.5 m with no reading black, ground truth)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--quick", action="store_true", help="25 frames")
    parser.add_argument("--building", default="office")
    parser.add_argument("--style", choices=("plain", "lab", "both"), default="both")
    parser.add_argument("--size", default="640x480")
    parser.add_argument("--pin", action="store_true", help="bind the process to one CPU")
    parser.add_argument("--figure", type=Path, default=None, help="write sample frames (PNG)")
    parser.add_argument("--figure-size", default="320x240")
    parser.add_argument(
        "--colours", action="store_true", help="the colour statistic of every building instead"
    )
    args = parser.parse_args()
    frames = 25 if args.quick else args.frames
    w, h = (int(v) for v in args.size.split("x"))
    if args.colours:
        style = "lab" if args.style == "both" else args.style
        colour_statistics(12 if args.quick else min(frames, 40), (w, h), style)
        return
    if args.pin and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

    from rliac_data.synth.render import keep_freed_memory

    tuned = keep_freed_memory()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"building {args.building}, {w}x{h}, {frames} frames spread over the default recording")
    print(f"machine load average {load:.1f} on {os.cpu_count()} CPUs; glibc malloc tuned: {tuned}")
    styles = ("plain", "lab") if args.style == "both" else (args.style,)
    results = {}
    for style in styles:
        r = time_style(args.building, style, frames, (w, h))
        results[style] = r
        target = TARGET_FPS[style]
        print(
            f"[{style}] build {r['build_s']:.2f} s; first frame + BVH + textures {r['setup_s']:.2f} s; "
            f"median frame {r['median_ms']:.1f} ms wall; trace {100 * r['trace_share']:.0f} % of CPU"
        )
        print(
            f"[{style}] {r['cpu_fps']:.1f} frames per CPU second (target >= {target:.0f}: "
            f"ratio {r['cpu_fps'] / target:.2f}); {r['fps']:.1f} frames/s wall clock "
            f"(ratio {r['fps'] / target:.2f})"
        )
    if len(results) == 2:
        ratio = results["lab"]["cpu_fps"] / results["plain"]["cpu_fps"]
        print(f"lab / plain speed ratio: {ratio:.2f} (CPU), "
              f"{results['lab']['fps'] / results['plain']['fps']:.2f} (wall)")  # fmt: skip
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"machine load average at the end {load:.1f}")
    if args.figure is not None:
        fw, fh = (int(v) for v in args.figure_size.split("x"))
        figure(args.figure, (fw, fh))


if __name__ == "__main__":
    main()
