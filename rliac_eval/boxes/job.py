"""The box-proposal evaluation job: proposal sets against ground-truth boxes.

Each set (``eb``, ``eb+isl``, ``segboxes``, ``eb+isl+sb``, ...; see
:mod:`rliac_eval.boxes.sets`) is scored on the frames of a split against
``/ground_truth/boxes`` (of the base file, or of a ground-truth layer among
the dataset files). Frames are read and scored in shards, in this process,
in a process pool (``jobs > 1``) or on a Dask cluster (``scheduler``), on
the shard skeleton of :mod:`rliac_eval.shards`; each shard returns summable
metric states and the top boxes of each set (for the layer and the mosaic).
Generated proposals are cached per frame (:mod:`rliac_eval.boxes.cache`), so
re-ranking with another map reads EdgeBoxes from disk.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Self

import numpy as np

from rliac_data import schema
from rliac_data.errors import EvaluationError, RliacWarning
from rliac_data.files import file_hash
from rliac_data.frame import Frame
from rliac_eval.boxes.cache import ProposalCache, key_material
from rliac_eval.boxes.generators import GENERATORS, ProposalGenerator, Proposals
from rliac_eval.boxes.rerank import IntegralMap, Reranker
from rliac_eval.boxes.sets import ProposalSet, parse_sets
from rliac_eval.maps import (
    MapSource,
    builtin_sources,
    check_unique,
    fields_of,
    fit_to,
    load_map,
    missing_message,
    open_inputs,
)
from rliac_eval.methods import SaliencyMethod, ready_methods
from rliac_eval.metrics.detection import DEFAULT_MAX_PROPOSALS, ProposalMetrics, ProposalScores
from rliac_eval.results import Provenance, Results
from rliac_eval.shards import Misses, Tally, read_frames, run_job, worker_dataset
from rliac_eval.stats import boxes_sample, with_frame_statistics

#: Number of proposals of the paper's headline figure (detection rate at 100).
HEADLINE_N = 100


class BoxesWarning(RliacWarning):
    """Frames without ground truth, boxes clipped to the image; the evaluation goes on."""


@dataclass(frozen=True)
class BoxJob:
    """What every shard shares (picklable).

    Attributes:
        dataset_paths: dataset and layer files.
        sets: proposal sets to score.
        generators: generator name -> instance.
        sources: map name -> where its maps come from.
        methods: instances of built-in map methods.
        reranker: the SCscore rule.
        max_proposals: largest N scored.
        cache_dir: proposal cache folder, or None.
        inputs: generator name -> {input topic or model file: content hash}.
        keep: boxes of each set and frame returned to the caller (0: none).
    """

    dataset_paths: tuple[str, ...]
    sets: tuple[ProposalSet, ...]
    generators: Mapping[str, ProposalGenerator]
    sources: Mapping[str, MapSource]
    methods: Mapping[str, SaliencyMethod]
    reranker: Reranker
    max_proposals: int
    cache_dir: str | None
    inputs: Mapping[str, Mapping[str, str]]
    keep: int

    def material(self, generator: str, name: str, stamp_ns: int) -> dict[str, Any]:
        """The cache key material of ``generator``'s proposals of frame ``name``."""
        return key_material(self.generators[generator], name, stamp_ns, self.inputs[generator])


@dataclass(frozen=True)
class BoxShard:
    """Frames for one worker."""

    job: BoxJob
    names: tuple[str, ...]
    sequential: bool = False


@dataclass
class SetState:
    """What one shard learnt about one set (summable)."""

    metrics: ProposalMetrics
    missing: Misses = field(default_factory=Misses)

    def merge(self, other: SetState) -> None:
        """Add ``other``."""
        self.metrics.merge(other.metrics)
        self.missing.merge(other.missing)


@dataclass
class BoxShardResult(Tally):
    """Per-set states of a shard, cache counts and the kept boxes of its frames."""

    states: dict[str, SetState] = field(default_factory=dict)
    generated: Counter[str] = field(default_factory=Counter)
    cached: Counter[str] = field(default_factory=Counter)
    kept: dict[str, dict[str, Proposals]] = field(default_factory=dict)

    def merge(self, other: Self) -> Self:
        """Add ``other``; returns self."""
        super().merge(other)
        for key, state in other.states.items():
            self.states[key].merge(state)
        self.generated.update(other.generated)
        self.cached.update(other.cached)
        self.kept.update(other.kept)
        return self


