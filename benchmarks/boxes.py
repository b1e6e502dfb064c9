"""Box-proposal benchmark: the paper's orderings, the edge sources, and speed.

Figures (issue 12):

- orderings on the synthetic office building (400 frames, 640x480, seed 0,
  as ``make demo``), eval split, with ISL maps learnt as the demo learns them
  (``rliac-eval isl``): EB+ISL above EB, EB+BMS no better than EB by more
  than noise, EB+ISL+SB highest at every N; each printed with its figures,
  for the paper's rule with 100 candidates, then with 1000 candidates and
  with the reference code's rule. "Noise" is a 95 % bootstrap interval over
  frames of the difference of the areas under the curves;
- detection rate at 100 and 1000 boxes of every edge source (gradient, rgbd,
  canny; sed with ``--sed-model``) on the room (40 frames, 640x480, every
  frame) and the office (eval split);
- speed on one core: edges + EdgeBoxes (100 boxes) of a 640x480 frame
  (target <= 200 ms CPU, printed beside the 0.25 s Zitnick and Dollar report
  with structured edges), the SCscore with integral images and scoring 100
  boxes against the ground truth (target <= 2 ms a frame).

Times are the CPU time of this process with OpenCV and BLAS on one thread,
so that other load on a shared machine does not inflate them; wall times are
printed beside, with the load average.

Run: ``.venv/bin/python benchmarks/boxes.py [--work DIR] [--demo DIR] [--sed-model FILE]``
(``--demo demo`` reuses the office, its segmentation and ISL maps of ``make demo``).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import report, single_core

single_core()

import numpy as np  # noqa: E402

EB_TARGET_S = 0.200
ZITNICK_DOLLAR_S = 0.25
SCORE_TARGET_S = 0.002
SETS = ("eb", "eb+isl", "eb+bms", "segboxes", "eb+isl+sb")
CHECK_N = (1, 5, 10, 25, 50, 100)


def cli(*args: str) -> None:
    """Run an ``rliac-data`` / ``rliac-eval`` command in a fresh interpreter."""
    prog, rest = args[0], args[1:]
    module = "rliac_data.cli" if prog == "rliac-data" else "rliac_eval.cli"
    code = f"from {module} import main; main()"
    subprocess.run([sys.executable, "-c", code, *rest, "--quiet"], check=True)


def office_data(work: Path, demo: Path | None) -> tuple[list[Path], Path]:
    """(dataset files, ISL map folder) of the office: the demo's, or made like the demo's."""
    if demo is not None:
        # make demo's truth comes as a ground-truth layer beside the converted bag
        truth = [demo / "office.gt.mcap"] if (demo / "office.gt.mcap").exists() else []
        files = [demo / "office.mcap", *truth, demo / "office.seg.mcap"]
        maps = demo / "maps" / "isl"
        missing = [p for p in [*files, maps] if not p.exists()]
        if missing:
            sys.exit(f"--demo {demo}: missing {', '.join(map(str, missing))}; run make demo first")
        return files, maps
    work.mkdir(parents=True, exist_ok=True)
    base, seg, maps = work / "office.mcap", work / "office.seg.mcap", work / "maps" / "isl"
    if not base.exists():
        cli("rliac-data", "synth", str(base), "--building", "office", "--frames", "400",
            "--size", "640x480", "--seed", "0")  # fmt: skip
    if not seg.exists():
        cli("rliac-data", "segment", str(base), "-o", str(seg))
    if not maps.exists():
        cli("rliac-eval", "isl", str(base), str(seg), "--out", str(maps), "--seed", "0")
    return [base, seg], maps


def room_data(work: Path) -> Path:
    """A 40-frame room at 640x480."""
    work.mkdir(parents=True, exist_ok=True)
    room = work / "room.mcap"
    if not room.exists():
        cli("rliac-data", "synth", str(room), "--building", "room", "--frames", "40",
            "--size", "640x480", "--seed", "0")  # fmt: skip
    return room


def frame_curves(run: object, max_n: int = 100) -> dict[str, np.ndarray]:
    """Per set: frames x N detected counts, and the frames' box counts (for the bootstrap)."""
    from rliac_data.mcap.reader import open_dataset
    from rliac_eval.metrics import ProposalMetrics

    out: dict[str, np.ndarray] = {}
    with open_dataset(list(run.dataset_paths)) as ds:  # type: ignore[attr-defined]
        size = ds.camera.size
        truth = {
            f.name: np.array([b.as_xyxy() for b in f.gt_boxes or ()]).reshape(-1, 4)
            for f in ds.iter_frames(("gt_boxes",), names=list(run.kept))  # type: ignore[attr-defined]
        }
    names = sorted(truth)
    out["_boxes"] = np.array([len(truth[n]) for n in names])
    for ev in run.evaluations:  # type: ignore[attr-defined]
        rows = []
        for name in names:
            metric = ProposalMetrics(max_proposals=max_n)
            metric.update(run.kept[name][ev.proposal_set.name].boxes, truth[name], size=size)  # type: ignore[attr-defined]
            rows.append(metric.detected)
        out[ev.proposal_set.name] = np.array(rows)
    return out


