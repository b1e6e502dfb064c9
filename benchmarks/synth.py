"""Synthetic generation speed: 640x480 frames per second on one core.

Target (issue 3): at least 20 frames/s, so a 4000-frame office takes under
4 minutes. One core: Embree runs with ``nthreads=1`` (the renderer's
``threads`` argument) and the BLAS / OpenMP pools are pinned to one thread
through environment variables set before numpy is imported; with
``--pin`` (Linux) the process is also bound to one CPU.

Run: ``.venv/bin/python benchmarks/synth.py`` (100 office frames) or
``--quick`` (25 frames).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import time  # noqa: E402

TARGET_FPS = 20.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--quick", action="store_true", help="25 frames")
    parser.add_argument("--building", default="office")
    parser.add_argument("--size", default="640x480")
    parser.add_argument("--pin", action="store_true", help="bind the process to one CPU")
    args = parser.parse_args()
    frames = 25 if args.quick else args.frames
    w, h = (int(v) for v in args.size.split("x"))
    if args.pin and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

    from rliac_data.synth import generate
    from rliac_data.synth.render import keep_freed_memory

    tuned = keep_freed_memory()

    t0 = time.perf_counter()
    # The frames sit along the whole default trajectory: every area is in the sample.
    b = generate(args.building, frames=None, seed=0, size=(w, h), threads=1)
    build_s = time.perf_counter() - t0
    seq = b.sequences[0]
    step = max(1, len(seq) // frames)
    indices = list(range(0, len(seq), step))[:frames]
    seq.view(indices[0])  # builds the BVH and the renderer once
    setup_s = time.perf_counter() - t0
    times, cpu = [], []
    for i in indices:
        t, c = time.perf_counter(), time.process_time()
        seq.view(i)
        times.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    fps = len(times) / sum(times)
    cpu_fps = len(cpu) / sum(cpu)
    times.sort()
    median_ms = 1e3 * times[len(times) // 2]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"building {args.building}, {w}x{h}, {len(times)} frames spread over {len(seq)}")
    print(f"machine load average {load:.1f} on {os.cpu_count()} CPUs; glibc malloc tuned: {tuned}")
    print(
        f"build (scene, trajectories, regions): {build_s:.2f} s; first frame + BVH: {setup_s:.2f} s"
    )
    print(f"median frame: {median_ms:.1f} ms wall; fastest {1e3 * times[0]:.1f} ms")
    print(
        f"generation: {fps:.1f} frames/s wall clock on one core "
        f"(target >= {TARGET_FPS:.0f} frames/s: ratio {fps / TARGET_FPS:.2f})"
    )
    print(
        f"generation: {cpu_fps:.1f} frames per CPU second "
        f"(target >= {TARGET_FPS:.0f}: ratio {cpu_fps / TARGET_FPS:.2f}; what an idle core gives)"
    )
    cast_cpu, trace_cpu = [], []
    for i in indices:
        c = time.process_time()
        b.renderer.cast(seq.poses[i])
        cast_cpu.append(time.process_time() - c)
        c = time.process_time()
        b.renderer.trace(seq.poses[i])
        trace_cpu.append(time.process_time() - c)
    print(
        f"one ray per pixel (open3d / Embree, 1 thread): {len(cast_cpu) / sum(cast_cpu):.1f} "
        f"per CPU second; the sparse trace the renderer uses: "
        f"{len(trace_cpu) / sum(trace_cpu):.1f} per CPU second "
        f"({100 * sum(trace_cpu) / sum(cpu):.0f} % of a frame's CPU time)"
    )
    per_4000 = 4000 / fps + build_s
    print(f"4000-frame office at the wall-clock rate: {per_4000 / 60:.1f} min (target < 4 min)")


if __name__ == "__main__":
    main()
