"""``rliac-eval reproduce``: part keys, resuming, the stand-ins' results, the claims."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
from click.testing import CliRunner

from rliac_data.errors import EvaluationError
from rliac_eval.cli import main
from rliac_eval.leaderboard import build_entries
from rliac_eval.reproduce.claims import all_claims, claims_markdown, evolution_claim
from rliac_eval.reproduce.parts import PartTask, finished, run_part
from rliac_eval.reproduce.plan import (
    FULL,
    LIGHT_FOREST,
    LIGHT_LEARNER,
    PAPER_LEARNER,
    PAPER_STRATEGIES,
    QUICK,
    plan,
)
from rliac_eval.results import Provenance, Results, load_results

TINY = replace(QUICK, frames={"ensta": 60, "rgbd-scenes": 60, "ciptadi": 20}, size=(80, 60))


def _part(waves: dict, name: str):  # type: ignore[no-untyped-def]
    return next(p for wave in waves.values() for p in wave if p.name == name)


def test_plan_has_every_figure_and_keys_follow_their_inputs() -> None:
    waves = plan(QUICK, 2)
    names = {p.name for wave in waves.values() for p in wave}
    assert {"data-ensta", "data-rgbd-scenes", "data-ciptadi"} <= names
    assert {
        "isl-ensta-seed1",
        "isl-rgbd-scenes-seed1",
    } <= names and "isl-ciptadi-seed0" not in names
    assert {
        "saliency-ciptadi-isl-seed1",
        "boxes-ensta-isl-seed1",
        "boxes-rgbd-scenes-static",
    } <= names
    assert {
        "evolution-ensta-seed0",
        "exploration-short-corridor",
        "exploration-long-corridor",
    } <= names
    cross = _part(waves, "saliency-ciptadi-isl-seed0")
    assert [p.name for p in cross.needs] == ["data-ciptadi", "isl-rgbd-scenes-seed0"]
    # a part's key changes with its own inputs and with any upstream part's
    other = plan(replace(QUICK, frames={**QUICK.frames, "rgbd-scenes": 201}), 2)
    assert _part(other, "data-ensta").key == _part(waves, "data-ensta").key
    assert _part(other, "saliency-ciptadi-isl-seed0").key != cross.key
    assert (
        _part(other, "saliency-ciptadi-bottom-up").key
        == _part(waves, "saliency-ciptadi-bottom-up").key
    )
    assert _part(plan(QUICK, 3), "exploration-long-corridor").params["runs"] == 3


def test_full_run_explores_with_the_papers_learner_and_quick_names_its_light_one() -> None:
    # PAPER.md 3: 50 trees, 4 retrained on 70 % an update, 100,000 samples, 500 px a frame
    full = _part(plan(FULL, 1), "exploration-long-corridor").params
    assert full["learner_params"] == {} and full["samples_per_frame"] == 500
    assert FULL.explore_learner == PAPER_LEARNER and "100,000 samples" in PAPER_LEARNER
    quick = _part(plan(QUICK, 1), "exploration-long-corridor").params
    assert quick["learner_params"] == LIGHT_FOREST and quick["samples_per_frame"] == 100
    assert QUICK.explore_learner == LIGHT_LEARNER and "--quick" in LIGHT_LEARNER


def test_parts_resume_and_record_their_ground_truth(tmp_path: Path) -> None:
    waves = plan(TINY, 1)
    data, scores = _part(waves, "data-ciptadi"), _part(waves, "saliency-ciptadi-bottom-up")
    with pytest.raises(
        EvaluationError,
        match=r"part saliency-ciptadi-bottom-up: the parts it reads are not finished \(data-ciptadi\)",
    ):
        run_part(PartTask(scores, str(tmp_path)))
    first = run_part(PartTask(data, str(tmp_path)))
    assert first["reused"] is False and first["frames"] == 20 and first["profile"] == "tabletop"
    again = run_part(PartTask(data, str(tmp_path)))
    assert again["reused"] is True and again["seconds"] == first["seconds"]
    summary = run_part(PartTask(scores, str(tmp_path)))
    results = [load_results(f) for f in summary["results"]]
    assert {r.method for r in results} == {"bms", "spectral", "finegrained", "segmentation"}
    for r in results:
        assert r.dataset.startswith("ciptadi (synthetic-room") and r.dataset.endswith(")")
        assert r.provenance.seed is None and r.provenance.ground_truth == "dataset"
        assert len(r.provenance.ground_truth_hash) == 64
        assert r.provenance.command == "rliac-eval reproduce (part saliency-ciptadi-bottom-up)"
        assert (
            r.provenance.parameters["split"] == "all"
        )  # ISL never trained on the Ciptadi stand-in
    # other sizes: a new key, so the part is computed again (and its stale stamp is not reused)
    bigger = _part(plan(replace(TINY, frames={**TINY.frames, "ciptadi": 24}), 1), "data-ciptadi")
    assert finished(bigger, tmp_path) is None
    assert run_part(PartTask(bigger, str(tmp_path)))["frames"] == 24
    assert finished(data, tmp_path) is None
    stamp = json.loads((bigger.folder(tmp_path) / "part.json").read_text())
    assert stamp["key"] == bigger.key


def _result(task: str, dataset: str, method: str, seed: int | None, **metrics: float) -> Results:
    return Results(
        task=task,
        dataset=dataset,
        method=method,
        metrics=dict(metrics),
        curves={},
        provenance=Provenance(dataset_content_hash="h", seed=seed),
    )


def test_claims_hold_or_not_from_the_numbers() -> None:
    rows = []
    for k, v in enumerate((0.95, 0.97)):
        rows.append(_result("saliency", "ensta (synthetic-office)", "isl", k, auc=v))
    rows += [
        _result("saliency", "ensta (synthetic-office)", "bms", None, auc=0.70),
        _result("saliency", "ensta (synthetic-office)", "spectral", None, auc=0.60),
        _result("saliency", "ensta (synthetic-office)", "finegrained", None, auc=0.75),
        _result("saliency", "ensta (synthetic-office)", "segmentation", None, auc=0.65),
        _result("boxes", "ensta (synthetic-office)", "eb", None, dr_auc=0.3, dr_10=0.1),
        _result("boxes", "ensta (synthetic-office)", "eb+bms", None, dr_auc=0.2, dr_10=0.1),
        _result("boxes", "ensta (synthetic-office)", "segboxes", None, dr_auc=0.2),
        _result("boxes", "ensta (synthetic-office)", "eb+isl", 0, dr_auc=0.4, dr_10=0.3),
        _result("boxes", "ensta (synthetic-office)", "eb+isl+sb", 0, dr_auc=0.35),
    ]
    errors = {"rliac": 0.30, "uniform": 0.32, "schmidhuber": 0.31, "random": 0.40}
    shares = {"rliac": 0.1, "uniform": 0.2, "schmidhuber": 0.3, "random": 0.4}
    rows += [
        _result(
            "exploration",
            "synthetic-long-corridor",
            s,
            0,
            auc_mean=errors[s],
            share_corridor=shares[s],
            runs=5,
            auc_std=0.01,
        )
        for s in PAPER_STRATEGIES
    ]
    entries = build_entries([(Path(f"{k}.json"), r) for k, r in enumerate(rows)])
    claims = {
        (c.finding, c.figure): c
        for c in all_claims(entries, [[(10, 0.6), (80, 0.9)], [(10, 0.7), (80, 0.8)]])
    }
    isl = claims[
        (
            "ISL above the bottom-up maps (BMS, spectral residual, fine-grained), pooled AUC",
            "fig:saliencyROC (ENSTA)",
        )
    ]
    assert (
        isl.holds is True
        and isl.ours == "ISL 0.960 ± 0.014 (n=2); best bottom-up finegrained 0.750 (n=1)"
    )
    seg = claims[
        (
            "every map above the depth segmentation (unknown counted not salient)",
            "fig:saliencyROC (ENSTA)",
        )
    ]
    assert seg.holds is False and seg.ours.endswith("not above it: spectral")
    assert claims[("ISL above the CAM maps", "fig:saliencyROC")].holds is None
    rerank = claims[
        (
            "EB+ISL above EB and EB+BMS (area under detection rate vs proposals, IoU > 0.5)",
            "fig:detectionrate (b) ENSTA",
        )
    ]
    assert rerank.holds is True
    best = claims[("EB+ISL+SB the highest detection rate", "fig:detectionrate (b) ENSTA")]
    assert best.holds is False and best.ours.startswith("order: eb+isl 0.400 > eb+isl+sb 0.350")
    lowest = claims[
        (
            "RL-IAC's error the lowest over time (mean overall error over the run)",
            "fig:RLIACExplorationStratgy (long corridor)",
        )
    ]
    assert lowest.holds is True
    order = claims[
        (
            "error order RL-IAC < uniform < Schmidhuber < random",
            "fig:RLIACExplorationStratgy (long corridor)",
        )
    ]
    assert order.holds is False and order.ours == "observed: rliac < schmidhuber < uniform < random"
    corridor = claims[
        (
            "RL-IAC spends less time in the corridors than random exploration",
            "fig:perCluster (long corridor)",
        )
    ]
    assert corridor.holds is True
    assert not any("short corridor" in c.figure for c in claims.values())  # no results, no claim
    named = all_claims(entries, explore_learner=LIGHT_LEARNER)
    explored = [c for c in named if "Exploration" in c.figure or "perCluster" in c.figure]
    assert len(explored) == 3 and all(
        c.ours.endswith("; learner: " + LIGHT_LEARNER) for c in explored
    )
    assert not any("learner:" in c.ours for c in named if c not in explored)
    [evo] = evolution_claim([[(10, 0.6), (80, 0.9)], [(10, 0.7), (80, 0.8)]])
    assert evo.holds is True and "0.650 ± 0.071 (n=2) after 10 frames" in evo.ours
    table = claims_markdown(list(claims.values()))
    assert table.startswith("| finding | paper | ours | verdict |") and "| does not hold |" in table


def test_cli_rejects_bad_options(tmp_path: Path) -> None:
    runner = CliRunner()
    result = runner.invoke(main, ["reproduce", "--out", str(tmp_path), "--quick", "--seeds", "0"])
    assert result.exit_code == 1 and "Expected --seeds >= 1, but got 0" in result.output
    result = runner.invoke(
        main,
        ["reproduce", "--out", str(tmp_path), "--jobs", "2", "--scheduler", "tcp://127.0.0.1:1"],
    )
    assert result.exit_code == 1 and "either --jobs or --scheduler" in result.output
