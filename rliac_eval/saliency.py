"""The saliency evaluation job: maps of several methods against pixelwise ground truth.

Maps come from a folder of ``<frame name>.png`` (8- or 16-bit, any size with
the ground truth's aspect ratio), from a ``/saliency/<name>`` layer topic, or
from a registered method run on the fly. Ground truth comes from
``/ground_truth/saliency`` (255 salient, 0 not salient, 128 ignore) or an
annotations file. Frames are read and scored in shards, in this process, in a
process pool (``jobs > 1``) or on a Dask cluster (``scheduler``); each shard
returns only confusion histograms, so memory does not grow with the number
of frames.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data import __version__, schema
from rliac_data.errors import EvaluationError, RliacWarning
from rliac_data.frame import Frame
from rliac_data.parallel import run_tasks
from rliac_data.progress import progress_bar
from rliac_eval.maps import (
    SHOW_MISSING,
    MapSource,
    builtin_methods,
    check_folders,
    check_layer_topics,
    check_unique,
    fields_of,
    fit_to,
    layer_files,
    load_map,
    map_path,
    missing_message,
    read_map_png,
    to_png_array,
)
from rliac_eval.methods import METHODS, SaliencyMethod
from rliac_eval.metrics import SaliencyMetrics, SaliencyScores
from rliac_eval.metrics.counts import histogram, to_codes
from rliac_eval.metrics.pr import DEFAULT_BETA2
from rliac_eval.results import Provenance, Results, results_filename
from rliac_eval.shards import (
    close_worker_datasets,
    plan_shards,
    run_shards,
    shard_names,
    split_names,
    worker_dataset,
)
from rliac_eval.stats import saliency_sample, with_frame_statistics


class SaliencyWarning(RliacWarning):
    """A suspicious map (constant) or ground truth; the evaluation goes on."""


# -- ground truth ----------------------------------------------------------------------

_GT_LABELS = np.full(256, 2, dtype=np.uint8)
_GT_LABELS[: schema.GT_IGNORE] = 0
_GT_LABELS[schema.GT_IGNORE + 1 :] = 1


def gt_labels(gt: np.ndarray) -> np.ndarray:
    """Labels of a mono8 ground truth: 1 salient (> 128), 0 not salient (< 128), 2 ignore (128)."""
    if gt.dtype != np.uint8 or gt.ndim != 2:
        msg = f"Expected ground truth as HxW uint8, but got {gt.shape} {gt.dtype}"
        raise EvaluationError(msg)
    import cv2

    return np.asarray(cv2.LUT(gt, _GT_LABELS))  # several times faster than _GT_LABELS[gt]


def load_annotations(path: str | os.PathLike[str]) -> dict[str, Path]:
    """Frame name -> ground-truth mask PNG of an annotations file.

    The file is JSON: ``{"masks": {"<frame name>": "<png path>"}}``; relative
    paths are relative to the file. Masks are mono8 with the
    ``/ground_truth/saliency`` values (255 salient, 0 not salient, 128 ignore).
    """
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except FileNotFoundError:
        msg = f"{p}: no such annotations file"
        raise EvaluationError(msg) from None
    except (OSError, ValueError) as err:
        msg = f"{p}: not a readable JSON annotations file ({err})"
        raise EvaluationError(msg) from err
    masks = data.get("masks") if isinstance(data, dict) else None
    if not isinstance(masks, dict):
        msg = f'{p}: expected {{"masks": {{"<frame name>": "<png>"}}}}, but got no "masks" object'
        raise EvaluationError(msg)
    return {str(k): (p.parent / str(v)) for k, v in masks.items()}


def annotations_hash(path: str | os.PathLike[str], masks: Mapping[str, Path]) -> str:
    """SHA-256 of an annotations file and of its masks (by frame name), the truth's identity."""
    import hashlib

    h = hashlib.sha256(Path(path).read_bytes())
    for name in sorted(masks):
        h.update(name.encode())
        h.update(masks[name].read_bytes() if masks[name].is_file() else b"")
    return h.hexdigest()


# -- shards ----------------------------------------------------------------------------


@dataclass
class MethodState:
    """What one shard learnt about one method (summable)."""

    metrics: SaliencyMetrics
    missing: int = 0
    missing_names: list[str] = field(default_factory=list)
    constant: int = 0
    constant_names: list[str] = field(default_factory=list)

    def merge(self, other: MethodState) -> None:
        """Add ``other``."""
        self.metrics.merge(other.metrics)
        self.missing += other.missing
        self.missing_names = (self.missing_names + other.missing_names)[:SHOW_MISSING]
        self.constant += other.constant
        self.constant_names = (self.constant_names + other.constant_names)[:SHOW_MISSING]