def rank_set(
    proposal_set: ProposalSet,
    generated: Mapping[str, Proposals],
    integral: IntegralMap | None,
    reranker: Reranker,
) -> Proposals:
    """The ranked boxes of ``proposal_set`` from its generators' proposals and its map."""
    base = generated[proposal_set.generator]
    if proposal_set.saliency is None:
        return base
    assert integral is not None
    return reranker.rerank(
        base,
        integral,
        are_segboxes=proposal_set.generator == "segboxes",
        segboxes=generated["segboxes"] if proposal_set.segboxes_first else None,
    )


def _needed_generators(job: BoxJob) -> list[str]:
    return sorted({g for s in job.sets for g in s.generators})


def _needed_maps(job: BoxJob) -> list[str]:
    return sorted({s.saliency for s in job.sets if s.saliency is not None})


def _fields(job: BoxJob, generators: Iterable[str]) -> tuple[str, ...]:
    wanted = {"gt_boxes"}
    for g in generators:
        wanted.update(job.generators[g].fields)
    sources = [job.sources[m] for m in _needed_maps(job)]
    wanted |= fields_of(sources, job.methods)
    return tuple(sorted(wanted))


def _frames(shard: BoxShard, cache: ProposalCache | None) -> Iterator[Frame]:
    """The shard's frames, decoding a generator's inputs only if some frame is not cached."""
    job = shard.job
    ds = worker_dataset(job.dataset_paths)
    to_run = []
    for g in _needed_generators(job):
        gen = job.generators[g]
        cached = cache is not None and gen.cacheable
        if not cached or any(
            not cache.path(job.material(g, n, ds.stamp_ns(n))).is_file()  # type: ignore[union-attr]
            for n in shard.names
        ):
            to_run.append(g)
    fields = _fields(job, to_run)
    yield from read_frames(job.dataset_paths, shard.names, fields, sequential=shard.sequential)


def _generate(
    job: BoxJob, name: str, frame: Frame, cache: ProposalCache | None, result: BoxShardResult
) -> Proposals:
    gen = job.generators[name]
    material = None
    if cache is not None and gen.cacheable:
        material = job.material(name, frame.name, frame.stamp_ns)
        hit = cache.get(material)
        if hit is not None:
            result.cached[name] += 1
            return hit
        if any(getattr(frame, f) is None for f in gen.fields):
            # The entry vanished since _frames looked: read the inputs now.
            ds = worker_dataset(job.dataset_paths)
            frame = ds.read(frame.name, gen.fields)
    proposals = gen.propose(frame)
    result.generated[name] += 1
    if cache is not None and material is not None:
        cache.put(material, proposals)
    return proposals


def evaluate_box_shard(
    shard: BoxShard, on_frame: Callable[[int], None] | None = None
) -> BoxShardResult:
    """Score the frames of ``shard`` for every set (runs in a worker process).

    ``on_frame(1)`` is called after each frame (in-process runs only).
    """
    job = shard.job
    result = BoxShardResult(
        states={
            s.name: SetState(ProposalMetrics(max_proposals=job.max_proposals)) for s in job.sets
        }
    )
    cache = None if job.cache_dir is None else ProposalCache(job.cache_dir)
    generators, maps = _needed_generators(job), _needed_maps(job)
    for frame in _frames(shard, cache):
        if on_frame is not None and result.frames:
            on_frame(1)
        result.frames += 1
        if frame.gt_boxes is None:
            result.no_gt.add(frame.name)
            continue
        gt = np.array([b.as_xyxy() for b in frame.gt_boxes], dtype=np.float64).reshape(-1, 4)
        generated = {g: _generate(job, g, frame, cache, result) for g in generators}
        integrals: dict[str, IntegralMap | None] = {}
        for m in maps:
            smap = load_map(job.sources[m], frame, job.methods)
            if smap is not None:
                where = f"frame {frame.name}, map {m}"
                smap = fit_to(smap, (frame.height, frame.width), where=where)
                try:
                    integrals[m] = job.reranker.prepare(smap)
                except EvaluationError as err:
                    raise EvaluationError(f"{where}: {err}") from err
            else:
                integrals[m] = None
        kept: dict[str, Proposals] = {}
        for s in job.sets:
            state = result.states[s.name]
            integral = None if s.saliency is None else integrals[s.saliency]
            if s.saliency is not None and integral is None:
                state.missing.add(frame.name)
                continue
            ranked = rank_set(s, generated, integral, job.reranker)
            state.metrics.update(ranked.boxes, gt, size=frame.size, frame=frame.name)
            if job.keep:
                kept[s.name] = ranked.take(np.arange(min(len(ranked), job.keep)))
        if job.keep:
            result.kept[frame.name] = kept
    return result


