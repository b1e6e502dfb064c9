"""``rliac-eval reproduce``: part keys, resuming, the stand-ins' results, the claims."""

from __future__ import annotations

import json
import zlib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from core.damage_files import chunk_indexes, flip

from rliac_data.errors import DamagedFileError, EvaluationError
from rliac_eval.cli import main
from rliac_eval.leaderboard import build_entries
from rliac_eval.metrics import ProposalMetrics, SaliencyMetrics
from rliac_eval.reproduce import evolution_band
from rliac_eval.reproduce.claims import all_claims, claims_markdown, evolution_claim
from rliac_eval.reproduce.parts import STAMP, PartTask, finished, run_part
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
from rliac_eval.stats import boxes_sample, holm, saliency_sample, with_frame_statistics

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


ENSTA = "ensta (synthetic-office)"


def _saliency(method: str, seed: int | None, shift: float) -> Results:
    """A saliency result on 30 shared frames whose maps separate the truth by ``shift``."""
    rng = np.random.default_rng(zlib.crc32(f"{method}{seed}".encode()))
    truth = np.random.default_rng(0)
    metric = SaliencyMetrics()
    for k in range(30):
        target = truth.random((6, 8)) < 0.4
        score = np.clip(rng.normal(0.4, 0.2, target.shape) + shift * target, 0, 1)
        metric.update((score * 255).astype(np.uint8), target, frame=f"f{k}")
    s = metric.compute()
    record = _result("saliency", ENSTA, method, seed, auc=s.auc)
    return with_frame_statistics({method: record}, {method: saliency_sample(metric)})[method]


def _boxes(method: str, seed: int | None, hit: float) -> Results:
    """A boxes result on 30 shared frames: the first proposal is the object with chance ``hit``."""
    rng = np.random.default_rng(zlib.crc32(f"{method}{seed}".encode()))
    metric = ProposalMetrics(max_proposals=100)
    for k in range(30):
        gt = np.array([[10.0, 10.0, 30.0, 30.0]])
        props = np.tile([[60.0, 60.0, 70.0, 70.0]], (100, 1))
        if rng.random() < hit:
            props[0] = gt[0]
        metric.update(props, gt, frame=f"f{k}")
    s = metric.compute()
    record = _result("boxes", ENSTA, method, seed, dr_auc=s.auc, dr_10=s.at(10))
    return with_frame_statistics({method: record}, {method: boxes_sample(metric)})[method]


def _exploration(strategy: str, base: float, share: float) -> Results:
    aucs = [base + 0.001 * k for k in range(5)]
    shares = [share + 0.01 * k for k in range(5)]
    return replace(
        _result(
            "exploration",
            "synthetic-long-corridor",
            strategy,
            0,
            auc_mean=float(np.mean(aucs)),
            auc_std=float(np.std(aucs)),
            share_corridor=float(np.mean(shares)),
            runs=5,
        ),
        curves={"runs": {"auc": aucs, "share_corridor": shares}},
    )


def test_claims_have_three_verdicts_from_their_tests() -> None:
    rows = [_saliency("isl", k, 0.5) for k in range(2)]
    rows += [
        _saliency("bms", None, 0.2),
        _saliency("spectral", None, 0.0),
        _saliency("finegrained", None, 0.25),
        _saliency("segmentation", None, 0.1),
        _boxes("eb", None, 0.2),
        _boxes("eb+bms", None, 0.2),
        _boxes("segboxes", None, 0.1),
        _boxes("eb+isl", 0, 0.9),
        _boxes("eb+isl+sb", 0, 0.9),
    ]
    errors = {"rliac": 0.30, "uniform": 0.32, "schmidhuber": 0.34, "random": 0.40}
    shares = {"rliac": 0.1, "uniform": 0.2, "schmidhuber": 0.3, "random": 0.4}
    rows += [_exploration(s, errors[s], shares[s]) for s in PAPER_STRATEGIES]
    entries = build_entries([(Path(f"{k}.json"), r) for k, r in enumerate(rows)])
    evolution = [[(10, 0.6), (80, 0.9)], [(10, 0.7), (80, 0.8)]]
    claims = {(c.finding, c.figure): c for c in all_claims(entries, evolution)}
    isl = claims[
        (
            "ISL above the bottom-up maps (BMS, spectral residual, fine-grained), pooled AUC",
            "fig:saliencyROC (ENSTA)",
        )
    ]
    assert isl.verdict == "holds" and isl.test == "paired frame bootstrap, every seed"
    assert isl.n == "2 seeds x 30 frames" and isl.p == pytest.approx(2 / 1001)
    assert isl.p_min == pytest.approx(2 / 1001) and isl.p_holm >= isl.p
    seg = claims[
        (
            "every map above the depth segmentation (unknown counted not salient)",
            "fig:saliencyROC (ENSTA)",
        )
    ]
    assert seg.verdict == "does not hold" and seg.against  # spectral is below it
    assert seg.ours.endswith("not above it: spectral")
    assert claims[("ISL above the CAM maps", "fig:saliencyROC")].verdict == "not tested"
    rerank = claims[
        (
            "EB+ISL above EB and EB+BMS (area under detection rate vs proposals, IoU > 0.5)",
            "fig:detectionrate (b) ENSTA",
        )
    ]
    assert rerank.verdict == "holds" and rerank.n == "30"
    best = claims[("EB+ISL+SB the highest detection rate", "fig:detectionrate (b) ENSTA")]
    assert best.verdict == "inconclusive"  # as good as EB+ISL: no significant gap
    long = "fig:RLIACExplorationStratgy (long corridor)"
    lowest = claims[("RL-IAC's error the lowest over time (mean overall error over the run)", long)]
    assert lowest.test == "exact permutation" and lowest.n == "5"
    assert lowest.p == pytest.approx(2 / 252) == lowest.p_min
    assert lowest.verdict == ("holds" if lowest.p_holm < 0.05 else "inconclusive")
    order = claims[("error order RL-IAC < uniform < Schmidhuber < random", long)]
    assert order.p == pytest.approx(2 / 252)
    assert not any("short corridor" in c.figure for c in claims.values())  # no results, no claim
    named = all_claims(entries, explore_learner=LIGHT_LEARNER)
    explored = [c for c in named if "Exploration" in c.figure or "perCluster" in c.figure]
    assert len(explored) == 3 and all(
        c.ours.endswith("; learner: " + LIGHT_LEARNER) for c in explored
    )
    assert not any("learner:" in c.ours for c in named if c not in explored)
    [evo] = evolution_claim(evolution)
    assert evo.test == "exact sign-flip" and evo.p_min == pytest.approx(0.5)
    assert claims[("the saliency model improves as frames are observed (chronological order)",
                   "fig:saliencyEvolution (ENSTA)")].verdict == "inconclusive"  # fmt: skip
    # Holm over the table: every tested claim's adjusted p from the raw ones
    tested = [c for c in claims.values() if c.test]
    np.testing.assert_allclose([c.p_holm for c in tested], holm([c.p for c in tested]))
    table = claims_markdown(list(claims.values()))
    assert table.startswith(
        "| finding | paper | ours | test | n | p | p (Holm) | smallest p | verdict |"
    )
    assert "| does not hold |" in table and "| inconclusive |" in table and "| holds |" in table


