"""Inputs of the report tests: a small real pipeline and exploration results."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np

from rliac_eval.results import Provenance, Results, results_filename


@dataclass(frozen=True)
class Pipeline:
    """What the report reads: results folder, dataset files, a map folder."""

    results: Path
    base: Path
    seg: Path
    maps: Path
    proposals: Path


def exploration_results(folder: Path, *, seed: int = 0) -> list[Path]:
    """Two strategies' exploration results (the shape runner.report writes), 3 runs each."""
    t = np.linspace(0.0, 500.0, 51)
    out = []
    for k, name in enumerate(("rliac", "random")):
        mean = 0.9 - (0.4 - 0.1 * k) * (1 - np.exp(-t / 150.0))
        r = Results(
            task="exploration",
            dataset="synthetic-short-corridor",
            method=name,
            metrics={
                "runs": 3,
                "auc_mean": float(mean.mean()),
                "auc_std": 0.01 + 0.01 * k,
                "final_error": float(mean[-1]),
                "share_corridor": 0.2 + 0.2 * k,
                "share_desk_1": 0.8 - 0.2 * k,
            },
            curves={"error": {"time_s": t.tolist(), "mean": mean.tolist(), "std": [0.03] * len(t)}},
            provenance=Provenance(
                dataset_content_hash="e" * 64, seed=seed, parameters={"reference": "ground-truth"}
            ),
            main_metric="auc_mean",
            higher_is_better=False,
        )
        out.append(r.save(folder / f"exploration-{name}.json"))
    return out


def build_pipeline(root: Path) -> Pipeline:
    """Room of 40 frames at 160x120: segmentation, BMS maps saved as 'isl', saliency, boxes."""
    from rliac_data.converters import write_native
    from rliac_data.mcap.reader import open_dataset
    from rliac_data.segmentation.dataset import segment_dataset
    from rliac_data.synth import generate
    from rliac_eval.boxes.job import evaluate_boxes
    from rliac_eval.boxes.outputs import write_layer
    from rliac_eval.maps import MapSource, builtin_sources, map_path
    from rliac_eval.methods import get_method
    from rliac_eval.saliency import evaluate_saliency

    base, seg, maps = root / "room.mcap", root / "room.seg.mcap", root / "maps"
    building = generate("room", frames=40, seed=0, size=(160, 120))
    write_native("mcap", building, base, force=True, quiet=True)
    segment_dataset(base, seg, profile="tabletop", force=True, quiet=True)
    bms = get_method("bms")
    with open_dataset([base, seg]) as ds:
        info = ds.info
        for name in ds.eval_split:
            smap = np.asarray(bms.predict(ds.read(name, ("rgb",))))
            path = map_path(maps, name)
            path.parent.mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(path), np.round(np.clip(smap, 0, 1) * 255).astype(np.uint8))
    results = root / "results"
    results.mkdir()
    paths = [str(base), str(seg)]
    sources = [MapSource("isl", "folder", maps), *builtin_sources(["spectral", "segmentation"])]
    for seed in (0, 1):  # the same maps scored twice, as two seeds of one method
        for ev in evaluate_saliency(paths, sources):
            r = replace(ev.results, provenance=replace(ev.results.provenance, seed=seed))
            r.save(results / f"s{seed}-{results_filename(r)}")
    run = evaluate_boxes(paths, ["eb", "eb+isl", "eb+isl+sb"], [MapSource("isl", "folder", maps)])
    for ev in run.evaluations:
        ev.results.save(results / results_filename(ev.results))
    proposals = write_layer(run, root / "proposals.mcap")
    assert proposals is not None
    exploration_results(results)
    assert info.eval_split
    return Pipeline(results, base, seg, maps, proposals)