# -- the job ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SetEvaluation:
    """The outcome for one proposal set.

    Attributes:
        proposal_set: the set.
        scores: its metrics.
        frames_missing: frames skipped for want of a map.
        results: its results record (shared schema).
    """

    proposal_set: ProposalSet
    scores: ProposalScores
    frames_missing: int
    results: Results


@dataclass(frozen=True, eq=False)
class BoxRun:
    """Everything :func:`evaluate_boxes` found.

    Attributes:
        evaluations: one per set, in the order given.
        names: frames of the split, in stamp order.
        kept: frame name -> set name -> its top boxes (``keep`` of them).
        generated, cached: generator -> frames whose proposals were computed /
            read from the cache.
        dataset_paths: the files read (dataset, layers).
        dataset_name: dataset name in the results.
    """

    evaluations: tuple[SetEvaluation, ...]
    names: tuple[str, ...]
    kept: Mapping[str, Mapping[str, Proposals]]
    generated: Mapping[str, int]
    cached: Mapping[str, int]
    dataset_paths: tuple[str, ...]
    dataset_name: str


def _input_hashes(dataset: Any, generator: ProposalGenerator) -> dict[str, str]:
    """Input topic -> content hash of the file the reader takes it from (the last that has it)."""
    out: dict[str, str] = {}
    for topic in generator.input_topics():
        holders = [f for f in dataset.file_records if topic in f.topics]
        out[topic] = holders[-1].content_hash if holders else ""
    for path in generator.model_files():
        out[f"file:{path.name}"] = file_hash(path) if path.is_file() else ""
    return out


def make_generators(
    names: Iterable[str], params: Mapping[str, Mapping[str, Any]], candidates: int
) -> dict[str, ProposalGenerator]:
    """Instances of the named generators with their parameters; ``max_boxes`` = ``candidates``."""
    out: dict[str, ProposalGenerator] = {}
    for name in names:
        cls = GENERATORS.get(name)
        given = dict(params.get(name, {}))
        if "max_boxes" in {f for f in getattr(cls, "__dataclass_fields__", {})}:
            given.setdefault("max_boxes", candidates)
        out[name] = cls.create(**given)
    return out


