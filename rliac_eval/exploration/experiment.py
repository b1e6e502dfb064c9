"""One exploration experiment end to end: environment, pixel cache, runs, report.

This is what ``rliac-eval exploration`` calls. The environment is a dataset
path or the name of an artificial building (``short-corridor``,
``long-corridor``, ``office``), generated once into the output folder with
the layout's own frame counts (PAPER.md 9: about 1050, 2780 and 4000 frames)
unless ``frames`` says otherwise. Features come
from the ISL feature extractors (``make3d`` by default), the training signal
from the dataset's segmentation layer or, when it has none, from the depth
segmentation of :mod:`rliac_data.segmentation` run here (one plane tracker
per sequence).
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.errors import EvaluationError, RliacWarning
from rliac_data.files import atomic_write_text, code_hash, file_hash
from rliac_data.frame import Frame
from rliac_data.schema import SEG_MASK
from rliac_eval.exploration.environment import Environment, environment_from_dataset
from rliac_eval.exploration.learners import LearnerSpec
from rliac_eval.exploration.logs import read_reference_log
from rliac_eval.exploration.pixels import (
    FeatureFn,
    PixelCache,
    SegmentFn,
    build_pixel_cache,
    cache_key,
)
from rliac_eval.exploration.runner import (
    PIXELS_FILE,
    ExperimentReport,
    claim_output,
    execute,
    make_specs,
    prepare_output,
    report,
)
from rliac_eval.exploration.simulator import CostModel, StepRecord

#: Bumped whenever the content of a pixel cache changes for the same inputs.
CACHE_VERSION = 3
#: The code that makes a pixel cache: this module (its feature and segmenter
#: wrappers), the cache's builder, the features, superpixels and reference grid,
#: and the depth segmentation of frames segmented here (part of the cache's key).
PIXEL_CODE_MODULES = (
    "rliac_eval.exploration.experiment",
    "rliac_eval.exploration.pixels",
    "rliac_eval.isl.features",
    "rliac_eval.isl.superpixels",
    "rliac_eval.isl.learner",
    "rliac_data.segmentation",
)
#: Artificial buildings generated on the fly (the office is the ENSTA-like robot tour).
GENERATED = ("short-corridor", "long-corridor", "office")


@dataclass(frozen=True)
class ExperimentOptions:
    """Everything ``rliac-eval exploration`` can set (see its ``--help``)."""

    env: str
    out: Path
    strategies: tuple[str, ...] = ("rliac", "uniform", "schmidhuber", "random")
    runs: int = 10
    steps: int = 3000
    seed: int = 0
    jobs: int = 1
    scheduler: str | None = None
    variant: str = "paper"
    cost_model: str = "fixed"
    log_format: str = "csv"
    import_logs: tuple[Path, ...] = ()
    frames: int | None = None  # a generated building's own (its layout's frame counts)
    size: tuple[int, int] = (160, 120)
    learner: str = "isl"
    learner_params: dict[str, Any] = field(default_factory=dict)
    features: str = "make3d"
    weights: Path | None = None
    segmentation: Path | None = None
    ground_truth: Path | None = None
    build_regions: bool = False
    holdout_seed: int = 0
    force: bool = False
    samples_per_frame: int = 500
    max_pixels: int = 1000
    eval_every: int = 1
    eval_pixels: int = 300
    evaluation: str = "forward"
    target_error: float | None = None
    proto_size_m: float = 5.0
    planner: str = "episodes"
    random_jumps: bool = True
    score_empty_frames: bool = False
    empty_share: float = 0.0  # a generated building's share of emptied rooms (beyond the paper)
    quiet: bool = False


def generated_dataset(
    building: str,
    out_dir: Path,
    *,
    frames: int | None,
    size: tuple[int, int],
    seed: int,
    quiet: bool,
    announce: Callable[[str], None] | None = None,
    empty_share: float = 0.0,
) -> Path:
    """The MCAP of an artificial building, generated into ``out_dir`` unless already there.

    Args:
        frames: total frames, None for the building's own (its layout's counts:
            the paper's sizes, see docs/synth.md).
        announce: told the expected size and time before a long generation.
        empty_share: share of the rooms made empty (:func:`rliac_data.synth.generate`);
            a nonzero share is in the file's name and its key.
    """
    from rliac_data.converters import write_native
    from rliac_data.synth import generate

    # the plan only: cheap
    b = generate(building, frames=frames, seed=seed, size=size, empty_share=empty_share)
    frames = b.frame_count
    empty = f"-e{round(100 * empty_share)}" if empty_share else ""
    path = out_dir / f"{building}-f{frames}-s{seed}-{size[0]}x{size[1]}{empty}.mcap"
    extra = {"empty_share": float(empty_share)} if empty_share else {}
    key = _generated_key(building, frames=frames, size=size, seed=seed, made="mcap", **extra)
    if not _made_with(key, path):
        out_dir.mkdir(parents=True, exist_ok=True)
        _key_path(path).unlink(missing_ok=True)
        _announce(announce, building, frames, size, "mcap")
        write_native("mcap", b, path, force=True, quiet=quiet)
        _stamp(key, path)
    return path


def _announce(
    announce: Callable[[str], None] | None,
    building: str,
    frames: int,
    size: tuple[int, int],
    fmt: str,
) -> None:
    """Say what generating (and segmenting, featurising) a building will cost, when it is long."""
    from rliac_data.cli.synth import announcement

    text = announcement(fmt, frames, size, with_pixel_cache=True)
    if announce is not None and text:
        announce(f"{building}: {text}")


def _generated_key(building: str, **params: Any) -> dict[str, Any]:
    """What makes a generated file: the building, its parameters and the generator's code."""
    from rliac_data.synth import DEFAULT_STYLE, generator_fingerprint

    return {
        "building": building,
        "style": DEFAULT_STYLE,
        "generator": generator_fingerprint(),
        **{k: list(v) if isinstance(v, tuple) else v for k, v in params.items()},
    }