def test_evolution_band_is_the_t_interval_of_the_mean_over_seeds() -> None:
    from scipy import stats as sps

    aucs = [[0.6, 0.9, 0.95], [0.7, 0.8, 0.93], [0.65, 0.85, 0.97]]
    mean, half = evolution_band(aucs)
    np.testing.assert_allclose(mean, np.mean(aucs, axis=0))
    sem = np.std(aucs, axis=0, ddof=1) / np.sqrt(3)
    np.testing.assert_allclose(half, sps.t.ppf(0.975, 2) * sem)  # 4.30 standard errors, not 1 std
    assert np.all(half > np.std(aucs, axis=0, ddof=1))
    one_mean, one_half = evolution_band([[0.6, 0.9]])
    np.testing.assert_allclose(one_mean, [0.6, 0.9])
    assert np.isnan(one_half).all()  # one seed: no band


def test_cli_rejects_bad_options(tmp_path: Path) -> None:
    runner = CliRunner()
    result = runner.invoke(main, ["reproduce", "--out", str(tmp_path), "--quick", "--seeds", "0"])
    assert result.exit_code == 1 and "Expected --seeds >= 1, but got 0" in result.output
    result = runner.invoke(
        main,
        ["reproduce", "--out", str(tmp_path), "--jobs", "2", "--scheduler", "tcp://127.0.0.1:1"],
    )
    assert result.exit_code == 1 and "either --jobs or --scheduler" in result.output


def test_full_sizes_are_the_papers_and_quick_says_it_is_small() -> None:
    from rliac_eval.cli.reproduce import size_notes
    from rliac_eval.reproduce.plan import FULL

    assert FULL.frames["ensta"] == 4000 and FULL.explore_frames is None  # the layouts' own
    (quick,) = size_notes(QUICK, quick=True)
    assert quick.startswith("--quick: small sizes, not the paper's (frames: ensta 160, ")
    assert "long-corridor 300, 200 steps" in quick
    full = size_notes(FULL, quick=False)
    assert any(n.startswith("ensta (office): 4000 frames of 320x240") for n in full), full
    assert any(n.startswith("exploration long-corridor: 2780 frames of 160x120") for n in full)


def test_a_part_reading_a_damaged_dataset_names_the_damage(tmp_path: Path) -> None:
    waves = plan(TINY, 1)
    data, scores = _part(waves, "data-ciptadi"), _part(waves, "saliency-ciptadi-bottom-up")
    run_part(PartTask(data, str(tmp_path)))
    dataset = data.folder(tmp_path) / "dataset.mcap"
    chunks = chunk_indexes(dataset)
    dataset.write_bytes(flip(dataset.read_bytes(), chunks[len(chunks) // 2], 0.5, 0x04))
    with pytest.raises(DamagedFileError, match=rf"{dataset}: damaged: chunk .*rliac-data recover"):
        run_part(PartTask(scores, str(tmp_path)))
    assert finished(scores, tmp_path) is None  # no stamp: the part is not taken as done


def test_exploration_part_replaces_runs_of_an_older_environment(tmp_path: Path) -> None:
    """A part owns its folder: runs of another environment (a building the generator now
    makes differently) are replaced, not a refusal that stops the whole reproduction."""
    sizes = replace(TINY, explore_frames=120, explore_size=(64, 48), explore_steps=5)
    part = _part(plan(sizes, 1), "exploration-short-corridor")
    part = replace(part, params={**part.params, "strategies": ["random"]})
    first = run_part(PartTask(part, str(tmp_path)))
    [run] = sorted((part.folder(tmp_path) / "runs").glob("*.json"))
    doc = json.loads(run.read_text())
    doc["spec"]["environment"] = "0" * 64  # as if written for an older building
    run.write_text(json.dumps(doc))
    (part.folder(tmp_path) / STAMP).unlink()  # the part's key changed: it runs again
    again = run_part(PartTask(part, str(tmp_path)))
    assert not again["reused"]
    rerun = json.loads(run.read_text())
    assert rerun["spec"]["environment"] != "0" * 64
    assert again["results"] == first["results"]