def bootstrap_auc_difference(
    curves: dict[str, np.ndarray], a: str, b: str, reps: int = 2000, seed: int = 0
) -> tuple[float, float, float]:
    """AUC(a) - AUC(b), pooled, with its 95 % bootstrap interval over frames."""
    rng = np.random.default_rng(seed)
    boxes = curves["_boxes"]

    def diff(idx: np.ndarray) -> float:
        total = boxes[idx].sum()
        return float((curves[a][idx].sum(0) - curves[b][idx].sum(0)).mean() / total)

    every = np.arange(len(boxes))
    draws = [diff(rng.integers(0, len(boxes), len(boxes))) for _ in range(reps)]
    lo, hi = np.percentile(draws, [2.5, 97.5])
    return diff(every), float(lo), float(hi)


def orderings(files: list[Path], maps: Path, cache: Path, title: str, **options: object) -> bool:
    """Score the five sets, print their figures and whether the paper's orderings hold."""
    from rliac_eval.boxes import evaluate_boxes
    from rliac_eval.maps import MapSource

    t0 = time.perf_counter()
    run = evaluate_boxes(
        files,
        list(SETS),
        [MapSource("isl", "folder", maps)],
        cache_dir=cache,
        **options,  # type: ignore[arg-type]
    )
    evs = {e.proposal_set.name: e for e in run.evaluations}
    n_boxes = evs["eb"].scores.ground_truth
    print(f"\n-- {title}: {len(run.names)} eval frames, {n_boxes} ground-truth boxes "
          f"({time.perf_counter() - t0:.1f} s wall)")  # fmt: skip
    print("set          " + "".join(f"DR@{n:<5}" for n in CHECK_N) + "AUC    proposals")
    for name in SETS:
        s = evs[name].scores
        cells = "".join(f"{s.at(n):<8.3f}" for n in CHECK_N)
        print(
            f"{name:<13}{cells}{float(s.detection_rate[:100].mean()):<7.3f}{s.mean_proposals:.1f}"
        )
    rate = {k: e.scores.detection_rate[:100] for k, e in evs.items()}
    auc = {k: float(v.mean()) for k, v in rate.items()}
    above = int((rate["eb+isl"] > rate["eb"]).sum())
    below = int((rate["eb+isl"] < rate["eb"]).sum())
    ok1 = auc["eb+isl"] > auc["eb"] and below == 0
    print(f"EB+ISL above EB: {'holds' if ok1 else 'DOES NOT HOLD'} (AUC {auc['eb+isl']:.3f} vs "
          f"{auc['eb']:.3f}, ratio {auc['eb+isl'] / auc['eb']:.2f}; above at {above} of 100 N, "
          f"below at {below})")  # fmt: skip
    curves = frame_curves(run)
    d, lo, hi = bootstrap_auc_difference(curves, "eb+bms", "eb")
    ok2 = lo <= 0.0 or d <= 0.0
    print(f"EB+BMS no better than EB by more than noise: {'holds' if ok2 else 'DOES NOT HOLD'} "
          f"(AUC difference {d:+.3f}, 95% bootstrap interval over frames [{lo:+.3f}, {hi:+.3f}])")  # fmt: skip
    others = np.max([rate[k] for k in SETS if k != "eb+isl+sb"], axis=0)
    short = np.flatnonzero(rate["eb+isl+sb"] < others) + 1
    ok3 = len(short) == 0
    where = "" if ok3 else f"; below another set at N = {', '.join(map(str, short[:12]))}"
    print(f"EB+ISL+SB highest at every N: {'holds' if ok3 else 'DOES NOT HOLD'} "
          f"(DR@100 {rate['eb+isl+sb'][-1]:.3f} vs best other {others[-1]:.3f}{where})")  # fmt: skip
    return ok1 and ok2 and ok3


def edge_sources(room: Path, office: list[Path], cache: Path, sed_model: str | None) -> None:
    """DR@100 / DR@1000 of each edge source on the room (all frames) and the office (eval)."""
    from rliac_eval.boxes import EdgeSettings, evaluate_boxes

    sources = ["gradient", "rgbd", "canny"] + (["sed"] if sed_model else [])
    print("\n-- edge sources, EdgeBoxes with 1000 boxes (DR@100 / DR@1000)")
    print("source     room (40 frames)   office (eval split)")
    for source in sources:
        edges = EdgeSettings(source, sed_model=sed_model if source == "sed" else None)
        cells = []
        for files, split in (([room], "all"), (office[:1], "eval")):
            run = evaluate_boxes(
                files, "eb", split=split, candidates=1000, max_proposals=1000, keep=0,
                generator_params={"edgeboxes": {"edges": edges}}, cache_dir=cache,
            )  # fmt: skip
            s = run.evaluations[0].scores
            cells.append(f"{s.at(100):.3f} / {s.at(1000):.3f}")
        print(f"{source:<11}{cells[0]:<19}{cells[1]}")
    if not sed_model:
        print("sed: not measured (the structured-edge model cannot be shipped; pass --sed-model)")


