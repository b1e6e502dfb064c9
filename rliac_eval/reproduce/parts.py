"""The parts of the reproduction, each a call of the library the other commands use.

``data``: ``rliac_data.synth.generate`` + ``write_native`` (``rliac-data synth``)
and ``segment_dataset`` (``rliac-data segment``); ``isl``: ``learn_and_export``
(``rliac-eval isl``); ``saliency``: ``evaluate_saliency`` (``rliac-eval
saliency``); ``boxes``: ``evaluate_boxes`` and the proposals layer
(``rliac-eval boxes``); ``evolution``: ``evaluate_saliency`` on ISL's
checkpoint maps; ``exploration``: ``run_experiment`` (``rliac-eval
exploration``). A part writes into its folder and, last, ``part.json`` with
its key: that file is what marks it finished.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from rliac_data.errors import EvaluationError
from rliac_data.files import atomic_write_text
from rliac_eval.reproduce.plan import BOTTOM_UP, ISL_SETS, STATIC_SETS, Part, stand_in
from rliac_eval.results import Results, results_filename

STAMP = "part.json"


@dataclass(frozen=True)
class PartTask:
    """A part to run under ``root`` (what a worker receives).

    Attributes:
        part: the part.
        root: the reproduction's output folder (workers must see it).
        jobs, scheduler: for the exploration part's own runs.
    """

    part: Part
    root: str
    jobs: int = 1
    scheduler: str | None = None


def finished(part: Part, root: Path) -> dict[str, Any] | None:
    """The stored summary of ``part`` when it finished with the same key, else None."""
    path = part.folder(root) / STAMP
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return dict(stored) if stored.get("key") == part.key else None


def dataset_files(root: Path, name: str) -> list[str]:
    """The base file and the segmentation layer of stand-in ``name``."""
    folder = root / "parts" / f"data-{name}"
    return [str(folder / "dataset.mcap"), str(folder / "seg.mcap")]


def label(name: str, dataset_name: str) -> str:
    """Dataset label in the results: the paper's dataset and the stand-in's own name."""
    return f"{name} ({dataset_name})"


def stamp(results: Results, part: Part, *, dataset: str, seed: int | None, info: Any) -> Results:
    """``results`` labelled with the stand-in, the seed, the ground truth read and the part."""
    prov = replace(
        results.provenance,
        seed=seed,
        ground_truth_hash=results.provenance.ground_truth_hash or info.ground_truth_hash,
        ground_truth=results.provenance.ground_truth or info.ground_truth,
        command=f"rliac-eval reproduce (part {part.name})",
    )
    return replace(results, dataset=dataset, provenance=prov)


def _info(paths: list[str]) -> Any:
    from rliac_data.mcap.reader import open_dataset

    with open_dataset(paths) as ds:
        return ds.info


def _save(results: list[Results], folder: Path) -> list[str]:
    return [str(r.save(folder / results_filename(r))) for r in results]


# -- the parts -------------------------------------------------------------------------


def run_data(part: Part, root: Path) -> dict[str, Any]:
    """Generate the stand-in and segment it (base ``dataset.mcap`` + layer ``seg.mcap``)."""
    from rliac_data.converters import write_native
    from rliac_data.segmentation.dataset import segment_dataset
    from rliac_data.synth import generate

    s = stand_in(part.params["stand_in"]["name"])
    w, h = part.params["size"]
    folder = part.folder(root)
    base, seg = dataset_files(root, s.name)
    building = generate(s.building, frames=part.params["frames"], seed=s.seed, size=(w, h))
    write_native("mcap", building, Path(base), force=True, quiet=True)
    summary = segment_dataset(base, seg, profile=building.profile, force=True, quiet=True)
    info = _info([base, seg])
    folder.mkdir(parents=True, exist_ok=True)
    return {
        "dataset": info.dataset_name,
        "frames": info.frame_count,
        "eval_frames": len(info.eval_split),
        "profile": building.profile,
        "segmentation": summary.as_dict(),
    }


def run_isl(part: Part, root: Path) -> dict[str, Any]:
    """Learn ISL over the training frames in recorded order; the eval maps, checkpoints, model."""
    from rliac_eval.isl.run import learn_and_export

    name, seed = part.params["stand_in"], int(part.params["seed"])
    folder = part.folder(root)
    profile = json.loads((root / "parts" / f"data-{name}" / STAMP).read_text())["profile"]
    run = learn_and_export(
        dataset_files(root, name),
        folder / "maps",
        seed=seed,
        checkpoints=part.params["checkpoints"],
        save=folder / "model.npz",
        profile=profile,
        quiet=True,
    )
    return {
        "n_train": run.n_train,
        "n_eval": run.n_eval,
        "checkpoints": list(run.checkpoints),
        "mean_error_vs_segmentation": run.mean_error,
    }


def run_saliency(part: Part, root: Path) -> dict[str, Any]:
    """Pooled ROC of the bottom-up maps and the segmentation (seed None) or of ISL (a seed)."""
    from rliac_eval.maps import MapSource, builtin_sources
    from rliac_eval.saliency import evaluate_saliency

    s = stand_in(part.params["stand_in"])
    seed = part.params["seed"]
    paths = dataset_files(root, s.name)
    if seed is None:
        sources = builtin_sources([*BOTTOM_UP, "segmentation"])
    else:
        isl = root / "parts" / f"isl-{s.trained_on or s.name}-seed{seed}"
        if s.trained_on:  # a model trained on another stand-in, run on every frame here
            sources = [MapSource("isl", "builtin", params={"model": str(isl / "model.npz")})]
        else:
            sources = [MapSource("isl", "folder", isl / "maps")]
    evaluations = evaluate_saliency(paths, sources, split=s.split, quiet=True)
    info = _info(paths)
    results = [
        stamp(ev.results, part, dataset=label(s.name, info.dataset_name), seed=seed, info=info)
        for ev in evaluations
    ]
    return {
        "results": _save(results, part.folder(root)),
        "auc": {r.method: r.metrics["auc"] for r in results},
    }


def run_boxes(part: Part, root: Path) -> dict[str, Any]:
    """Detection rate of the sets without a learnt map (seed None) or re-ranked by ISL (a seed)."""
    from rliac_eval.boxes.job import evaluate_boxes
    from rliac_eval.boxes.outputs import write_layer
    from rliac_eval.maps import MapSource

    s = stand_in(part.params["stand_in"])
    seed = part.params["seed"]
    paths = dataset_files(root, s.name)
    folder = part.folder(root)
    sets: tuple[str, ...]
    sources: list[MapSource]
    if seed is None:
        sets, sources = STATIC_SETS, []
    else:
        maps = root / "parts" / f"isl-{s.name}-seed{seed}" / "maps"
        sets, sources = ISL_SETS, [MapSource("isl", "folder", maps)]
    # each part its own proposal cache: parts of one dataset may run at the same time
    run = evaluate_boxes(paths, list(sets), sources, cache_dir=folder / "cache", quiet=True)
    info = _info(paths)
    results = [
        stamp(ev.results, part, dataset=label(s.name, info.dataset_name), seed=seed, info=info)
        for ev in run.evaluations
    ]
    folder.mkdir(parents=True, exist_ok=True)
    write_layer(run, folder / "proposals.mcap")
    return {
        "results": _save(results, folder),
        "dr_auc": {r.method: r.metrics.get("dr_auc") for r in results},
    }


def run_evolution(part: Part, root: Path) -> dict[str, Any]:
    """Pooled AUC of ISL's eval maps after each checkpoint's number of training frames."""
    from rliac_eval.maps import MapSource
    from rliac_eval.saliency import evaluate_saliency

    s = stand_in(part.params["stand_in"])
    seed = int(part.params["seed"])
    isl = root / "parts" / f"isl-{s.name}-seed{seed}"
    done = json.loads((isl / STAMP).read_text())
    folders = [(int(n), isl / "maps" / f"checkpoint_{n}") for n in done["checkpoints"]]
    folders.append((int(done["n_train"]), isl / "maps"))
    points = []
    for n, folder in folders:
        [ev] = evaluate_saliency(
            dataset_files(root, s.name), [MapSource("isl", "folder", folder)], quiet=True
        )
        points.append([n, float(ev.scores.auc)])
    return {"seed": seed, "points": points, "maps": [str(f) for _, f in folders]}


def run_exploration(part: Part, root: Path, *, jobs: int, scheduler: str | None) -> dict[str, Any]:
    """The exploration strategies on a generated corridor building (resumes its own runs)."""
    from rliac_eval.exploration.experiment import ExperimentOptions, run_experiment

    p = part.params
    options = ExperimentOptions(
        env=p["building"],
        out=part.folder(root),
        strategies=tuple(p["strategies"]),
        runs=int(p["runs"]),
        steps=int(p["steps"]),
        seed=0,
        jobs=jobs,
        scheduler=scheduler,
        frames=None if p["frames"] is None else int(p["frames"]),
        size=(int(p["size"][0]), int(p["size"][1])),
        learner_params=dict(p["learner_params"]),
        samples_per_frame=int(p["samples_per_frame"]),
        # the part owns its folder: runs of an older environment (e.g. a building the
        # generator now makes differently) are deleted, runs of this one still resume
        force=True,
        quiet=True,
    )
    rep = run_experiment(options)
    results = sorted(str(f) for f in part.folder(root).glob("exploration-*.json"))
    return {"results": results, "table": rep.table}


RUNNERS = {
    "data": run_data,
    "isl": run_isl,
    "saliency": run_saliency,
    "boxes": run_boxes,
    "evolution": run_evolution,
}


def run_part(task: PartTask) -> dict[str, Any]:
    """Run ``task.part`` unless it finished with the same key; write its stamp last (worker entry)."""
    root = Path(task.root)
    part = task.part
    stored = finished(part, root)
    if stored is not None:
        return {**stored, "reused": True}
    missing = [p.name for p in part.needs if finished(p, root) is None]
    if missing:
        msg = f"part {part.name}: the parts it reads are not finished ({', '.join(missing)})"
        raise EvaluationError(msg)
    folder = part.folder(root)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / STAMP).unlink(missing_ok=True)
    t0 = time.perf_counter()
    if part.kind == "exploration":
        summary = run_exploration(part, root, jobs=task.jobs, scheduler=task.scheduler)
    else:
        summary = RUNNERS[part.kind](part, root)
    out = {**part.as_dict(), **summary, "seconds": round(time.perf_counter() - t0, 2)}
    atomic_write_text(folder / STAMP, json.dumps(out, indent=1, default=str))
    return {**out, "reused": False}


__all__ = ["STAMP", "PartTask", "dataset_files", "finished", "label", "run_part", "stamp"]
