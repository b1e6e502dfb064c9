"""The saliency evaluation job: maps of several methods against pixelwise ground truth.

Maps come from a folder of ``<frame name>.png`` (8- or 16-bit, any size with
the ground truth's aspect ratio), from a ``/saliency/<name>`` layer topic, or
from a registered method run on the fly. Ground truth comes from
``/ground_truth/saliency`` (255 salient, 0 not salient, 128 ignore) or an
annotations file. Frames are read and scored in shards on the skeleton of
:mod:`rliac_eval.shards` (this process, a process pool with ``jobs > 1`` or
a Dask cluster with ``scheduler``); each shard returns only confusion
histograms, so memory does not grow with the number of frames.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Self

import numpy as np

from rliac_data import schema
from rliac_data.errors import EvaluationError, RliacWarning
from rliac_data.frame import Frame
from rliac_eval.maps import (
    MapSource,
    fields_of,
    fit_to,
    load_map,
    missing_message,
    open_inputs,
    read_map_png,
)
from rliac_eval.methods import SaliencyMethod
from rliac_eval.metrics import SaliencyMetrics, SaliencyScores
from rliac_eval.metrics.counts import histogram, to_codes
from rliac_eval.metrics.pr import DEFAULT_BETA2
from rliac_eval.results import Provenance, Results
from rliac_eval.shards import Misses, Tally, read_frames, run_job, worker_dataset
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
    """What one shard learnt about one method (summable): its metrics, frames without a map, constant maps."""

    metrics: SaliencyMetrics
    missing: Misses = field(default_factory=Misses)
    constant: Misses = field(default_factory=Misses)

    def merge(self, other: MethodState) -> None:
        """Add ``other``."""
        self.metrics.merge(other.metrics)
        self.missing.merge(other.missing)
        self.constant.merge(other.constant)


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
class ShardResult(Tally):
    """Per-method states of a shard, beside its frame counts."""

    states: dict[str, MethodState] = field(default_factory=dict)

    def merge(self, other: Self) -> Self:
        """Add ``other``; returns self."""
        super().merge(other)
        for key, state in other.states.items():
            self.states[key].merge(state)
        return self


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
    yield from read_frames(task.dataset_paths, task.names, fields, sequential=task.sequential)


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


def is_constant(smap: np.ndarray) -> bool:
    """Whether ``smap`` holds one value only (a degenerate map, warned about)."""
    import cv2

    if smap.dtype in (np.uint8, np.uint16, np.float32):
        lo, hi, _, _ = cv2.minMaxLoc(smap)  # one pass, unlike min() then max()
        return bool(lo == hi)
    return bool(smap.min() == smap.max())


def evaluate_shard(task: ShardTask, on_frame: Callable[[int], None] | None = None) -> ShardResult:
    """Score the frames of ``task`` for every source (runs in a worker process).

    ``on_frame(1)`` is called after each frame (in-process runs only).
    """
    result = ShardResult(
        states={s.name: MethodState(SaliencyMetrics(task.beta2)) for s in task.sources}
    )
    for frame in _frames(task):
        if on_frame is not None and result.frames:
            on_frame(1)
        result.frames += 1
        gt = _ground_truth(task, frame)
        if gt is None:
            result.no_gt.add(frame.name)
            continue
        labels = gt_labels(gt)
        for source in task.sources:
            state = result.states[source.name]
            smap = load_map(source, frame, task.methods)
            if smap is None:
                state.missing.add(frame.name)
                continue
            where = f"frame {frame.name}, method {source.name}"
            smap = fit_to(smap, labels.shape, where=where)
            if is_constant(smap):
                state.constant.add(frame.name)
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
    if not sources:
        msg = "Expected at least one method (--method or --builtin), but got none"
        raise EvaluationError(msg)
    with open_inputs(dataset_paths, sources, split=split, allow_missing=allow_missing) as inputs:
        info = inputs.dataset.info
    paths, names, methods = inputs.paths, inputs.names, inputs.methods
    gt_files = None if annotations is None else load_annotations(annotations)
    truth = (info.ground_truth, info.ground_truth_hash)
    if annotations is not None and gt_files is not None:
        truth = ("annotations", annotations_hash(annotations, gt_files))
    every = ShardTask(paths, (), tuple(sources), methods, gt_files, beta2)  # what shards share
    total = run_job(
        evaluate_shard,
        names,
        lambda chunk, sequential: replace(every, names=chunk, sequential=sequential),
        desc="saliency",
        jobs=jobs,
        scheduler=scheduler,
        quiet=quiet,
    )
    scored = total.frames - total.no_gt.count
    if scored == 0:
        where = "the annotations file" if annotations else schema.GT_SALIENCY.name
        msg = f"no frame of the {split} split has ground truth in {where}"
        raise EvaluationError(msg)
    if total.no_gt and split == "eval":
        warnings.warn(
            f"{total.no_gt.count} eval frames have no ground truth and were skipped "
            f"(first: {total.no_gt.first()})",
            SaliencyWarning,
            stacklevel=2,
        )
    out = []
    for source in sources:
        state = total.states[source.name]
        if state.missing and not allow_missing:
            raise EvaluationError(
                missing_message(source.name, state.missing.count, scored, state.missing.names)
            )
        if state.metrics.frames == 0:
            msg = f"method {source.name}: no map for any of the {scored} frames with ground truth"
            raise EvaluationError(msg)
        if state.constant:
            warnings.warn(
                f"method {source.name}: constant map on {state.constant.count} frames "
                f"(first: {state.constant.first()})",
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
        results = saliency_results(
            scores,
            dataset=info.dataset_name,
            method=source.name,
            provenance=Provenance(
                dataset_content_hash=info.content_hash,
                parameters=params,
                ground_truth=truth[0],
                ground_truth_hash=truth[1],
            ),
            frames_missing=state.missing.count,
            frames_constant=state.constant.count,
        )
        out.append(
            MethodEvaluation(
                source=source,
                scores=scores,
                frames_used=scores.frames,
                frames_missing=state.missing.count,
                frames_constant=state.constant.count,
                results=results,
            )
        )
    # intervals over frames and paired comparisons (the same resampled frames for every method)
    samples = {ev.source.name: saliency_sample(total.states[ev.source.name].metrics) for ev in out}
    records = with_frame_statistics({ev.source.name: ev.results for ev in out}, samples)
    return [replace(ev, results=records[ev.source.name]) for ev in out]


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


def saliency_results(
    scores: SaliencyScores,
    *,
    dataset: str,
    method: str,
    provenance: Provenance,
    frames_missing: int = 0,
    frames_constant: int = 0,
) -> Results:
    """The results record of a saliency evaluation (main metric: pooled AUC).

    ``provenance`` names the truth scored against: ``DatasetInfo.ground_truth``
    / ``ground_truth_hash`` (:meth:`Provenance.of_dataset`), or ``annotations``
    and the hash of the annotations file and its masks.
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
        provenance=provenance,
    )


__all__ = [
    "MethodEvaluation",
    "SaliencyWarning",
    "annotations_hash",
    "evaluate_saliency",
    "evaluate_shard",
    "gt_labels",
    "is_constant",
    "load_annotations",
    "saliency_results",
    "thin_curve",
]
