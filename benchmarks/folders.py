"""Folder formats: Washington v1 conversion, RGB-D odometry and PNG export speed.

Figures (frames per CPU second of this process, one core, BLAS pools pinned):

- ``convert washington-v1``: the v1 converter (PNG decode, boxes, MCAP
  write) against the anchor "cv2 decodes the same RGB + depth PNGs", the
  floor any folder converter stands on; target ratio >= 0.3 (the MCAP write
  with zstd costs about as much again as decoding, docs/benchmarks.md io).
- ``--estimate-poses``: odometry + grid per frame at 640x480; target at
  least 5 frames/s, the robot's recording rate, so that estimating poses is
  never slower than the recording itself.
- ``export png``: frames/s of ``rliac-data export --format png``; target
  >= 20 frames/s.

    python benchmarks/folders.py [--frames 40] [--quick]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import report, single_core

single_core()

import cv2  # noqa: E402

from rliac_data.converters import ConvertOptions, export, write_native  # noqa: E402
from rliac_data.converters.run import run_conversion  # noqa: E402
from rliac_data.synth import generate  # noqa: E402


def cpu(func: object) -> float:
    """CPU seconds of this process spent in ``func()``."""
    t0 = time.process_time()
    func()  # type: ignore[operator]
    return time.process_time() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=40, help="frames of the generated room")
    parser.add_argument("--quick", action="store_true", help="12 frames at 320x240")
    args = parser.parse_args()
    frames, size = (12, (320, 240)) if args.quick else (args.frames, (640, 480))
    building = generate("room", frames=frames, seed=0, size=size)
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        source = write_native("washington-v1", building, tmp / "v1", quiet=True).path
        pairs = sorted(source.rglob("*_depth.png"))
        n = len(pairs)
        print(f"{n} frames of {size[0]}x{size[1]} (room), CPU time of this process")

        def decode() -> None:
            for depth in pairs:
                cv2.imread(str(depth.with_name(depth.name.replace("_depth", ""))))
                cv2.imread(str(depth), cv2.IMREAD_UNCHANGED)

        anchor = n / cpu(decode)
        plain = n / cpu(
            lambda: run_conversion(source, tmp / "a.mcap", options=ConvertOptions(quiet=True))
        )
        options = ConvertOptions(quiet=True, estimate_poses=True)
        odometry = n / cpu(lambda: run_conversion(source, tmp / "b.mcap", options=options))
        exported = n / cpu(lambda: export(tmp / "a.mcap", tmp / "png", format="png", quiet=True))

    print(f"{'cv2 decode rgb + depth PNG (anchor)':<44} {anchor:10.3f} frames/s")
    ok = report(
        "convert washington-v1 / anchor", plain / anchor, "ratio", 0.3, higher_is_better=True
    )
    print(f"{'convert washington-v1':<44} {plain:10.3f} frames/s")
    ok &= report("convert --estimate-poses", odometry, "frames/s", 5.0, higher_is_better=True)
    ok &= report("export --format png", exported, "frames/s", 20.0, higher_is_better=True)
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