@dataclass(frozen=True)
class ShardTask:
    """Everything a worker needs to score some frames (picklable)."""

    dataset_paths: tuple[str, ...]
    names: tuple[str, ...]
    sources: tuple[MapSource, ...]
    methods: Mapping[str, SaliencyMethod]
    annotations: Mapping[str, Path] | None
    beta2: float
    sequential: bool = False


@dataclass
class ShardResult:
    """Per-method states of a shard and its frames without ground truth."""

    states: dict[str, MethodState]
    frames: int = 0
    no_gt: int = 0
    no_gt_names: list[str] = field(default_factory=list)


def _fields(task: ShardTask) -> tuple[str, ...]:
    wanted = set() if task.annotations is not None else {"gt_saliency"}
    wanted |= fields_of(task.sources, task.methods)
    return tuple(sorted(wanted))


def _frames(task: ShardTask) -> Iterator[Frame]:
    fields = _fields(task)
    if not fields:
        # Maps from folders, ground truth from annotations: only the names are needed.
        size = worker_dataset(task.dataset_paths).camera.size
        for name in task.names:
            yield Frame(name=name, stamp_ns=0, width=size[0], height=size[1])
        return
    ds = worker_dataset(task.dataset_paths)
    if task.sequential:
        yield from ds.iter_frames(fields, names=task.names)
    else:
        for name in task.names:
            yield ds.read(name, fields)


def _ground_truth(task: ShardTask, frame: Frame) -> np.ndarray | None:
    if task.annotations is None:
        gt = frame.gt_saliency
        return gt
    path = task.annotations.get(frame.name)
    if path is None:
        return None
    gt = read_map_png(path)
    if gt.dtype != np.uint8:
        msg = f"{path}: expected an 8-bit ground-truth mask, but got {gt.dtype}"
        raise EvaluationError(msg)
    return gt


def _is_constant(smap: np.ndarray) -> bool:
    import cv2

    if smap.dtype in (np.uint8, np.uint16, np.float32):
        lo, hi, _, _ = cv2.minMaxLoc(smap)  # one pass, unlike min() then max()
        return bool(lo == hi)
    return bool(smap.min() == smap.max())


def evaluate_shard(task: ShardTask, on_frame: Callable[[int], None] | None = None) -> ShardResult:
    """Score the frames of ``task`` for every source (runs in a worker process).

    ``on_frame(1)`` is called after each frame (in-process runs only).
    """
    result = ShardResult({s.name: MethodState(SaliencyMetrics(task.beta2)) for s in task.sources})
    for frame in _frames(task):
        if on_frame is not None and result.frames:
            on_frame(1)
        result.frames += 1
        gt = _ground_truth(task, frame)
        if gt is None:
            result.no_gt += 1
            if len(result.no_gt_names) < SHOW_MISSING:
                result.no_gt_names.append(frame.name)
            continue
        labels = gt_labels(gt)
        for source in task.sources:
            state = result.states[source.name]
            smap = load_map(source, frame, task.methods)
            if smap is None:
                state.missing += 1
                if len(state.missing_names) < SHOW_MISSING:
                    state.missing_names.append(frame.name)
                continue
            where = f"frame {frame.name}, method {source.name}"
            smap = fit_to(smap, labels.shape, where=where)
            if _is_constant(smap):
                state.constant += 1
                if len(state.constant_names) < SHOW_MISSING:
                    state.constant_names.append(frame.name)
            try:
                codes, n_bins = to_codes(smap)
            except EvaluationError as err:
                raise EvaluationError(f"{where}: {err}") from err
            state.metrics.update_counts(histogram(codes, labels, n_bins), frame=frame.name)
    return result


# -- the job ---------------------------------------------------------------------------


@dataclass(frozen=True)
class MethodEvaluation:
    """The outcome for one method.

    Attributes:
        source: where its maps came from.
        scores: metrics and curves.
        frames_used: frames scored.
        frames_missing: eval frames without a map.
        frames_constant: frames whose map is constant.
        results: the results record written to JSON.
    """

    source: MapSource
    scores: SaliencyScores
    frames_used: int
    frames_missing: int
    frames_constant: int
    results: Results


