"""The box evaluation job on the hand-made dataset: sets, maps, cache, shards, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from eval_boxes.box_fixtures import write_dataset, write_oracle
from eval_boxes.conftest import SMALL_EB

from rliac_data.errors import EvaluationError
from rliac_data.frame import Box, Frame
from rliac_data.mcap.reader import open_dataset
from rliac_data.mcap.writer import DatasetWriter
from rliac_eval.boxes import BoxesWarning, Reranker, evaluate_boxes
from rliac_eval.boxes.job import make_generators, rank_set
from rliac_eval.boxes.sets import parse_set
from rliac_eval.maps import MapSource
from rliac_eval.metrics import ProposalMetrics

Lab = tuple[Path, Path, Path, list[Frame]]
PARAMS = {"edgeboxes": SMALL_EB}


def by_name(run: object) -> dict[str, object]:
    return {ev.proposal_set.name: ev for ev in run.evaluations}  # type: ignore[attr-defined]


def test_sets_against_an_independent_recomputation(lab: Lab, tmp_path: Path) -> None:
    base, seg, oracle, _ = lab
    sets = "eb,eb+oracle,segboxes,eb+oracle+sb"
    run = evaluate_boxes(
        [base, seg],
        sets,
        [MapSource("oracle", "folder", oracle)],
        generator_params=PARAMS,
        cache_dir=tmp_path / "cache",
    )
    evs = by_name(run)
    # Recompute each set frame by frame with the pieces, outside the job.
    gens = make_generators(["edgeboxes", "segboxes"], PARAMS, 100)
    rule = Reranker()
    with open_dataset([base, seg]) as ds:
        for name in sets.split(","):
            metric = ProposalMetrics()
            s = parse_set(name, ["oracle"])
            for frame in ds.iter_frames(names=run.names):
                assert frame.gt_saliency is not None and frame.gt_boxes is not None
                made = {g: gens[g].propose(frame) for g in s.generators}
                ranked = rank_set(s, made, rule.prepare(frame.gt_saliency), rule)
                metric.update(ranked.boxes, [b.as_xyxy() for b in frame.gt_boxes], size=frame.size)
            np.testing.assert_array_equal(
                evs[name].scores.detection_rate,  # type: ignore[attr-defined]
                metric.compute().detection_rate,
            )
    assert run.names == ("lab/lab_1", "lab/lab_2", "lab/lab_4", "lab/lab_5")
    # SegBoxes hold every object, kept ones first: all detected at N = 3; the wide
    # rejected candidate comes last. With the oracle map they lead EB+ORACLE+SB.
    seg_rate = evs["segboxes"].scores.detection_rate  # type: ignore[attr-defined]
    assert seg_rate[2] == 1.0 and evs["segboxes"].scores.mean_proposals == 4.0  # type: ignore[attr-defined]
    assert evs["eb+oracle+sb"].scores.detection_rate[2] == 1.0  # type: ignore[attr-defined]
    # Re-ranking reorders and drops EdgeBoxes (boxes on no saliency go), so it can
    # never pass EdgeBoxes at 100 (same candidates). Here EdgeBoxes already rank the
    # objects first; the lift on real clutter is checked on the synthetic room.
    eb = evs["eb"].scores.detection_rate  # type: ignore[attr-defined]
    eb_oracle = evs["eb+oracle"].scores.detection_rate  # type: ignore[attr-defined]
    assert eb_oracle[:10].mean() >= eb[:10].mean() and eb_oracle[-1] <= eb[-1]
    assert evs["eb+oracle"].scores.mean_proposals < evs["eb"].scores.mean_proposals  # type: ignore[attr-defined]
    results = evs["eb+oracle+sb"].results  # type: ignore[attr-defined]
    assert results.task == "boxes" and results.main_metric == "dr_100"
    assert results.provenance.parameters["set"]["segboxes_first"] is True
    assert results.provenance.parameters["generators"]["edgeboxes"]["beta"] == 0.7
    # intervals over the 4 frames and paired comparisons, in the results record
    iv = results.intervals["dr_auc"]
    assert iv["n"] == 4 and iv["low"] <= results.metrics["dr_auc"] <= iv["high"]
    assert iv["estimate"] == pytest.approx(results.metrics["dr_auc"], abs=1e-12)
    vs = results.comparisons["eb"]["dr_auc"]
    eb_auc = evs["eb"].results.metrics["dr_auc"]  # type: ignore[attr-defined]
    assert vs["difference"] == pytest.approx(results.metrics["dr_auc"] - eb_auc, abs=1e-12)
    assert vs["n"] == 4 and vs["p_min"] == pytest.approx(2 / 1001)


def test_cache_serves_a_rerun_with_another_map(lab: Lab, tmp_path: Path) -> None:
    base, _, oracle, _ = lab
    cache = tmp_path / "cache"
    first = evaluate_boxes([base], "eb", generator_params=PARAMS, cache_dir=cache)
    assert first.generated == {"edgeboxes": 4} and first.cached == {}
    again = evaluate_boxes(
        [base],
        "eb,eb+oracle,eb+bms",
        [MapSource("oracle", "folder", oracle)],
        generator_params=PARAMS,
        cache_dir=cache,
    )
    assert again.generated == {} and again.cached == {"edgeboxes": 4}
    np.testing.assert_array_equal(
        by_name(first)["eb"].scores.detection_rate,  # type: ignore[attr-defined]
        by_name(again)["eb"].scores.detection_rate,  # type: ignore[attr-defined]
    )
    # Another parameter, or another recording, is computed afresh.
    changed = evaluate_boxes(
        [base], "eb", generator_params={"edgeboxes": {**SMALL_EB, "beta": 0.75}}, cache_dir=cache
    )
    assert changed.generated == {"edgeboxes": 4}
    other = tmp_path / "other.mcap"
    write_dataset(other, n=6)  # same frames, a new file: same content hash, so served
    assert evaluate_boxes([other], "eb", generator_params=PARAMS, cache_dir=cache).cached == {
        "edgeboxes": 4
    }
    shifted = tmp_path / "shifted.mcap"
    write_dataset(shifted, n=7)  # one more frame: another content hash
    assert evaluate_boxes([shifted], "eb", generator_params=PARAMS, cache_dir=cache).generated == {
        "edgeboxes": 4
    }


def test_process_pool_gives_the_same_result(lab: Lab) -> None:
    base, seg, oracle, _ = lab
    args = ([base, seg], "eb,eb+oracle+sb", [MapSource("oracle", "folder", oracle)])
    one = evaluate_boxes(*args, generator_params=PARAMS, split="all")
    two = evaluate_boxes(*args, generator_params=PARAMS, split="all", jobs=2)
    for name in ("eb", "eb+oracle+sb"):
        np.testing.assert_array_equal(
            by_name(one)[name].scores.average_recall,  # type: ignore[attr-defined]
            by_name(two)[name].scores.average_recall,  # type: ignore[attr-defined]
        )
    assert set(two.kept) == set(one.kept) and len(one.kept) == 6


def test_dask_local_cluster(lab: Lab) -> None:
    from distributed import LocalCluster

    base, seg, _, _ = lab
    local = evaluate_boxes([base, seg], "segboxes")
    with LocalCluster(
        n_workers=1, processes=True, threads_per_worker=1, dashboard_address=":0"
    ) as cluster:
        remote = evaluate_boxes([base, seg], "segboxes", scheduler=cluster.scheduler_address)
    assert remote.evaluations[0].scores.auc == local.evaluations[0].scores.auc


def test_missing_maps(lab: Lab, tmp_path: Path) -> None:
    base, seg, _, frames = lab
    partial = write_oracle(tmp_path / "partial", frames[:3])  # lab_0..2: two eval frames lack maps
    source = [MapSource("oracle", "folder", partial)]
    with pytest.raises(EvaluationError, match=r"no map for 2 of 4 eval frames \(first: lab/lab_4"):
        evaluate_boxes([base, seg], "eb+oracle", source, generator_params=PARAMS)
    run = evaluate_boxes(
        [base, seg], "eb,eb+oracle", source, generator_params=PARAMS, allow_missing=True
    )
    evs = by_name(run)
    assert evs["eb+oracle"].frames_missing == 2 and evs["eb+oracle"].scores.frames == 2  # type: ignore[attr-defined]
    assert evs["eb"].scores.frames == 4  # type: ignore[attr-defined]
    # A layer map missing for a frame is found while reading.
    layer = tmp_path / "sal.mcap"
    with open_dataset(base) as ds, DatasetWriter.layer(layer, source=ds, layer_name="s") as w:
        for f in frames[:2]:
            assert f.gt_saliency is not None
            w.write_layer(f.name, f.stamp_ns, saliency={"oracle": f.gt_saliency})
    with pytest.raises(EvaluationError, match="no map for 3 of 4"):
        evaluate_boxes(
            [base, layer], "eb+oracle", [MapSource("oracle", "layer")], generator_params=PARAMS
        )


def test_unknown_sets_and_maps(lab: Lab) -> None:
    base, _, _, _ = lab
    with pytest.raises(EvaluationError, match="expected one of: bing, eb, edgeboxes, sb, segboxes"):
        evaluate_boxes([base], "edgebox")
    with pytest.raises(
        EvaluationError, match="known maps: bms, finegrained, segmentation, spectral"
    ):
        evaluate_boxes([base], "eb+isl")
    with pytest.raises(EvaluationError, match=r"no topic /segmentation/boxes in .*lab\.mcap"):
        evaluate_boxes([base], "segboxes")
    with pytest.raises(EvaluationError, match="max-proposals >= 100"):
        evaluate_boxes([base], "eb", max_proposals=50)


def test_no_ground_truth_boxes_in_the_split(tmp_path: Path) -> None:
    path = tmp_path / "bare.mcap"
    write_dataset(path, no_boxes=(1, 2, 4, 5))  # the eval frames carry no boxes
    with pytest.raises(
        EvaluationError, match=r"no ground-truth boxes in the eval split \(4 frames\) of lab"
    ):
        evaluate_boxes([path], "eb", generator_params=PARAMS)
    # The other frames have boxes: --split all scores them and says what it skipped.
    with pytest.warns(BoxesWarning, match="4 frames of the all split have no ground-truth boxes"):
        run = evaluate_boxes([path], "eb", generator_params=PARAMS, split="all")
    assert run.evaluations[0].scores.frames == 2


@pytest.mark.filterwarnings("ignore:the ground truth of .* replaces:UserWarning")
def test_ground_truth_outside_the_image_is_clipped_and_counted(lab: Lab, tmp_path: Path) -> None:
    base, _, _, frames = lab
    layer = tmp_path / "truth.mcap"
    with (
        open_dataset(base) as ds,
        DatasetWriter.layer(layer, source=ds, layer_name="ground-truth") as w,
    ):
        for f in frames:
            boxes = (Box(-30, -10, 200, 130, "room"), Box(170, 0, 190, 20, "outside"))
            w.write_layer(f.name, f.stamp_ns, gt_boxes=boxes)
    with pytest.warns(BoxesWarning, match="8 ground-truth boxes reach outside the image"):
        run = evaluate_boxes([base, layer], "eb", generator_params=PARAMS)
    scores = run.evaluations[0].scores
    assert scores.ground_truth == 4 and scores.gt_degenerate == 4 and scores.gt_clipped == 8