def speed(office: list[Path], frames: int) -> None:
    """CPU time of edges + EdgeBoxes and of SCscore + scoring, per 640x480 frame."""
    import cv2

    from rliac_data.mcap.reader import open_dataset
    from rliac_eval.boxes import EdgeBoxes, Proposals, Reranker
    from rliac_eval.boxes.edges import EdgeDetector, EdgeSettings
    from rliac_eval.methods import get_method
    from rliac_eval.metrics import ProposalMetrics

    cv2.setNumThreads(1)
    with open_dataset(office) as ds:
        picks = ds.names[:: max(1, len(ds) // frames)][:frames]
        views = [ds.read(n, ("rgb", "gt_boxes")) for n in picks]
    size = f"{views[0].width}x{views[0].height}"
    gen = EdgeBoxes()
    detector = EdgeDetector(EdgeSettings())
    sed = detector._detector()
    gen.propose(views[0])  # build the OpenCV objects outside the timing
    parts = {"gradient edge map": 0.0, "orientation": 0.0, "edge NMS": 0.0, "EdgeBoxes": 0.0}
    wall0, cpu0 = time.perf_counter(), time.process_time()
    made = []
    for frame in views:
        t = time.process_time()
        edges = detector.magnitude(frame)
        t1 = time.process_time()
        orientation = sed.computeOrientation(edges)
        t2 = time.process_time()
        thin = sed.edgesNms(edges, orientation, r=2, s=0, m=1.0, isParallel=False)
        t3 = time.process_time()
        made.append(gen.from_edges(thin, orientation))
        t4 = time.process_time()
        for key, dt in zip(parts, (t1 - t, t2 - t1, t3 - t2, t4 - t3), strict=True):
            parts[key] += dt
    cpu = (time.process_time() - cpu0) / len(views)
    wall = (time.perf_counter() - wall0) / len(views)
    print(f"\n-- speed, {len(views)} office frames of {size}, one thread")
    report("edges + EdgeBoxes (100 boxes), CPU a frame", cpu * 1000, "ms",
           EB_TARGET_S * 1000, higher_is_better=False)  # fmt: skip
    print("  " + ", ".join(f"{k} {v / len(views) * 1000:.1f} ms" for k, v in parts.items()))
    print(f"  wall {wall * 1000:.1f} ms; Zitnick & Dollar report {ZITNICK_DOLLAR_S * 1000:.0f} ms "
          f"with structured edges: ratio {ZITNICK_DOLLAR_S / cpu:.2f}x")  # fmt: skip
    bms = get_method("bms")
    maps = [bms.predict(f) for f in views]
    rule = Reranker()
    segboxes = Proposals(np.array([[100, 100, 200, 220], [300, 200, 380, 300]], float))
    metric = ProposalMetrics()
    repeats = 20
    cpu0 = time.process_time()
    for _ in range(repeats):
        for frame, smap, props in zip(views, maps, made, strict=True):
            ranked = rule.rerank(props, rule.prepare(smap), segboxes=segboxes)
            metric.update(
                ranked.boxes, [b.as_xyxy() for b in frame.gt_boxes or ()], size=frame.size
            )
    per = (time.process_time() - cpu0) / (repeats * len(views))
    report("SCscore (integral image) + scoring 100 boxes, CPU", per * 1000, "ms",
           SCORE_TARGET_S * 1000, higher_is_better=False)  # fmt: skip
    cpu0 = time.process_time()
    for _ in range(repeats):
        for smap in maps:
            rule.prepare(smap)
    prep = (time.process_time() - cpu0) / (repeats * len(views))
    print(f"  of which the integral image of the {size} map {prep * 1000:.2f} ms, "
          f"the rest SCscore of 100 boxes, ranking and the metric update")  # fmt: skip


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--work", type=Path, default=Path("/tmp/rliac-bench-boxes"))
    parser.add_argument("--demo", type=Path, default=None, help="reuse make demo's folder")
    parser.add_argument("--sed-model", default=None, help="structured-edge model.yml.gz")
    parser.add_argument("--frames", type=int, default=20, help="frames timed")
    args = parser.parse_args()
    load0 = os.getloadavg()
    print(f"machine: {os.cpu_count()} cores, load average {load0[0]:.2f} at the start")
    files, maps = office_data(args.work, args.demo)
    room = room_data(args.work)
    cache = args.work / "cache"
    ok = orderings(files, maps, cache, "office, paper rule, 100 candidates")
    orderings(
        files, maps, cache, "office, paper rule, 1000 candidates (extension)", candidates=1000
    )
    orderings(files, maps, cache, "office, reference rule, 100 candidates", variant="reference")
    edge_sources(room, files, cache, args.sed_model)
    speed(files, args.frames)
    load1 = os.getloadavg()
    busy = max(load0[0], load1[0]) > (os.cpu_count() or 1) * 0.75
    print(f"\nload average {load1[0]:.2f} at the end"
          + (" : the machine was loaded; CPU times are per process, wall times inflated" if busy else ""))  # fmt: skip
    print(f"paper orderings (paper rule, 100 candidates): {'all hold' if ok else 'not all hold'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
