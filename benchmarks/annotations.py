"""Annotation tools: bootstrap time and quality, page ready time, click redraw time.

Targets (issue 13), on synthetic buildings at the Kinect's 640x480:

- bootstrap of one frame (SEEDS at two scales + depth segmentation + GrabCut
  in each box) <= 0.5 s, CPU time of this process on one core;
- the annotator's page ready in the browser <= 2 s (wall time from the
  navigation to the first frame drawn, chromium headless);
- a superpixel click redrawn <= 100 ms (wall time in the page from the
  pointer event to the next animation frame);
- salient IoU of each bootstrap mode against the generator's truth on the
  room and the office, printed as a table: once with the dataset's boxes
  (as Washington v1 gives them), once without (a recording that came alone).

Run: ``.venv/bin/python benchmarks/annotations.py [--quick]``. CPU times are
the honest figure on a shared machine; the browser figures are wall times
and grow when the machine is loaded.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import statistics
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import report

BOOTSTRAP_TARGET_S = 0.5
READY_TARGET_S = 2.0
REDRAW_TARGET_MS = 100.0
MODES = ("seg", "grabcut", "seg+grabcut")
CHROMIUM = "/usr/bin/chromium"
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def synth(folder: Path, building: str, frames: int) -> Path:
    """A 640x480 building written by ``rliac-data synth``."""
    from rliac_data.cli import main

    out = folder / f"{building}.mcap"
    main(
        ["synth", str(out), "--building", building, "--frames", str(frames), "-q"],
        standalone_mode=False,
    )
    return out


def _iou(mask: np.ndarray, truth: np.ndarray) -> float:
    scored = truth != 128
    a, b = (mask == 255) & scored, (truth == 255) & scored
    union = int((a | b).sum())
    return 1.0 if union == 0 else float((a & b).sum() / union)


def quality_and_time(path: Path, every: int) -> tuple[dict[str, float], list[float], list[float]]:
    """IoU per mode (with and without the dataset's boxes) and CPU times (s) of full bootstraps."""
    from rliac_data import open_dataset
    from rliac_data.annotations.bootstrap import Bootstrapper, superpixel_scales

    scores: dict[str, list[float]] = {}
    with_boxes: list[float] = []
    alone: list[float] = []
    with open_dataset(path) as ds:
        frames = list(ds.iter_frames(fields=(*Bootstrapper.FIELDS, "gt_saliency")))
        for mode in MODES:
            for boxes in (True, False):
                if mode == "grabcut" and not boxes:
                    continue  # no box, no GrabCut: an empty mask, IoU 0 by construction
                boot = Bootstrapper(ds, mode)  # one tracker per run, frames in order
                key = f"{mode} ({'dataset boxes' if boxes else 'no boxes'})"
                for k, frame in enumerate(frames):
                    f = frame if boxes else replace(frame, gt_boxes=None)
                    start = time.process_time()
                    result = boot(f)
                    if mode == "seg+grabcut":
                        superpixel_scales(f.need("rgb"))
                        (with_boxes if boxes else alone).append(time.process_time() - start)
                    if k % every == 0:
                        scores.setdefault(key, []).append(_iou(result.mask, f.gt_saliency))
    return {k: float(np.mean(v)) for k, v in scores.items()}, with_boxes, alone


def browser_figures(path: Path, clicks: int) -> tuple[float, float]:
    """(best page ready time (s) of 3, median click redraw time (ms))."""
    from playwright.sync_api import sync_playwright

    from rliac_data import open_dataset
    from rliac_data.annotations.bootstrap import bootstrap_file
    from rliac_data.annotations.file import AnnotationFile
    from rliac_data.annotations.server import AnnotationServer

    with tempfile.TemporaryDirectory() as tmp, open_dataset(path) as ds:
        ann = AnnotationFile.new(ds, ds.names[:3])
        ann.save(Path(tmp) / "ANN.json")
        bootstrap_file(ann, ds, "seg+grabcut")
        with AnnotationServer(ann, ds) as server, sync_playwright() as p:
            server.start()
            browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
            ready = []
            for _ in range(3):
                page = browser.new_page(viewport={"width": 1400, "height": 900})
                start = time.perf_counter()
                page.goto(server.url)
                page.wait_for_selector("body[data-state=ready]", state="attached")
                ready.append(time.perf_counter() - start)
                page.close()
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            page.goto(server.url)
            page.wait_for_selector("body[data-state=ready]", state="attached")
            page.keyboard.press("v")  # the fine scale: more, smaller superpixels
            rng = np.random.default_rng(0)
            times = [
                page.evaluate(CLICK_JS, [float(x), float(y)])
                for x, y in zip(
                    rng.uniform(0.05, 0.95, clicks), rng.uniform(0.05, 0.95, clicks), strict=True
                )
            ]
            browser.close()
    return min(ready), statistics.median(times)


#: One superpixel click dispatched in the page, timed to the next frame drawn (ms).
CLICK_JS = """async ([fx, fy]) => {
  const c = document.getElementById("boxes"), r = c.getBoundingClientRect();
  const at = {clientX: r.left + fx * r.width, clientY: r.top + fy * r.height, button: 0,
              pointerId: 1, bubbles: true};
  const t0 = performance.now();
  c.dispatchEvent(new PointerEvent("pointerdown", at));
  c.dispatchEvent(new PointerEvent("pointerup", at));
  await new Promise((done) => requestAnimationFrame(() => done()));
  return performance.now() - t0;
}"""


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer frames and clicks")
    args = parser.parse_args()
    frames = {"room": 20, "office": 30} if args.quick else {"room": 60, "office": 90}
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        paths = {b: synth(Path(tmp), b, n) for b, n in frames.items()}
        table: dict[str, dict[str, float]] = {}
        times_boxes: list[float] = []
        times_alone: list[float] = []
        for building, path in paths.items():
            scores, with_boxes, alone = quality_and_time(path, every=2 if args.quick else 3)
            table[building] = scores
            times_boxes += with_boxes
            times_alone += alone
        print("salient IoU against the generator's truth (640x480; mean over frames)")
        print(f"{'mode':<32} {'room':>8} {'office':>8}")
        for key in table["room"]:
            print(f"{key:<32} {table['room'][key]:8.3f} {table['office'][key]:8.3f}")
        print()
        ok &= report(
            "bootstrap, dataset boxes (median)",
            statistics.median(times_boxes),
            "s cpu",
            BOOTSTRAP_TARGET_S,
            higher_is_better=False,
        )
        ok &= report(
            "bootstrap, dataset boxes (p90)",
            float(np.percentile(times_boxes, 90)),
            "s cpu",
            BOOTSTRAP_TARGET_S,
            higher_is_better=False,
        )
        ok &= report(
            "bootstrap, no boxes (median)",
            statistics.median(times_alone),
            "s cpu",
            BOOTSTRAP_TARGET_S,
            higher_is_better=False,
        )
        if Path(CHROMIUM).exists():
            ready_s, redraw_ms = browser_figures(paths["office"], 10 if args.quick else 30)
            ok &= report(
                "page ready (best of 3)", ready_s, "s wall", READY_TARGET_S, higher_is_better=False
            )
            ok &= report(
                "superpixel click redrawn (median)",
                redraw_ms,
                "ms wall",
                REDRAW_TARGET_MS,
                higher_is_better=False,
            )
        else:
            print(f"{CHROMIUM} missing: page figures not measured (scripts/setup.sh installs it)")
    print("all targets met" if ok else "some targets missed (see above)")
    return 0  # targets are reported, not enforced (as every benchmark here)


if __name__ == "__main__":
    sys.exit(main())
