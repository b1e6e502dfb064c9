"""ISL benchmark: quality on the synthetic office building, learner update and prediction speed.

Figures (issue 7):

- quality: ISL (make3d features, paper scheme) learnt online over the training
  frames of the synthetic office building, pooled ROC AUC on its eval split
  against the ground truth (target >= 0.90 and above every built-in
  bottom-up baseline); mean saliency on distractor pixels (posters, sockets,
  windows; target < 0.2) next to BMS's;
- accuracy cost of the binned trees: the same final dataset learnt by 8 binned
  and 8 exact scikit-learn trees, AUC of both;
- speed (issue 17: targets as ratios measured in one run): one update
  (4 trees on 70%) at the full 100,000-sample dataset of 1024 features on one
  core, timed in 3 rounds beside exact ``DecisionTreeClassifier`` fits on the
  same rows (target: >= 10x faster, the paper's 13.5 s against 1.35 s) and
  beside the forest of the baseline commit (``benchmarks/_baseline.py``), with
  the accuracy cost; prediction of a 640x480 frame (make3d features + forest +
  superpixels, target <= 150 ms CPU, median of 5, with its parts).

Times are CPU times of this (single-threaded) process, i.e. of one core, so
that a shared machine does not inflate them; wall times are printed beside.
Figures are medians with the spread (min-max) over the rounds.

Run: ``.venv/bin/python benchmarks/isl.py [--quick] [--speed-only]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import report, single_core

single_core()

import numpy as np  # noqa: E402

PAPER_UPDATE_S = 13.5
UPDATE_TARGET_S = 1.35
PREDICT_TARGET_S = 0.150
#: The issue-17 target, a ratio that holds on any machine: binned update vs exact sklearn fits.
EXACT_RATIO_TARGET = 10.0


def quality(frames: int, size: tuple[int, int], seed: int, scores: bool = True) -> object:
    """Learn over the office building and score ISL and the baselines; returns the learner.

    ``scores=False`` only learns (for the speed figures).
    """
    from rliac_data.camera import Camera
    from rliac_data.synth import DISTRACTOR, generate
    from rliac_eval.isl import IncrementalSaliencyLearner, OnlineForest
    from rliac_eval.methods import get_method
    from rliac_eval.metrics import ROC

    t0 = time.perf_counter()
    building = generate("office", frames=frames, seed=seed, size=size)
    held_out = set(building.eval_split)
    learner = IncrementalSaliencyLearner("make3d", seed=seed, camera=Camera.kinect(*size))
    eval_views = []
    n_train = 0
    t_learn = 0.0
    for view in building.views():
        if view.frame.name in held_out:
            eval_views.append(view)
            continue
        t1 = time.perf_counter()
        learner.observe(view.frame)
        learner.update()
        t_learn += time.perf_counter() - t1
        n_train += 1
    print(
        f"office building {size[0]}x{size[1]}: {n_train} training frames learnt in {t_learn:.0f} s "
        f"({len(eval_views)} eval frames; {time.perf_counter() - t0:.0f} s with rendering)"
    )

    def score(predict: object) -> tuple[float, float]:
        roc = ROC()
        distractor = []
        for view in eval_views:
            smap = predict(view.frame)  # type: ignore[operator]
            gt = view.frame.gt_saliency
            roc.update(smap, gt == 255, gt != 128)
            distractor.append(np.asarray(smap, np.float64)[view.semantic == DISTRACTOR])
        return roc.compute().auc, float(np.concatenate(distractor).mean())

    if not scores:
        return learner
    isl_auc, isl_distractor = score(learner.predict)
    report("ISL pooled AUC (eval split)", isl_auc, "", 0.90, higher_is_better=True)
    baselines = {}
    for name in ("bms", "spectral", "finegrained"):
        method = get_method(name)
        baselines[name] = score(method.predict)
        print(
            f"  {name:<12} pooled AUC {baselines[name][0]:.3f}  distractor mean {baselines[name][1]:.3f}"
        )
    best = max(baselines, key=lambda k: baselines[k][0])
    above = isl_auc > baselines[best][0]
    print(
        f"ISL above every bottom-up baseline: {'yes' if above else 'NO'} "
        f"(best {best} {baselines[best][0]:.3f}, margin {isl_auc - baselines[best][0]:+.3f})"
    )
    report("ISL mean saliency on distractors", isl_distractor, "", 0.2, higher_is_better=False)
    print(f"  BMS mean saliency on distractors {baselines['bms'][1]:.3f} (expected high)")

    # accuracy cost of the binned trees on this task: same rows, 8 trees each
    X, y = learner.forest.dataset()
    aucs = {}
    for method in ("hist", "exact"):
        forest = OnlineForest(
            n_trees=8, trees_per_update=8, samples_per_frame=None, max_samples=None,
            tree_method=method, random_state=seed,
        )  # fmt: skip
        forest.add_samples(X, y)
        t1 = time.perf_counter()
        forest.retrain()
        fit_s = time.perf_counter() - t1
        kept = learner.forest
        learner.forest = forest
        aucs[method] = score(learner.predict)[0]
        learner.forest = kept
        print(
            f"  8 {method:<5} trees on the final {X.shape[0]} x {X.shape[1]} dataset: "
            f"AUC {aucs[method]:.4f}, fit {fit_s:.2f} s"
        )
    print(f"accuracy cost of binned trees (AUC exact - hist): {aucs['exact'] - aucs['hist']:+.4f}")
    return learner


def cpu_of(func: object) -> float:
    """CPU time (s) of this single-threaded process for one call."""
    t0 = time.process_time()
    func()  # type: ignore[operator]
    return time.process_time() - t0


def update_speed(quick: bool, seed: int, rounds: int = 3) -> None:
    """One update at 100,000 x 1024: binned trees today, at the baseline commit, exact sklearn.

    The three run in turn in each of ``rounds`` rounds (same data, same
    machine, same load); the ratios of each round give the figures (median
    and spread). The target is a ratio: binned >= 10x faster than exact.
    """
    import importlib.util

    from _baseline import BASELINE, baseline_tree, spread
    from sklearn.tree import DecisionTreeClassifier

    from rliac_eval.isl import OnlineForest

    path = baseline_tree() / "rliac_eval" / "isl" / "forest.py"
    spec = importlib.util.spec_from_file_location("baseline_forest", path)
    assert spec is not None and spec.loader is not None
    old_module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(old_module)

    rng = np.random.default_rng(seed)
    n, d = 100_000, 1024
    # CNN-like features: non-negative (ReLU), sparse, a few informative
    X = np.maximum(rng.normal(size=(n, d)).astype(np.float32) - 0.5, 0.0)
    w = np.zeros(d, np.float32)
    w[rng.choice(d, 40, replace=False)] = rng.normal(size=40)
    y = ((X @ w + 0.3 * rng.normal(size=n)) > np.median(X @ w)).astype(np.uint8)
    forest = OnlineForest(random_state=seed)
    baseline = old_module.OnlineForest(random_state=seed)
    for k in range(n // 500):
        forest.add_samples(X[k * 500 : (k + 1) * 500], y[k * 500 : (k + 1) * 500])
        baseline.add_samples(X[k * 500 : (k + 1) * 500], y[k * 500 : (k + 1) * 500])
    assert forest.n_samples_ == n
    p = forest.resolved_params()
    m = int(np.sqrt(d))
    n_exact = 1 if quick else 4
    Xd, yd = forest.dataset()
    new_s, old_s, exact_s, walls = [], [], [], []
    exact_trees = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        new_s.append(cpu_of(forest.retrain))
        walls.append(time.perf_counter() - t0)
        old_s.append(cpu_of(baseline.retrain))
        t0 = time.process_time()
        exact_trees = []
        for _ in range(n_exact):
            rows = np.sort(rng.choice(n, size=round(0.7 * n), replace=False))
            clf = DecisionTreeClassifier(
                max_features=m, max_depth=p["max_depth"], min_samples_leaf=p["min_samples_leaf"],
                min_samples_split=p["min_samples_split"], random_state=int(rng.integers(1 << 30)),
            )  # fmt: skip
            exact_trees.append(clf.fit(Xd[rows], yd[rows]))
        exact_s.append((time.process_time() - t0) * 4 / n_exact)
    exact_ratio = [e / t for e, t in zip(exact_s, new_s, strict=True)]
    print(f"one update, 4 trees on 70% of 100k x 1024, CPU s, {rounds} rounds: median (min-max)")
    print(f"  binned today                     {spread(new_s)}  (wall {spread(walls)})")
    print(f"  binned at {BASELINE[:10]} (before) {spread(old_s)}  "
          f"today {spread([o / t for o, t in zip(old_s, new_s, strict=True)])}x faster")  # fmt: skip
    note = " (1 tree timed x 4)" if n_exact < 4 else ""
    print(f"  exact sklearn DecisionTreeClassifier x 4{note}  {spread(exact_s)}")
    report("ratio exact sklearn / binned update (median)", statistics.median(exact_ratio), "x",
           EXACT_RATIO_TARGET, higher_is_better=True)  # fmt: skip
    print(f"  spread of the ratio over the rounds: {spread(exact_ratio)}; before: "
          f"{spread([e / o for e, o in zip(exact_s, old_s, strict=True)])}")  # fmt: skip
    print(
        f"  absolute (this machine only): {statistics.median(new_s):.3f} s against the paper's "
        f"worst case {PAPER_UPDATE_S} s ({PAPER_UPDATE_S / statistics.median(new_s):.1f}x)"
    )

    # accuracy of the two on held-out rows of the same distribution
    Xt = np.maximum(rng.normal(size=(20_000, d)).astype(np.float32) - 0.5, 0.0)
    yt = (Xt @ w) > np.median(X @ w)
    hist_acc = (forest.predict(Xt) == yt).mean()
    exact_p = np.mean([t.predict_proba(Xt)[:, 1] for t in exact_trees], axis=0)
    hist4 = OnlineForest(n_trees=len(exact_trees), trees_per_update=len(exact_trees),
                         samples_per_frame=None, random_state=seed)  # fmt: skip
    hist4.add_samples(Xd, yd)
    hist4.retrain()
    binned_acc = (hist4.predict(Xt) == yt).mean()
    exact_acc = ((exact_p >= 0.5) == yt).mean()
    print(
        f"  accuracy cost, held-out accuracy with {len(exact_trees)} trees each: binned "
        f"{binned_acc:.4f}, exact {exact_acc:.4f} (exact - binned {exact_acc - binned_acc:+.4f}; "
        f"the {len(forest.fitted_trees_)}-tree binned forest: {hist_acc:.4f})"
    )


def predict_speed(learner: object, seed: int, repeats: int = 5) -> None:
    """Prediction of one 640x480 frame: features + forest + superpixels (median of ``repeats``)."""
    from _baseline import spread

    from rliac_data.synth import generate

    view = next(iter(generate("office", frames=40, seed=seed + 1, size=(640, 480)).views()))
    frame = view.frame
    learner.predict(frame)  # type: ignore[attr-defined]  # SEEDS object for this size
    lrn: Any = learner

    def run() -> None:
        lrn._cache.clear()  # time the features too
        lrn.predict(frame)

    import cv2

    # One core: OpenCV's pool threads (filters, SEEDS) would add their CPU time, spinning
    # included, to this process's; the default is timed beside, for comparison.
    default_threads = cv2.getNumThreads()
    totals, walls, feats, seeds, pooled, pooled_walls = [], [], [], [], [], []
    for _ in range(repeats):
        cv2.setNumThreads(1)
        t0 = time.perf_counter()
        totals.append(cpu_of(run) * 1000)
        walls.append((time.perf_counter() - t0) * 1000)
        feats.append(cpu_of(lambda: lrn.features.extract(frame.rgb)) * 1000)
        seeds.append(cpu_of(lambda: lrn.superpixels.segment(frame.rgb)) * 1000)
        cv2.setNumThreads(default_threads)
        t0 = time.perf_counter()
        pooled.append(cpu_of(run) * 1000)
        pooled_walls.append((time.perf_counter() - t0) * 1000)
    med = statistics.median(totals)
    report("predict one 640x480 frame (make3d), CPU median", med, "ms",
           PREDICT_TARGET_S * 1000, higher_is_better=False)  # fmt: skip
    print(f"  {repeats} runs, CPU ms: {spread(totals)}; wall {spread(walls)} (OpenCV on 1 thread)")
    print(
        f"  with OpenCV's {default_threads} threads: CPU {spread(pooled)}, wall {spread(pooled_walls)}"
    )
    print(f"  of which make3d features {spread(feats)}, SEEDS superpixels {spread(seeds)}, "
          f"forest + painting the rest (about {med - statistics.median(feats) - statistics.median(seeds):.0f})")  # fmt: skip


#: Frames per building for the difficulty table (about a tenth are the eval split).
DIFFICULTY_FRAMES = {"office": 220, "room": 120, "short-corridor": 200, "long-corridor": 300}
DIFFICULTY_METHODS = ("isl", "bms", "spectral", "finegrained", "segmentation")


def difficulty(
    buildings: list[str], styles: list[str], size: tuple[int, int], seed: int, scale: float
) -> list[dict[str, object]]:
    """The difficulty table (issue 18): every building in every look.

    ISL (make3d, paper scheme, the building's segmentation profile) learns
    online over the training frames; on the eval split it and the built-in
    methods (BMS, spectral, fine-grained, the depth segmentation with unknown
    counted as not salient) get a pooled ROC AUC against the ground truth and
    their mean saliency (0..1) on distractor pixels (posters, plates, signs,
    windows, screens, rugs, floor tape, cables), beside their means on object
    pixels and on the other non-salient pixels (floor, walls, table tops). The segmentation's precision and
    recall follow issue 5 (benchmarks/segmentation.py): precision of its
    salient pixels where the truth is salient or not; recall over truly
    salient pixels with valid depth within the profile's range, of objects
    that do not touch the image border band.
    """
    from rliac_data.schema import GT_NOT_SALIENT, GT_SALIENT
    from rliac_data.segmentation import SegmentationParams
    from rliac_data.segmentation.mask import border_band
    from rliac_data.synth import DISTRACTOR, OBJECT, generate
    from rliac_eval.isl import IncrementalSaliencyLearner
    from rliac_eval.methods import get_method
    from rliac_eval.methods.registry import as_unit_float
    from rliac_eval.metrics import ROC

    rows = []
    for building in buildings:
        for style in styles:
            t0 = time.perf_counter()
            frames = max(30, round(DIFFICULTY_FRAMES[building] * scale))
            b = generate(building, frames=frames, seed=seed, size=size, style=style)
            profile = str(b.profile)
            learner = IncrementalSaliencyLearner(
                "make3d", seed=seed, camera=b.camera, profile=profile
            )
            held_out = set(b.eval_split)
            eval_views = []
            for view in b.views():
                if view.frame.name in held_out:
                    eval_views.append(view)
                    continue
                learner.observe(view.frame)
                learner.update()
            methods = {"isl": learner.predict}
            for name in DIFFICULTY_METHODS[1:]:
                params = {"camera": b.camera, "profile": profile} if name == "segmentation" else {}
                methods[name] = get_method(name, **params).predict
            params = SegmentationParams.profile(profile)
            band = border_band(size[1], size[0], params.border_px)
            row: dict[str, object] = {"building": building, "style": style, "eval": len(eval_views)}
            tp = fp = eligible = found = 0
            for name, predict in methods.items():
                roc = ROC()
                on_distractor, on_object, on_rest = [], [], []
                for view in eval_views:
                    smap = np.asarray(predict(view.frame))
                    gt = view.frame.gt_saliency
                    assert gt is not None
                    roc.update(smap, gt == GT_SALIENT, gt != 128)
                    unit = as_unit_float(smap)
                    on_distractor.append(unit[view.semantic == DISTRACTOR])
                    on_object.append(unit[view.semantic == OBJECT])
                    on_rest.append(unit[(gt == GT_NOT_SALIENT) & (view.semantic != DISTRACTOR)])
                    if name == "segmentation":  # its map is 255 where the mask is salient
                        salient = smap == 255
                        tp += int(np.count_nonzero(salient & (gt == GT_SALIENT)))
                        fp += int(np.count_nonzero(salient & (gt == GT_NOT_SALIENT)))
                        depth = view.frame.depth_mm
                        valid = (depth > 0) & (depth <= params.max_range_m * 1000.0)
                        objects = gt == GT_SALIENT
                        touching = np.unique(view.instance_id[band & objects])
                        ok = objects & valid & ~np.isin(view.instance_id, touching)
                        eligible += int(np.count_nonzero(ok))
                        found += int(np.count_nonzero(ok & salient))
                row[f"{name}_auc"] = roc.compute().auc
                for key, parts in (
                    ("distractor", on_distractor), ("object", on_object), ("structure", on_rest)
                ):  # fmt: skip
                    pixels = np.concatenate(parts)
                    row[f"{name}_{key}"] = float(pixels.mean()) if pixels.size else float("nan")
            row["seg_precision"] = tp / max(tp + fp, 1)
            row["seg_recall"] = found / max(eligible, 1)
            row["seconds"] = time.perf_counter() - t0
            rows.append(row)
            print(_difficulty_line(row), flush=True)
    return rows


def _difficulty_line(row: dict[str, object]) -> str:
    cells = [f"{row['building']:<15} {row['style']:<6} eval {row['eval']:>3}"]
    for name in DIFFICULTY_METHODS:
        cells.append(f"{name} {row[f'{name}_auc']:.3f}/{row[f'{name}_distractor']:.3f}")
    cells.append(f"seg P {row['seg_precision']:.3f} R {row['seg_recall']:.3f}")
    cells.append(f"{row['seconds']:.0f} s")
    means = [f"{'':<15} {'':<6} mean on objects / other non-salient pixels:"]
    for name in DIFFICULTY_METHODS:
        means.append(f"{name} {row[f'{name}_object']:.3f}/{row[f'{name}_structure']:.3f}")
    return "  ".join(cells) + "\n" + "  ".join(means)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer frames, fewer repeats")
    parser.add_argument(
        "--frames", type=int, default=None, help="office frames (default 220; quick 110)"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--difficulty",
        action="store_true",
        help="only the difficulty table: pooled AUC (eval split) / mean saliency on distractors "
        "of every method, per building and look (issue 18)",
    )
    parser.add_argument("--buildings", default="office,room,short-corridor,long-corridor")
    parser.add_argument("--styles", default="plain,lab")
    parser.add_argument(
        "--speed-only", action="store_true", help="only the update and prediction figures"
    )
    args = parser.parse_args()
    if args.difficulty:
        print("difficulty: method pooled AUC / mean saliency on distractor pixels, 320x240")
        difficulty(
            args.buildings.split(","), args.styles.split(","), (320, 240), args.seed,
            0.5 if args.quick else 1.0,
        )  # fmt: skip
        return
    frames = args.frames or (110 if args.quick else 220)
    if args.speed_only:  # a small learner: prediction costs the same whatever was learnt
        frames = min(frames, 30)
    learner = quality(frames, (320, 240), args.seed, scores=not args.speed_only)
    predict_speed(learner, args.seed)
    update_speed(args.quick, args.seed)


if __name__ == "__main__":
    main()