def _key_path(path: Path) -> Path:
    return path.with_name(path.name + ".key")


def _made_with(key: dict[str, Any], *paths: Path) -> bool:
    """Whether ``paths`` exist and were made with ``key`` (their ``.key`` file says so).

    A file generated by another version of the generator (another look,
    another renderer) is made again, never reused.
    """
    try:
        stored = json.loads(_key_path(paths[0]).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return stored == key and all(p.exists() for p in paths)


def _stamp(key: dict[str, Any], path: Path) -> None:
    """Record what made ``path`` (written last: a file without it is made again)."""
    atomic_write_text(_key_path(path), json.dumps(key, sort_keys=True) + "\n")


def recorded_dataset(
    building: str,
    out_dir: Path,
    *,
    frames: int | None,
    size: tuple[int, int],
    seed: int,
    quiet: bool,
) -> tuple[Path, Path]:
    """An artificial building as a real robot recording would reach the benchmark.

    The building is written as an ENSTA-style ROS 1 bag, converted (the bag
    holds images, depth, poses and the map: no region layout, no area, no
    ground truth), and the generator's exact ground truth, left beside the
    bag as an annotation file, is committed as a ground-truth layer: the
    door a person's annotations take. Made once into ``out_dir``.

    Returns:
        (the converted dataset, its ground-truth layer).
    """
    from rliac_data.annotations.commit import commit
    from rliac_data.annotations.truth import sidecar_path
    from rliac_data.converters import write_native
    from rliac_data.converters.run import run_conversion
    from rliac_data.synth import generate

    count = "layout" if frames is None else str(frames)
    stem = f"{building}-f{count}-s{seed}-{size[0]}x{size[1]}"
    base, layer = out_dir / f"{stem}.bag.mcap", out_dir / f"{stem}.gt.mcap"
    key = _generated_key(building, frames=frames, size=size, seed=seed, made="ensta bag")
    if _made_with(key, base, layer):
        return base, layer
    _key_path(base).unlink(missing_ok=True)
    bag_dir = out_dir / f"{stem}-bag"
    b = generate(building, frames=frames, seed=seed, size=size)
    native = write_native("ensta-rosbag", b, bag_dir, force=True, quiet=quiet)
    run_conversion(native.path, base, source_format="ensta", force=True)
    commit(sidecar_path(native.path), base, layer, force=True, quiet=quiet)
    _stamp(key, base)
    return base, layer


def isl_features(name: str = "make3d", **params: Any) -> FeatureFn:
    """Feature function of an ISL extractor: frame -> hxwxD float32.

    ``cnn`` without ``weights`` keeps the network's random initialisation:
    the extractor warns (:class:`~rliac_data.errors.RliacWarning`) and the
    pixel cache records the warning, so the results say so too.
    """
    from rliac_eval.isl.features import get_features

    extractor = get_features(name, **params)

    def features(frame: Frame) -> np.ndarray:
        return np.asarray(extractor.extract(frame.need("rgb")).values, dtype=np.float32)

    return features


def depth_segmenter(camera: Any, profile: str) -> SegmentFn:
    """Segmentation of frames lacking a layer: one plane tracker per sequence (name prefix).

    Args:
        camera: intrinsics of the depth images.
        profile: segmentation profile (``floor`` or ``tabletop``; see
            :func:`rliac_data.segmentation.dataset.choose_profile`).
    """
    from rliac_data.segmentation import SegmentationParams, SequenceSegmenter

    seg = SequenceSegmenter(camera, SegmentationParams.profile(profile))

    def segment(frame: Frame) -> np.ndarray:
        return np.asarray(seg(frame).mask)

    return segment


def dataset_paths(
    options: ExperimentOptions, announce: Callable[[str], None] | None = None
) -> list[Path]:
    """The dataset file(s) of the experiment (generating a building if asked).

    ``announce`` is told the expected cost before a long generation.
    """
    if options.env in GENERATED:
        base = generated_dataset(
            options.env,
            options.out,
            frames=options.frames,
            size=options.size,
            seed=options.seed,
            quiet=options.quiet,
            announce=announce,
            empty_share=options.empty_share,
        )
    else:
        base = Path(options.env)
        if not base.exists():
            msg = f"{base}: no such dataset; expected a .mcap file or one of {', '.join(GENERATED)}"
            raise EvaluationError(msg)
    layers = [p for p in (options.ground_truth, options.segmentation) if p is not None]
    for p in layers:
        if not p.exists():
            msg = f"{p}: no such layer file"
            raise EvaluationError(msg)
    return [base, *layers]


def pixel_cache_key(paths: Sequence[Path], env: Environment, options: ExperimentOptions) -> str:
    """What a pixel cache depends on: reused only when all of it is the same.

    The environment's fingerprint, every input file's content hash (the
    segmentation and ground-truth layers included), the segmentation profile
    of frames segmented here, the features and their weights file, the
    cells kept per frame, the seed, and the source of the code that makes
    the cache (:data:`PIXEL_CODE_MODULES`).
    """
    from rliac_data.mcap.reader import open_dataset
    from rliac_data.segmentation.dataset import choose_profile

    with open_dataset([str(p) for p in paths]) as ds:
        hashes = [f.content_hash for f in ds.file_records]
        profile = choose_profile(None, ds.info.segmentation_profile)
    weights = file_hash(options.weights) if options.weights is not None else "no weights"
    return cache_key(
        f"v{CACHE_VERSION}",
        env.fingerprint,
        "+".join(hashes),
        profile,
        options.features,
        weights,
        str(options.max_pixels),
        str(options.seed),
        code_hash(*PIXEL_CODE_MODULES),
    )


def pixel_cache(
    paths: Sequence[Path],
    env: Environment,
    options: ExperimentOptions,
    on_frame: Callable[[int], None] | None = None,
) -> PixelCache:
    """The experiment's pixel cache: read from ``out/pixels.npz`` when its key matches.

    The key (:func:`pixel_cache_key`) is in ``out/pixels.key`` and in
    :attr:`PixelCache.key`; the warnings of its computation are raised again
    when it is reused.
    """
    from rliac_data.mcap.reader import open_dataset
    from rliac_data.segmentation.dataset import choose_profile

    key = pixel_cache_key(paths, env, options)
    path = options.out / PIXELS_FILE
    stamp = options.out / "pixels.key"
    if path.exists() and stamp.exists() and stamp.read_text() == key:
        cached = replace(PixelCache.load(path), key=key)
        for text in cached.warnings:  # said again: the inputs have not changed
            warnings.warn(text, RliacWarning, stacklevel=2)
        return cached
    ds = open_dataset([str(p) for p in paths])
    ds.need_metric_depth(
        "the exploration's on-the-fly segmentation",
        unless_topic=SEG_MASK.name,
        error=EvaluationError,
    )
    fields = ("rgb", "depth_mm", "pose_map_camera", "gt_saliency", "segmentation")

    def frames() -> Iterator[Frame]:
        yield from ds.iter_frames(fields=fields)

    params = {"weights": str(options.weights)} if options.weights is not None else {}
    cache = build_pixel_cache(
        frames,
        [env.frame_names[i] for i in env.eval_frames],
        feature_fn=isl_features(options.features, **params),
        segment_fn=depth_segmenter(ds.camera, choose_profile(None, ds.info.segmentation_profile)),
        feature_name=options.features,
        max_pixels=options.max_pixels,
        seed=options.seed,
        reference=env.reference,
        on_frame=on_frame,
    )
    cache = replace(cache, key=key)
    options.out.mkdir(parents=True, exist_ok=True)
    cache.save(path)
    atomic_write_text(stamp, key)
    return cache


def imported_runs(paths: Sequence[Path]) -> dict[str, list[tuple[StepRecord, ...]]]:
    """Reference logs as extra curves, one per file (named ``log:<stem>``)."""
    return {f"log:{Path(p).stem}": [read_reference_log(Path(p))] for p in paths}


def run_experiment(
    options: ExperimentOptions,
    *,
    on_stage: Callable[[str], None] | None = None,
    on_frame: Callable[[int], None] | None = None,
    on_run: Callable[[dict[str, Any]], None] | None = None,
    on_notice: Callable[[str], None] | None = None,
) -> ExperimentReport:
    """Prepare, run (resumably) and report one experiment.

    Args:
        options: the experiment.
        on_stage: called with a short description of each stage.
        on_frame: called per frame while the pixel cache is computed.
        on_run: called with each finished run's summary.
        on_notice: told the expected size and time before a long generation
            (default: ``on_stage``).
    """
    stage = on_stage or (lambda _text: None)
    if options.jobs > 1 and options.scheduler:
        msg = "Give either --jobs or --scheduler, not both"
        raise EvaluationError(msg)
    options.out.mkdir(parents=True, exist_ok=True)
    if not options.strategies:
        msg = "Expected at least one --strategy"
        raise EvaluationError(msg)
    stage("dataset")
    paths = dataset_paths(options, announce=on_notice or stage)
    stage("environment")
    env = environment_from_dataset(
        paths,
        proto_size_m=options.proto_size_m,
        use_layout=not options.build_regions,
        holdout_seed=options.holdout_seed,
    )
    # Before anything is written: --out may hold the runs of another environment.
    claim_output(options.out, env, force=options.force)
    stage("pixel cache")
    pixels = pixel_cache(paths, env, options, on_frame)
    prepare_output(options.out, env)  # pixel_cache() wrote out/pixels.npz
    learner_params = dict(options.learner_params)
    if options.learner == "isl":
        learner_params = {"variant": options.variant, **learner_params}
    specs = make_specs(
        options.strategies,
        runs=options.runs,
        seed=options.seed,
        environment=env.fingerprint,
        pixels=pixels.key,
        learner=LearnerSpec(options.learner, learner_params),
        costs=CostModel(),
        log_format=options.log_format,
        steps=options.steps,
        variant=options.variant,
        cost_model=options.cost_model,
        samples_per_frame=options.samples_per_frame,
        eval_every=options.eval_every,
        eval_pixels=options.eval_pixels,
        evaluation=options.evaluation,
        planner=options.planner,
        random_jumps=options.random_jumps,
        score_empty_frames=options.score_empty_frames,
    )
    stage(f"{len(specs)} runs")
    summaries = execute(
        specs, options.out, jobs=options.jobs, scheduler=options.scheduler, on_done=on_run
    )
    stage("report")
    provenance = {
        "dataset": [str(p) for p in paths],
        "parameters": json.loads(json.dumps(asdict(options), default=str)),
        "seed": options.seed,
        "pixel_cache_key": pixels.key,
        "features": {
            "name": options.features,
            "weights": str(options.weights) if options.weights is not None else None,
        },
    }
    return report(
        options.out,
        env,
        specs,
        summaries,
        imported=imported_runs(options.import_logs),
        target_error=options.target_error,
        provenance=provenance,
        warnings=pixels.warnings,
    )


__all__ = [
    "GENERATED",
    "ExperimentOptions",
    "dataset_paths",
    "depth_segmenter",
    "generated_dataset",
    "imported_runs",
    "isl_features",
    "pixel_cache",
    "pixel_cache_key",
    "recorded_dataset",
    "run_experiment",
]
