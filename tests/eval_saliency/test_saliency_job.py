"""The saliency evaluation job on a real MCAP dataset, against sklearn on the same pixels."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import cv2
import numpy as np
import pytest
from eval_saliency.saliency_fixtures import EVAL, write_maps
from sklearn.metrics import roc_auc_score

from rliac_data.errors import EvaluationError
from rliac_data.frame import Frame
from rliac_data.mcap.reader import open_dataset
from rliac_data.mcap.writer import DatasetWriter
from rliac_eval.maps import (
    MapSource,
    builtin_sources,
    fit_to,
    map_path,
    parse_method_spec,
    read_map_png,
)
from rliac_eval.results import load_results
from rliac_eval.saliency import (
    SaliencyWarning,
    evaluate_saliency,
    gt_labels,
    predict_maps,
    thin_curve,
    write_outputs,
)
from rliac_eval.shards import SHOW_MISSING, Misses, Tally, shard_names
from rliac_eval.stats import FrameSample


def _reference_auc(frames: list[Frame], folder: Path, names: tuple[str, ...]) -> float:
    scores, labels = [], []
    for f in frames:
        if f.name not in names:
            continue
        smap = cv2.imread(str(folder / (f.name + ".png")), cv2.IMREAD_UNCHANGED)
        assert f.gt_saliency is not None
        keep = f.gt_saliency != 128
        scores.append(smap[keep].astype(float))
        labels.append(f.gt_saliency[keep] == 255)
    return float(roc_auc_score(np.concatenate(labels), np.concatenate(scores)))


def test_folder_maps_pooled_auc_equals_sklearn(
    dataset: tuple[Path, list[Frame]], tmp_path: Path
) -> None:
    path, frames = dataset
    write_maps(tmp_path / "maps", frames)
    [ev] = evaluate_saliency([path], [parse_method_spec(f"noisy={tmp_path / 'maps'}")])
    assert ev.frames_used == len(EVAL)
    assert abs(ev.scores.auc - _reference_auc(frames, tmp_path / "maps", EVAL)) < 1e-9
    [ev_all] = evaluate_saliency(
        [path], [MapSource("noisy", "folder", tmp_path / "maps")], split="all"
    )
    names = tuple(f.name for f in frames)
    assert abs(ev_all.scores.auc - _reference_auc(frames, tmp_path / "maps", names)) < 1e-9


def test_process_pool_and_shards_give_the_same_result(
    dataset: tuple[Path, list[Frame]], tmp_path: Path
) -> None:
    path, frames = dataset
    write_maps(tmp_path / "maps", frames)
    source = MapSource("noisy", "folder", tmp_path / "maps")
    [one] = evaluate_saliency([path], [source], split="all")
    [two] = evaluate_saliency([path], [source], split="all", jobs=2)
    assert one.scores.auc == two.scores.auc
    assert one.scores.mean_frame_auc == pytest.approx(two.scores.mean_frame_auc, abs=1e-12)
    np.testing.assert_array_equal(one.scores.roc.tpr, two.scores.roc.tpr)


def test_dask_local_cluster(dataset: tuple[Path, list[Frame]], tmp_path: Path) -> None:
    from distributed import LocalCluster

    path, frames = dataset
    write_maps(tmp_path / "maps", frames)
    source = MapSource("noisy", "folder", tmp_path / "maps")
    [local] = evaluate_saliency([path], [source])
    with LocalCluster(
        n_workers=1, processes=True, threads_per_worker=1, dashboard_address=":0"
    ) as cluster:
        [remote] = evaluate_saliency([path], [source], scheduler=cluster.scheduler_address)
        # predict runs on the same executor: the cluster writes the maps this process would.
        address = cluster.scheduler_address
        assert predict_maps([path], "bms", tmp_path / "far", scheduler=address) == len(EVAL)
    assert remote.scores.auc == local.scores.auc
    assert remote.frames_used == local.frames_used
    assert predict_maps([path], "bms", tmp_path / "near") == len(EVAL)
    far = sorted(p.relative_to(tmp_path / "far") for p in (tmp_path / "far").rglob("*.png"))
    near = sorted(p.relative_to(tmp_path / "near") for p in (tmp_path / "near").rglob("*.png"))
    assert far == near and len(far) == len(EVAL)
    for rel in far:
        np.testing.assert_array_equal(
            read_map_png(tmp_path / "far" / rel), read_map_png(tmp_path / "near" / rel)
        )


def test_layer_maps_and_builtins(dataset: tuple[Path, list[Frame]], tmp_path: Path) -> None:
    path, frames = dataset
    layer = tmp_path / "sal.mcap"
    with open_dataset(path) as ds, DatasetWriter.layer(layer, source=ds, layer_name="s") as w:
        for f in frames:
            assert f.gt_saliency is not None
            w.write_layer(f.name, f.stamp_ns, saliency={"oracle": f.gt_saliency.copy()})
    sources = [parse_method_spec(f"oracle={layer}"), *builtin_sources(["bms", "segmentation"])]
    # No floor in these frames: the segmentation finds nothing salient.
    with pytest.warns(SaliencyWarning, match="segmentation: constant map on 4 frames"):
        evs = evaluate_saliency([path], sources)
    by_name = {ev.source.name: ev for ev in evs}
    assert by_name["oracle"].scores.auc == pytest.approx(1.0)
    assert by_name["oracle"].scores.mae == pytest.approx(0.0)
    assert by_name["bms"].scores.auc > 0.8
    assert by_name["bms"].results.provenance.parameters["method"]["step"] == 8
    assert 0.0 <= by_name["segmentation"].scores.auc <= 1.0
    # The same layer named without a path, once the layer file is opened with the dataset.
    [again] = evaluate_saliency([path, layer], [parse_method_spec("oracle")])
    assert again.scores.auc == pytest.approx(1.0)


def test_missing_maps_error_or_allowed(dataset: tuple[Path, list[Frame]], tmp_path: Path) -> None:
    path, frames = dataset
    write_maps(tmp_path / "maps", frames)
    (tmp_path / "maps" / "room" / "room_2.png").unlink()
    source = MapSource("noisy", "folder", tmp_path / "maps")
    with pytest.raises(EvaluationError, match=r"1 of 4 eval frames \(first: room/room_2\)"):
        evaluate_saliency([path], [source])
    [ev] = evaluate_saliency([path], [source], allow_missing=True)
    assert ev.frames_missing == 1
    assert ev.frames_used == 3
    assert ev.results.metrics["frames_missing"] == 1


def test_bad_maps(dataset: tuple[Path, list[Frame]], tmp_path: Path) -> None:
    path, frames = dataset
    folder = tmp_path / "maps"
    write_maps(folder, frames)
    # A half-size map is resized; a map of another aspect ratio is an error.
    cv2.imwrite(str(folder / "room" / "room_1.png"), np.full((60, 80), 7, np.uint8))
    source = MapSource("m", "folder", folder)
    with pytest.warns(SaliencyWarning, match="constant map on 1 frames"):
        evaluate_saliency([path], [source])
    cv2.imwrite(str(folder / "room" / "room_1.png"), np.zeros((120, 120), np.uint8))
    with pytest.raises(EvaluationError, match=r"frame room/room_1.*120x120.*160x120"):
        evaluate_saliency([path], [source])
    with pytest.raises(EvaluationError, match="NaN"):
        fit_to(np.full((4, 4), np.nan, np.float32), (4, 4), where="frame x")


def test_16_bit_maps_resized_linear(dataset: tuple[Path, list[Frame]], tmp_path: Path) -> None:
    path, frames = dataset
    folder = tmp_path / "maps16"
    for f in frames:
        assert f.gt_saliency is not None
        smap = cv2.resize((f.gt_saliency == 255).astype(np.uint16) * 65535, (320, 240))
        p = folder / (f.name + ".png")
        p.parent.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(p), smap)
    [ev] = evaluate_saliency([path], [MapSource("big", "folder", folder)])
    assert ev.scores.auc > 0.99


def test_annotations_file_replaces_ground_truth(
    dataset: tuple[Path, list[Frame]], tmp_path: Path
) -> None:
    path, frames = dataset
    write_maps(tmp_path / "maps", frames)
    masks = {}
    for f in frames[:3]:
        assert f.gt_saliency is not None
        png = tmp_path / "gt" / f"{f.name.replace('/', '_')}.png"
        png.parent.mkdir(exist_ok=True)
        cv2.imwrite(str(png), 255 - f.gt_saliency)  # inverted: AUC flips
        masks[f.name] = str(png.relative_to(tmp_path))
    ann = tmp_path / "ann.json"
    ann.write_text(json.dumps({"masks": masks}))
    source = MapSource("noisy", "folder", tmp_path / "maps")
    [ev] = evaluate_saliency([path], [source], split="all", annotations=ann)
    assert ev.frames_used == 3
    assert ev.scores.auc < 0.2
    # the truth scored against is the annotations file: its hash changes with any mask
    prov = ev.results.provenance
    assert prov.ground_truth == "annotations" and len(prov.ground_truth_hash) == 64
    png = tmp_path / "gt" / f"{frames[0].name.replace('/', '_')}.png"
    cv2.imwrite(str(png), frames[0].gt_saliency)
    [again] = evaluate_saliency([path], [source], split="all", annotations=ann)
    assert again.results.provenance.ground_truth_hash != prov.ground_truth_hash


def test_outputs_on_disk(dataset: tuple[Path, list[Frame]], tmp_path: Path) -> None:
    path, frames = dataset
    write_maps(tmp_path / "maps", frames)
    evs = evaluate_saliency(
        [path],
        [MapSource("noisy", "folder", tmp_path / "maps"), *builtin_sources(["spectral"])],
    )
    out = tmp_path / "out"
    write_outputs(evs, out)
    assert (out / "roc.png").stat().st_size > 1000
    csv = (out / "roc.csv").read_text().splitlines()
    assert csv[0] == "method,fpr,tpr,threshold"
    res = load_results(out / "saliency_boxes_noisy.json")
    assert res.task == "saliency" and res.method == "noisy" and res.dataset == "boxes"
    assert res.metrics["auc"] == pytest.approx(evs[0].scores.auc)
    with open_dataset(path) as ds:
        assert res.provenance.dataset_content_hash == ds.info.content_hash
    fpr, tpr = np.array(res.curves["roc"]["fpr"]), np.array(res.curves["roc"]["tpr"])
    assert np.trapezoid(tpr, fpr) == pytest.approx(evs[0].scores.auc, abs=1e-12)


def test_predict_then_evaluate(dataset: tuple[Path, list[Frame]], tmp_path: Path) -> None:
    path, _ = dataset
    out = tmp_path / "pred"
    assert predict_maps([path], "bms", out) == len(EVAL)
    assert (out / "room" / "room_1.png").is_file()
    [direct] = evaluate_saliency([path], builtin_sources(["bms"]))
    [files] = evaluate_saliency([path], [MapSource("bms", "folder", out)])
    # The PNGs are 8-bit, the direct maps 16-bit quantised: nearly the same AUC.
    assert files.scores.auc == pytest.approx(direct.scores.auc, abs=2e-3)
    assert predict_maps([path], "spectral", tmp_path / "p2", split="all", jobs=2) == 6


def test_tally_merge_keeps_counts_and_first_names() -> None:
    a, b = Tally(frames=3), Tally(frames=4)
    for k in range(4):
        a.no_gt.add(f"a{k}")
    for k in range(3):
        b.no_gt.add(f"b{k}")
    assert a.merge(b) is a
    assert (a.frames, a.no_gt.count) == (7, 7)
    assert a.no_gt.names == ["a0", "a1", "a2", "a3", "b0"][:SHOW_MISSING]
    assert a.no_gt.first() == ", ".join(a.no_gt.names) and bool(a.no_gt) and not Misses()


def test_helpers() -> None:
    gt = np.array([[0, 1, 127, 128, 129, 255]], np.uint8)
    np.testing.assert_array_equal(gt_labels(gt), [[0, 0, 0, 2, 1, 1]])
    assert shard_names(list("abcde"), 2) == [("a", "b"), ("c", "d", "e")]
    assert shard_names(list("ab"), 8) == [("a",), ("b",)]
    with pytest.raises(EvaluationError, match="cannot be a file name"):
        map_path(Path("x"), "../etc")
    assert map_path(Path("x"), "a/b") == Path("x/a/b.png")
    x = np.array([0.0, 0.5, 1.0, 1.0])
    y = np.array([0.0, 0.5, 1.0, 1.0])
    np.testing.assert_array_equal(thin_curve(x, y), [0, 3])
    with pytest.raises(EvaluationError, match="neither a folder"):
        parse_method_spec("a=/no/such/path")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert parse_method_spec("isl").kind == "layer"


def test_results_carry_frame_intervals_and_paired_comparisons(
    dataset: tuple[Path, list[Frame]], tmp_path: Path
) -> None:
    path, frames = dataset
    write_maps(tmp_path / "good", frames, noise=30.0)
    write_maps(tmp_path / "poor", frames, noise=90.0, seed=2)
    (tmp_path / "poor" / "room" / "room_2.png").unlink()
    sources = [
        MapSource("good", "folder", tmp_path / "good"),
        MapSource("poor", "folder", tmp_path / "poor"),
    ]
    good, poor = evaluate_saliency([path], sources, allow_missing=True)
    iv = good.results.intervals["auc"]
    assert iv["n"] == len(EVAL) and iv["resamples"] == 1000 and iv["unit"] == "frame"
    assert iv["low"] <= good.scores.auc <= iv["high"]
    assert iv["estimate"] == pytest.approx(good.scores.auc, abs=1e-12)
    assert set(good.results.intervals) == {"auc", "max_f", "mae"}
    vs = good.results.comparisons["poor"]["auc"]
    assert vs["n"] == len(EVAL) - 1  # paired on the frames both have
    back = poor.results.comparisons["good"]["auc"]
    assert back["difference"] == pytest.approx(-vs["difference"]) and back["p"] == vs["p"]
    written = write_outputs([good, poor], tmp_path / "out")
    again = load_results(next(p for p in written if p.name.endswith("good.json")))
    assert again.intervals["auc"]["high"] == pytest.approx(iv["high"])
    assert again.comparisons["poor"]["auc"]["n"] == len(EVAL) - 1
    # the per-frame state beside it: the same figures, for tests against runs scored apart
    assert again.frames_file.endswith("_good.frames.npz")
    sample = FrameSample.load(tmp_path / "out" / again.frames_file)
    assert sample.estimate()["auc"] == pytest.approx(good.scores.auc, abs=1e-12)
    assert len(sample.names) == len(EVAL)