def evaluate_boxes(
    dataset_paths: Sequence[str | os.PathLike[str]],
    sets: str | Sequence[str],
    map_sources: Sequence[MapSource] = (),
    *,
    split: str = "eval",
    allow_missing: bool = False,
    variant: str = "paper",
    candidates: int = DEFAULT_MAX_PROPOSALS,
    max_proposals: int = DEFAULT_MAX_PROPOSALS,
    generator_params: Mapping[str, Mapping[str, Any]] | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
    keep: int = DEFAULT_MAX_PROPOSALS,
    jobs: int = 1,
    scheduler: str | None = None,
    quiet: bool = True,
) -> BoxRun:
    """Score proposal sets against the ground-truth boxes of ``split``.

    Args:
        dataset_paths: the dataset's files (base and layers: segmentation,
            ground truth, saliency); layer files of map sources are added.
        sets: set names, a list or one comma-separated string (``eb,eb+isl``).
        map_sources: maps named in the sets (``-m NAME=PATH``); other map
            names must be built-in methods (bms, spectral, ...), run on the fly.
        split: ``eval`` or ``all``.
        allow_missing: score a set on the frames that have its map instead of failing.
        variant: SCscore rule, ``paper`` or ``reference``.
        candidates: proposals each generator makes a frame (EdgeBoxes re-ranked: the best N).
        max_proposals: largest N scored (>= 100, the paper's curve).
        generator_params: generator name -> its parameters (``edgeboxes``: alpha, beta, edges, ...).
        cache_dir: proposal cache folder; None = no cache.
        keep: top boxes of each set and frame returned (for the layer and the mosaic).
        jobs: worker processes (1 = this process).
        scheduler: Dask scheduler address; overrides ``jobs``.
        quiet: no progress bar (it is also off when stderr is not a TTY).

    Raises:
        EvaluationError: an unknown set, generator or map; bad parameters;
            missing maps (unless ``allow_missing``); no ground-truth boxes in the split.
    """

    if max_proposals < HEADLINE_N:
        msg = (
            f"Expected --max-proposals >= {HEADLINE_N} (the paper's curve), but got {max_proposals}"
        )
        raise EvaluationError(msg)
    if candidates < 1:
        msg = f"Expected --candidates >= 1, but got {candidates}"
        raise EvaluationError(msg)
    reranker = Reranker(variant)
    check_unique(map_sources)
    given = {s.name for s in map_sources}
    builtins = [m for m in ready_methods() if m not in given]
    names_of_sets = sets.split(",") if isinstance(sets, str) else list(sets)
    parsed = parse_sets(",".join(names_of_sets), [*given, *builtins])
    used_maps = {s.saliency for s in parsed if s.saliency is not None}
    sources = [s for s in map_sources if s.name in used_maps]
    sources += builtin_sources(m for m in builtins if m in used_maps)
    generator_names = sorted({g for s in parsed for g in s.generators})
    generators = make_generators(generator_names, generator_params or {}, candidates)
    with open_inputs(dataset_paths, sources, split=split, allow_missing=allow_missing) as opened:
        ds, files = opened.dataset, opened.files
        info = ds.info
        if schema.GT_BOXES.name not in opened.topics:
            msg = f"no {schema.GT_BOXES.name} in {files}: no ground-truth boxes to score against"
            raise EvaluationError(msg)
        for gen in generators.values():
            gen.check(set(opened.topics), files)
        inputs = {g: _input_hashes(ds, gen) for g, gen in generators.items()}
    names = opened.names
    job = BoxJob(
        dataset_paths=opened.paths,
        sets=tuple(parsed),
        generators=generators,
        sources={s.name: s for s in sources},
        methods=opened.methods,
        reranker=reranker,
        max_proposals=max_proposals,
        cache_dir=None if cache_dir is None else str(cache_dir),
        inputs=inputs,
        keep=keep,
    )
    total = run_job(
        evaluate_box_shard,
        names,
        lambda chunk, sequential: BoxShard(job, chunk, sequential=sequential),
        desc="boxes",
        jobs=jobs,
        scheduler=scheduler,
        quiet=quiet,
    )
    return _finish(job, total, names, info, split, allow_missing, candidates)