def evaluate_saliency(
    dataset_paths: Sequence[str | os.PathLike[str]],
    sources: Sequence[MapSource],
    *,
    split: str = "eval",
    annotations: str | os.PathLike[str] | None = None,
    allow_missing: bool = False,
    jobs: int = 1,
    scheduler: str | None = None,
    beta2: float = DEFAULT_BETA2,
    quiet: bool = True,
) -> list[MethodEvaluation]:
    """Score every source against the ground truth of ``split``.

    Args:
        dataset_paths: the dataset's files (base and layers); layer files of
            ``layer`` sources are added.
        sources: methods to score (names must be unique).
        split: ``eval`` or ``all``.
        annotations: an annotations file to use instead of ``/ground_truth/saliency``.
        allow_missing: score methods that lack maps for some frames instead of failing.
        jobs: worker processes (1 = this process).
        scheduler: Dask scheduler address; overrides ``jobs``.
        beta2: beta^2 of the F-measure.
        quiet: no progress bar (it is also off when stderr is not a TTY).

    Raises:
        EvaluationError: missing maps (unless ``allow_missing``), NaN maps,
            other aspect ratios, no ground truth, no eval split.
    """
    from rliac_data.mcap.reader import open_dataset

    if not sources:
        msg = "Expected at least one method (--method or --builtin), but got none"
        raise EvaluationError(msg)
    check_unique(sources)
    paths = layer_files(dataset_paths, sources)
    with open_dataset(paths) as ds:
        names = split_names(ds, split)
        info = ds.info
        methods = builtin_methods(ds, sources)
        layer_topics = set(ds.topic_types())
    check_layer_topics(sources, layer_topics, ", ".join(paths))
    gt_files = None if annotations is None else load_annotations(annotations)
    truth = (info.ground_truth, info.ground_truth_hash)
    if annotations is not None and gt_files is not None:
        truth = ("annotations", annotations_hash(annotations, gt_files))
    if not allow_missing:
        check_folders(sources, names)
    parallel, chunks = plan_shards(names, jobs=jobs, scheduler=scheduler)
    tasks = [
        ShardTask(
            dataset_paths=tuple(paths),
            names=chunk,
            sources=tuple(sources),
            methods=methods,
            annotations=gt_files,
            beta2=beta2,
            sequential=not parallel,
        )
        for chunk in chunks
    ]
    total: ShardResult | None = None
    for part in run_shards(
        evaluate_shard,
        tasks,
        parallel=parallel,
        frames=len(names),
        frames_of=lambda r: r.frames,
        desc="saliency",
        jobs=jobs,
        scheduler=scheduler,
        quiet=quiet,
    ):
        total = _add_shard(total, part)
    assert total is not None
    scored = total.frames - total.no_gt
    if scored == 0:
        where = "the annotations file" if annotations else schema.GT_SALIENCY.name
        msg = f"no frame of the {split} split has ground truth in {where}"
        raise EvaluationError(msg)
    if total.no_gt and split == "eval":
        warnings.warn(
            f"{total.no_gt} eval frames have no ground truth and were skipped "
            f"(first: {', '.join(total.no_gt_names)})",
            SaliencyWarning,
            stacklevel=2,
        )
    out = []
    for source in sources:
        state = total.states[source.name]
        if state.missing and not allow_missing:
            raise EvaluationError(
                missing_message(source.name, state.missing, scored, state.missing_names)
            )
        if state.metrics.frames == 0:
            msg = f"method {source.name}: no map for any of the {scored} frames with ground truth"
            raise EvaluationError(msg)
        if state.constant:
            warnings.warn(
                f"method {source.name}: constant map on {state.constant} frames "
                f"(first: {', '.join(state.constant_names)})",
                SaliencyWarning,
                stacklevel=2,
            )
        scores = state.metrics.compute()
        params = {
            "split": split,
            "frames_in_split": len(names),
            "annotations": None if annotations is None else str(annotations),
            "allow_missing": allow_missing,
            "beta2": beta2,
            "resize": "INTER_LINEAR to the ground-truth size",
            "source": source.describe(),
        }
        if source.kind == "builtin":
            params["method"] = methods[source.name].get_params()
        results = scores_to_results(
            scores,
            dataset=info.dataset_name,
            method=source.name,
            content_hash=info.content_hash,
            parameters=params,
            frames_missing=state.missing,
            frames_constant=state.constant,
            ground_truth=truth,
        )
        out.append(
            MethodEvaluation(
                source=source,
                scores=scores,
                frames_used=scores.frames,
                frames_missing=state.missing,
                frames_constant=state.constant,
                results=results,
            )
        )
    # intervals over frames and paired comparisons (the same resampled frames for every method)
    samples = {ev.source.name: saliency_sample(total.states[ev.source.name].metrics) for ev in out}
    records = with_frame_statistics({ev.source.name: ev.results for ev in out}, samples)
    return [replace(ev, results=records[ev.source.name]) for ev in out]


