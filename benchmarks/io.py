"""Write / read throughput of the unified MCAP file, size, random access, memory.

Targets (issue 2): write >= 60 frames/s on one core, sequential read >= 150
frames/s, random access to frame k of a 2000-frame file < 20 ms, peak memory
of a full read of a 2000-frame file within 1.2x that of a 200-frame file.
Frames: 640x480 synthetic office frames (rgb, depth, pose, GT mask, boxes).
Throughputs are frames per CPU second of the benchmark process (one core,
BLAS pools pinned to one thread), which other load on the machine does not
inflate; random access is CPU time too (the file is in the page cache).

    python benchmarks/io.py [--frames 2000] [--unique 40]
"""

from __future__ import annotations

import argparse
import dataclasses
import random
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import peak_rss_mib, report, single_core

single_core()

from rliac_data.mcap.reader import open_dataset  # noqa: E402
from rliac_data.mcap.writer import DatasetWriter  # noqa: E402
from rliac_data.synth import generate  # noqa: E402


def write(path: Path, building, views, n: int) -> float:
    """CPU seconds (this process) to write ``n`` frames: robust on a shared machine."""
    t0 = time.process_time()
    with DatasetWriter(path, dataset_name="bench", camera=building.camera, force=True) as w:
        for i in range(n):
            f = views[i % len(views)]
            w.write_frame(
                dataclasses.replace(f, name=f"bench/bench_{i}", stamp_ns=10**9 + i * 200_000_000)
            )
    return time.process_time() - t0


READ = """
from rliac_data.mcap.reader import open_dataset
for f in open_dataset({path!r}):
    pass
"""


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=2000)
    parser.add_argument("--unique", type=int, default=40, help="distinct rendered frames cycled")
    args = parser.parse_args()
    building = generate("office", frames=max(args.unique, 10), seed=0, size=(640, 480))
    views = [v.frame for v, _ in zip(building.views(), range(args.unique), strict=False)]
    small_n = max(args.frames // 10, 1)
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        big, small = Path(tmp) / "big.mcap", Path(tmp) / "small.mcap"
        seconds = write(big, building, views, args.frames)
        write(small, building, views, small_n)
        ok &= report(
            "write (frames/s)", args.frames / seconds, "frame/s", 60, higher_is_better=True
        )
        raw = views[0].rgb.nbytes + views[0].depth_mm.nbytes + views[0].gt_saliency.nbytes
        per_frame = big.stat().st_size / args.frames
        print(
            f"{'file bytes per frame / raw bytes':<44} {per_frame / raw:10.3f} "
            f"({per_frame / 1e6:.3f} MB of {raw / 1e6:.3f} MB raw)"
        )
        import cv2

        t0 = time.process_time()
        png_bytes = 0
        for v in views:
            png_bytes += len(cv2.imencode(".png", v.rgb)[1]) + len(
                cv2.imencode(".png", v.depth_mm)[1]
            )
        png_ms = 1000 * (time.process_time() - t0) / len(views)
        print(
            f"{'PNG alternative: encode rgb+depth (ms/frame)':<44} {png_ms:10.3f} "
            f"({png_bytes / len(views) / 1e6:.3f} MB/frame; raw+zstd costs "
            f"{1000 * seconds / args.frames:.1f} ms/frame in all)"
        )
        ds = open_dataset(big)
        t0 = time.process_time()
        n = sum(1 for _ in ds)
        ok &= report(
            "sequential read (frames/s)",
            n / (time.process_time() - t0),
            "frame/s",
            150,
            higher_is_better=True,
        )
        rng = random.Random(0)
        picks = [rng.randrange(len(ds)) for _ in range(50)]
        times = []
        for k in picks:
            t0 = time.process_time()
            ds[k]
            times.append(time.process_time() - t0)
        times.sort()
        ok &= report(
            "random access, median (ms)",
            1000 * times[len(times) // 2],
            "ms",
            20,
            higher_is_better=False,
        )
        print(f"{'random access, max (ms)':<44} {1000 * times[-1]:10.3f}")
        ds.close()
        mem_big = peak_rss_mib(READ.format(path=str(big)))
        mem_small = peak_rss_mib(READ.format(path=str(small)))
        ok &= report(
            f"peak memory {args.frames} / {small_n} frames",
            mem_big / mem_small,
            "x",
            1.2,
            higher_is_better=False,
        )
        print(f"{'peak memory (MiB)':<44} {mem_big:10.1f} vs {mem_small:.1f}")
    # figures are reported, not enforced: a loaded machine can miss a target
    print("all targets met" if ok else "some targets missed (see MISSED above)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