def _finish(
    job: BoxJob,
    total: BoxShardResult,
    names: tuple[str, ...],
    info: Any,
    split: str,
    allow_missing: bool,
    candidates: int,
) -> BoxRun:
    scored = total.frames - total.no_gt.count
    boxes = max((s.metrics.ground_truth for s in total.states.values()), default=0)
    if scored == 0 or boxes == 0:
        what = "no frame has" if scored == 0 else f"its {scored} annotated frames hold no"
        msg = (
            f"no ground-truth boxes in the {split} split ({len(names)} frames) of "
            f"{info.dataset_name}: {what} {schema.GT_BOXES.name}"
        )
        raise EvaluationError(msg)
    if total.no_gt:
        warnings.warn(
            f"{total.no_gt.count} frames of the {split} split have no ground-truth boxes and "
            f"were skipped (first: {total.no_gt.first()})",
            BoxesWarning,
            stacklevel=3,
        )
    out = []
    for s in job.sets:
        state = total.states[s.name]
        if state.missing and not allow_missing:
            raise EvaluationError(
                missing_message(
                    s.saliency or s.name, state.missing.count, scored, state.missing.names
                )
            )
        if state.metrics.ground_truth == 0:
            msg = f"proposal set {s.name}: no map for any of the {scored} frames with ground truth"
            raise EvaluationError(msg)
        scores = state.metrics.compute()
        params = {
            "split": split,
            "frames_in_split": len(names),
            "allow_missing": allow_missing,
            "variant": job.reranker.variant,
            "reranker": dataclasses.asdict(job.reranker),
            "candidates": candidates,
            "max_proposals": job.max_proposals,
            "set": s.describe(),
            "generators": {g: job.generators[g].get_params() for g in s.generators},
            "map": None if s.saliency is None else job.sources[s.saliency].describe(),
            "map_method": (
                job.methods[s.saliency].get_params()
                if s.saliency is not None and s.saliency in job.methods
                else None
            ),
            "ground_truth": info.ground_truth,
            "ground_truth_hash": info.ground_truth_hash,
        }
        results = boxes_results(
            scores,
            dataset=info.dataset_name,
            method=s.name,
            provenance=Provenance.of_dataset(info, parameters=params),
            frames_missing=state.missing.count,
        )
        out.append(SetEvaluation(s, scores, state.missing.count, results))
    # intervals over frames and paired comparisons (the same resampled frames for every set)
    samples = {
        e.proposal_set.name: boxes_sample(total.states[e.proposal_set.name].metrics) for e in out
    }
    records = with_frame_statistics({e.proposal_set.name: e.results for e in out}, samples)
    out = [dataclasses.replace(e, results=records[e.proposal_set.name]) for e in out]
    clipped = max((e.scores.gt_clipped for e in out), default=0)
    degenerate = max((e.scores.gt_degenerate for e in out), default=0)
    if clipped or degenerate:
        warnings.warn(
            f"{clipped} ground-truth boxes reach outside the image and were clipped to it; "
            f"{degenerate} have no area inside it and were left out",
            BoxesWarning,
            stacklevel=3,
        )
    return BoxRun(
        evaluations=tuple(out),
        names=names,
        kept=total.kept,
        generated=dict(total.generated),
        cached=dict(total.cached),
        dataset_paths=job.dataset_paths,
        dataset_name=info.dataset_name,
    )


def boxes_results(
    scores: ProposalScores,
    *,
    dataset: str,
    method: str,
    provenance: Provenance,
    frames_missing: int = 0,
) -> Results:
    """The results record of a proposal set (main metric: detection rate at 100).

    ``provenance``: :meth:`Provenance.of_dataset` of the dataset whose boxes were scored against.
    """
    n = HEADLINE_N
    metrics: dict[str, Any] = {
        "dr_100": float(scores.detection_rate[n - 1]),
        "dr_auc": float(scores.detection_rate[:n].mean()),
        "recall_0.7": float(scores.recall[n - 1]),
        "average_recall": float(scores.average_recall[n - 1]),
        "mean_frame_dr_100": float(scores.mean_frame_detection_rate[n - 1]),
        "dr_10": float(scores.detection_rate[9]),
        "mean_proposals": scores.mean_proposals,
        "frames_used": scores.frames,
        "frames_missing": frames_missing,
        "gt_boxes": scores.ground_truth,
        "gt_clipped": scores.gt_clipped,
        "gt_degenerate": scores.gt_degenerate,
        "proposals_clipped": scores.proposals_clipped,
    }
    top = len(scores.n)
    if top > n:
        metrics[f"dr_{top}"] = float(scores.detection_rate[-1])
        metrics[f"recall_0.7_{top}"] = float(scores.recall[-1])
        metrics[f"average_recall_{top}"] = float(scores.average_recall[-1])
    return Results(
        task="boxes",
        dataset=dataset,
        method=method,
        main_metric="dr_100",
        metrics=metrics,
        curves={
            "detection_rate": {
                "n": scores.n.astype(float).tolist(),
                "detection_rate": scores.detection_rate.tolist(),
                "mean_frame_detection_rate": scores.mean_frame_detection_rate.tolist(),
                "recall_0.7": scores.recall.tolist(),
                "average_recall": scores.average_recall.tolist(),
            }
        },
        provenance=provenance,
    )


__all__ = [
    "HEADLINE_N",
    "BoxJob",
    "BoxRun",
    "BoxShard",
    "BoxesWarning",
    "SetEvaluation",
    "boxes_results",
    "evaluate_box_shard",
    "evaluate_boxes",
    "make_generators",
    "rank_set",
]