def _add_shard(total: ShardResult | None, part: ShardResult) -> ShardResult:
    if total is None:
        return part
    total.frames += part.frames
    total.no_gt += part.no_gt
    total.no_gt_names = (total.no_gt_names + part.no_gt_names)[:SHOW_MISSING]
    for key, state in part.states.items():
        total.states[key].merge(state)
    return total


def thin_curve(*columns: np.ndarray) -> np.ndarray:
    """Indices of the points of a curve that are not collinear with their neighbours.

    The first two columns are x and y; dropping collinear points changes
    neither the drawn curve nor its trapezoid area.
    """
    x, y = columns[0], columns[1]
    if len(x) <= 2:
        return np.arange(len(x))
    keep = np.ones(len(x), dtype=bool)
    dx1, dy1 = x[1:-1] - x[:-2], y[1:-1] - y[:-2]
    dx2, dy2 = x[2:] - x[1:-1], y[2:] - y[1:-1]
    keep[1:-1] = np.abs(dx1 * dy2 - dy1 * dx2) > 1e-15
    return np.flatnonzero(keep)


def scores_to_results(
    scores: SaliencyScores,
    *,
    dataset: str,
    method: str,
    content_hash: str,
    parameters: Mapping[str, Any],
    frames_missing: int = 0,
    frames_constant: int = 0,
    ground_truth: tuple[str, str] = ("", ""),
) -> Results:
    """The results record of a saliency evaluation.

    ``ground_truth`` is (source, content hash) of the truth scored against:
    ``DatasetInfo.ground_truth`` / ``ground_truth_hash``, or ``annotations`` and
    the hash of the annotations file and its masks.
    """
    roc, pr = scores.roc, scores.pr
    r = thin_curve(roc.fpr, roc.tpr)
    p = thin_curve(pr.recall, pr.precision)
    return Results(
        task="saliency",
        dataset=dataset,
        method=method,
        main_metric="auc",
        metrics={
            "auc": scores.auc,
            "mean_frame_auc": scores.mean_frame_auc,
            "max_f": scores.f_measure.value,
            "max_f_threshold": scores.f_measure.threshold,
            "beta2": scores.f_measure.beta2,
            "mae": scores.mae,
            "frames_used": scores.frames,
            "frames_missing": frames_missing,
            "frames_constant": frames_constant,
            "frames_single_class": scores.frames_single_class,
            "positive_pixels": scores.positives,
            "negative_pixels": scores.negatives,
        },
        curves={
            "roc": {
                "fpr": roc.fpr[r].tolist(),
                "tpr": roc.tpr[r].tolist(),
                "thresholds": roc.thresholds[r].tolist(),
            },
            "pr": {
                "recall": pr.recall[p].tolist(),
                "precision": pr.precision[p].tolist(),
                "thresholds": pr.thresholds[p].tolist(),
            },
        },
        provenance=Provenance(
            dataset_content_hash=content_hash,
            tool_version=__version__,
            parameters=parameters,
            ground_truth=ground_truth[0],
            ground_truth_hash=ground_truth[1],
        ),
    )


# -- outputs ---------------------------------------------------------------------------


def write_roc_csv(evaluations: Sequence[MethodEvaluation], path: Path) -> Path:
    """Long-format CSV: method, fpr, tpr, threshold (one row per curve point)."""
    import pandas as pd

    frames = []
    for ev in evaluations:
        roc = ev.results.curves["roc"]
        frames.append(
            pd.DataFrame(
                {
                    "method": ev.source.name,
                    "fpr": roc["fpr"],
                    "tpr": roc["tpr"],
                    "threshold": roc["thresholds"],
                }
            )
        )
    pd.concat(frames, ignore_index=True).to_csv(path, index=False)
    return path


