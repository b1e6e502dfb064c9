"""ISL benchmark: quality on the synthetic office building, learner update and prediction speed.

Figures (issue 7):

- quality: ISL (make3d features, paper scheme) learnt online over the training
  frames of the synthetic office building, pooled ROC AUC on its eval split
  against the ground truth (target >= 0.90 and above every built-in
  bottom-up baseline); mean saliency on distractor pixels (posters, sockets,
  windows; target < 0.2) next to BMS's;
- accuracy cost of the binned trees: the same final dataset learnt by 8 binned
  and 8 exact scikit-learn trees, AUC of both;
- speed: one update (4 trees on 70%) at the full 100,000-sample dataset of
  1024 features on one core (target <= 1.35 s), against the paper's 13.5 s and
  exact ``DecisionTreeClassifier`` fits on the same rows; prediction of a
  640x480 frame (make3d features + forest + superpixels, target <= 150 ms).

Times are CPU times of this (single-threaded) process, i.e. of one core, so
that a shared machine does not inflate them; wall times are printed beside.

Run: ``.venv/bin/python benchmarks/isl.py [--quick]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import best_of, report, single_core

single_core()

import numpy as np  # noqa: E402

PAPER_UPDATE_S = 13.5
UPDATE_TARGET_S = 1.35
PREDICT_TARGET_S = 0.150


def best_cpu(repeats: int, func: object) -> float:
    """Smallest CPU time (s) of this process over ``repeats`` calls (one thread: one core)."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        func()  # type: ignore[operator]
        best = min(best, time.process_time() - t0)
    return best


def quality(frames: int, size: tuple[int, int], seed: int) -> object:
    """Learn over the office building and score ISL and the baselines; returns the learner."""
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


def update_speed(quick: bool, seed: int) -> None:
    """One update at 100,000 samples x 1024 features, binned vs exact trees."""
    from sklearn.tree import DecisionTreeClassifier

    from rliac_eval.isl import OnlineForest

    rng = np.random.default_rng(seed)
    n, d = 100_000, 1024
    # CNN-like features: non-negative (ReLU), sparse, a few informative
    X = np.maximum(rng.normal(size=(n, d)).astype(np.float32) - 0.5, 0.0)
    w = np.zeros(d, np.float32)
    w[rng.choice(d, 40, replace=False)] = rng.normal(size=40)
    y = ((X @ w + 0.3 * rng.normal(size=n)) > np.median(X @ w)).astype(np.uint8)
    forest = OnlineForest(random_state=seed)
    for k in range(n // 500):
        forest.add_samples(X[k * 500 : (k + 1) * 500], y[k * 500 : (k + 1) * 500])
    assert forest.n_samples_ == n
    repeats = 1 if quick else 3
    wall_s = best_of(repeats, forest.retrain)
    update_s = best_cpu(repeats, forest.retrain)
    report("update: 4 binned trees, 100k x 1024, CPU", update_s, "s",
           UPDATE_TARGET_S, higher_is_better=False)  # fmt: skip
    print(f"  wall time {wall_s:.2f} s (one thread: wall exceeds CPU only on a shared machine)")
    print(
        f"  vs the paper's worst case {PAPER_UPDATE_S} s: {PAPER_UPDATE_S / update_s:.1f}x faster"
    )

    p = forest.resolved_params()
    m = int(np.sqrt(d))
    n_exact = 1 if quick else 4
    Xd, yd = forest.dataset()
    t0 = time.process_time()
    exact_trees = []
    for _ in range(n_exact):
        rows = np.sort(rng.choice(n, size=round(0.7 * n), replace=False))
        clf = DecisionTreeClassifier(
            max_features=m, max_depth=p["max_depth"], min_samples_leaf=p["min_samples_leaf"],
            min_samples_split=p["min_samples_split"], random_state=int(rng.integers(1 << 30)),
        )  # fmt: skip
        exact_trees.append(clf.fit(Xd[rows], yd[rows]))
    exact_s = (time.process_time() - t0) * 4 / n_exact
    note = " (1 tree timed x 4)" if n_exact < 4 else ""
    print(
        f"  exact sklearn DecisionTreeClassifier, 4 trees on the same data: {exact_s:.2f} s CPU{note}; "
        f"binned is {exact_s / update_s:.1f}x faster"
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
    print(
        f"  held-out accuracy, {len(exact_trees)} trees each: binned "
        f"{(hist4.predict(Xt) == yt).mean():.4f}, exact {((exact_p >= 0.5) == yt).mean():.4f} "
        f"(the {len(forest.fitted_trees_)}-tree binned forest: {hist_acc:.4f})"
    )


def predict_speed(learner: object, seed: int) -> None:
    """Prediction of one 640x480 frame: features + forest + superpixels."""
    from rliac_data.synth import generate

    view = next(iter(generate("office", frames=40, seed=seed + 1, size=(640, 480)).views()))
    frame = view.frame
    learner.predict(frame)  # type: ignore[attr-defined]  # SEEDS object for this size

    def run() -> None:
        learner._cache.clear()  # type: ignore[attr-defined]  # time the features too
        learner.predict(frame)  # type: ignore[attr-defined]

    print(f"  predict wall time {best_of(5, run) * 1000:.0f} ms")
    report("predict one 640x480 frame (make3d), CPU", best_cpu(5, run) * 1000, "ms",
           PREDICT_TARGET_S * 1000, higher_is_better=False)  # fmt: skip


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
    windows, screens, rugs, floor tape). The segmentation's precision and
    recall follow issue 5 (benchmarks/segmentation.py): precision of its
    salient pixels where the truth is salient or not; recall over truly
    salient pixels with valid depth within the profile's range, of objects
    that do not touch the image border band.
    """
    from rliac_data.schema import GT_NOT_SALIENT, GT_SALIENT
    from rliac_data.segmentation import SegmentationParams
    from rliac_data.segmentation.mask import border_band
    from rliac_data.synth import DISTRACTOR, generate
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
                on_distractor = []
                for view in eval_views:
                    smap = np.asarray(predict(view.frame))
                    gt = view.frame.gt_saliency
                    assert gt is not None
                    roc.update(smap, gt == GT_SALIENT, gt != 128)
                    unit = as_unit_float(smap)
                    on_distractor.append(unit[view.semantic == DISTRACTOR])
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
                pixels = np.concatenate(on_distractor)
                row[f"{name}_auc"] = roc.compute().auc
                row[f"{name}_distractor"] = float(pixels.mean()) if pixels.size else float("nan")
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
    return "  ".join(cells)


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
    args = parser.parse_args()
    if args.difficulty:
        print("difficulty: method pooled AUC / mean saliency on distractor pixels, 320x240")
        difficulty(
            args.buildings.split(","), args.styles.split(","), (320, 240), args.seed,
            0.5 if args.quick else 1.0,
        )  # fmt: skip
        return
    frames = args.frames or (110 if args.quick else 220)
    learner = quality(frames, (320, 240), args.seed)
    predict_speed(learner, args.seed)
    update_speed(args.quick, args.seed)


if __name__ == "__main__":
    main()