def plot_roc(evaluations: Sequence[MethodEvaluation], path: Path, *, title: str = "") -> Path:
    """All ROC curves on one plot with the AUC in the legend (PNG, matplotlib Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.5, 4.5), dpi=150)
    try:
        ax.plot([0, 1], [0, 1], color="0.6", linestyle="--", linewidth=0.8)
        ranked = sorted(evaluations, key=lambda e: -np.nan_to_num(e.scores.auc, nan=-1.0))
        for ev in ranked:
            roc = ev.scores.roc
            ax.plot(
                roc.fpr, roc.tpr, linewidth=1.5, label=f"{ev.source.name} ({ev.scores.auc:.3f})"
            )
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_aspect("equal")
        ax.set_xlabel("False positive rate")
        ax.set_ylabel("True positive rate")
        if title:
            ax.set_title(title)
        ax.grid(True, linewidth=0.4, alpha=0.5)
        ax.legend(loc="lower right", fontsize=8, title="method (AUC)", title_fontsize=8)
        fig.tight_layout()
        fig.savefig(path)
    finally:
        plt.close(fig)
    return path


def write_outputs(evaluations: Sequence[MethodEvaluation], out_dir: Path) -> list[Path]:
    """Results JSON per method, ``roc.csv`` and ``roc.png`` in ``out_dir`` (created)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written = [ev.results.save(out_dir / results_filename(ev.results)) for ev in evaluations]
    written.append(write_roc_csv(evaluations, out_dir / "roc.csv"))
    title = evaluations[0].results.dataset if evaluations else ""
    written.append(plot_roc(evaluations, out_dir / "roc.png", title=title))
    return written


def summary_table(evaluations: Sequence[MethodEvaluation]) -> Any:
    """pandas DataFrame of the headline scores, best pooled AUC first."""
    import pandas as pd

    rows = [
        {
            "method": ev.source.name,
            "AUC": ev.scores.auc,
            "mean frame AUC": ev.scores.mean_frame_auc,
            "max F": ev.scores.f_measure.value,
            "F threshold": ev.scores.f_measure.threshold,
            "MAE": ev.scores.mae,
            "frames": ev.frames_used,
            "missing": ev.frames_missing,
        }
        for ev in evaluations
    ]
    table = pd.DataFrame(rows)
    return table.sort_values("AUC", ascending=False, ignore_index=True)


# -- predict ---------------------------------------------------------------------------


@dataclass(frozen=True)
class PredictTask:
    """Frames for a worker to predict and write as PNGs."""

    dataset_paths: tuple[str, ...]
    names: tuple[str, ...]
    method: SaliencyMethod
    out_dir: Path
    bits: int = 8
    sequential: bool = False


def predict_shard(task: PredictTask) -> int:
    """Predict and write the maps of ``task``; returns how many frames were written."""
    import cv2

    ds = worker_dataset(task.dataset_paths)
    fields = tuple(task.method.fields)
    frames = (
        ds.iter_frames(fields, names=task.names)
        if task.sequential
        else (ds.read(n, fields) for n in task.names)
    )
    count = 0
    for frame in frames:
        smap = task.method.predict(frame)
        where = f"frame {frame.name}, method {task.method.name}"
        try:
            image = to_png_array(smap, task.bits)
        except EvaluationError as err:
            raise EvaluationError(f"{where}: {err}") from err
        path = map_path(task.out_dir, frame.name)
        path.parent.mkdir(parents=True, exist_ok=True)
        if not cv2.imwrite(str(path), image):
            msg = f"{path}: could not write the map"
            raise EvaluationError(msg)
        count += 1
    return count


def predict_maps(
    dataset_paths: Sequence[str | os.PathLike[str]],
    method: str,
    out_dir: str | os.PathLike[str],
    *,
    split: str = "eval",
    jobs: int = 1,
    bits: int = 8,
    params: Mapping[str, Any] | None = None,
    quiet: bool = True,
) -> int:
    """Write a registered method's maps as ``out_dir/<frame name>.png``; returns the count."""
    from rliac_data.mcap.reader import open_dataset

    if bits not in (8, 16):
        msg = f"Expected 8 or 16 bits per map, but got {bits}"
        raise EvaluationError(msg)
    paths = [str(p) for p in dataset_paths]
    with open_dataset(paths) as ds:
        names = split_names(ds, split)
        instance = METHODS.get(method).for_dataset(ds, **dict(params or {}))
    target = Path(out_dir)
    target.mkdir(parents=True, exist_ok=True)
    parallel = jobs > 1
    chunks = shard_names(names, jobs * 4) if parallel else [names]
    tasks = [
        PredictTask(tuple(paths), chunk, instance, target, bits, sequential=not parallel)
        for chunk in chunks
    ]
    total = 0
    try:
        with progress_bar(len(names), desc=method, quiet=quiet) as bar:
            for count in run_tasks(predict_shard, tasks, jobs=jobs, error=EvaluationError):
                total += count
                bar.update(count)
    finally:
        close_worker_datasets()
    return total


__all__ = [
    "MethodEvaluation",
    "SaliencyWarning",
    "evaluate_saliency",
    "gt_labels",
    "load_annotations",
    "plot_roc",
    "predict_maps",
    "scores_to_results",
    "summary_table",
    "thin_curve",
    "write_outputs",
    "write_roc_csv",
]
