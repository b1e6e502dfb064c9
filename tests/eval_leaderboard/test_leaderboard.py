"""Leaderboard tables from results files written by the real Results.save."""

from __future__ import annotations

import io
import math
from pathlib import Path

import pandas as pd
import pytest

from rliac_data.errors import EvaluationError
from rliac_eval.leaderboard import (
    LeaderboardWarning,
    build_tables,
    leaderboard,
    load_all,
    render,
)
from rliac_eval.results import Provenance, Results, load_results


def _result(method: str, auc: float, *, dataset: str = "office", task: str = "saliency") -> Results:
    return Results(
        task=task,
        dataset=dataset,
        method=method,
        metrics={
            "auc": auc,
            "mean_frame_auc": auc - 0.01,
            "max_f": 0.5,
            "max_f_threshold": 0.25,
            "mae": float("nan"),
            "frames_used": 10,
            "frames_missing": 0,
        },
        curves={"roc": {"fpr": [0.0, 1.0], "tpr": [0.0, 1.0], "thresholds": [math.inf, 0.0]}},
        provenance=Provenance(dataset_content_hash="abc", parameters={"p": Path("/x")}, seed=3),
    )


def _write(tmp_path: Path, results: list[Results]) -> list[Path]:
    paths = []
    for k, r in enumerate(results):
        paths.append(r.save(tmp_path / f"r{k}.json"))
    return paths


def test_results_round_trip(tmp_path: Path) -> None:
    r = _result("bms", 0.7)
    back = load_results(r.save(tmp_path / "r.json"))
    assert back.method == "bms" and back.metrics["auc"] == 0.7
    assert back.metrics["mae"] is None  # NaN is written as null
    assert back.curves["roc"]["thresholds"][0] is None
    assert back.provenance.parameters == {"p": "/x"}
    assert back.provenance.seed == 3 and back.provenance.created.endswith("Z")
    (tmp_path / "bad.json").write_text('{"format": "other"}')
    with pytest.raises(EvaluationError, match=r"bad\.json: expected a results file"):
        load_results(tmp_path / "bad.json")
    with pytest.raises(EvaluationError, match="no such results file"):
        load_results(tmp_path / "none.json")


def test_tables_sorted_by_main_metric_per_task_and_dataset(tmp_path: Path) -> None:
    _write(
        tmp_path,
        [
            _result("bms", 0.70),
            _result("isl", 0.90),
            _result("spectral", 0.60),
            _result("bms", 0.65, dataset="ciptadi"),
            _result("rliac", 0.2, task="exploration"),
        ],
    )
    (tmp_path / "notes.json").write_text("{}")  # not a results file: skipped in folders
    tables = build_tables(load_all([tmp_path]))
    keys = [(t.task, t.dataset) for t in tables]
    assert keys == [("exploration", "office"), ("saliency", "ciptadi"), ("saliency", "office")]
    office = tables[2]
    assert list(office.table.index) == ["isl", "bms", "spectral"]
    assert office.main_metric == "auc"
    assert office.table.columns[0] == "auc"


def test_formats(tmp_path: Path) -> None:
    paths = _write(tmp_path, [_result("bms", 0.7), _result("isl_a|b", 0.9)])
    md = leaderboard(paths, "md")
    assert "### saliency — office" in md
    assert "| isl_a\\|b | 0.900 | 0.890 | 0.500 | 0.250 | - | 10 | 0 |" in md
    assert md.index("isl") < md.index("| bms")
    csv = pd.read_csv(io.StringIO(leaderboard(paths, "csv")))
    assert list(csv.columns[:3]) == ["task", "dataset", "method"]
    assert csv["auc"].tolist() == [0.9, 0.7]
    latex = leaderboard(paths, "latex")
    assert "\\begin{tabular}" in latex and "isl\\_a|b" in latex
    page = leaderboard(paths, "html")
    assert page.startswith("<!DOCTYPE html>") and "<h2>saliency — office</h2>" in page
    with pytest.raises(EvaluationError, match="format"):
        render([], "pdf")


def test_duplicates_and_mixed_dataset_versions(tmp_path: Path) -> None:
    a = _write(tmp_path, [_result("bms", 0.7)])
    b = _result("bms", 0.8).save(tmp_path / "again.json")
    with pytest.raises(EvaluationError, match="two saliency results for method 'bms'"):
        leaderboard([*a, b])
    other = Results(
        **{**_result("isl", 0.9).__dict__, "provenance": Provenance(dataset_content_hash="zzz")}
    ).save(tmp_path / "isl.json")
    with pytest.warns(LeaderboardWarning, match="different dataset versions"):
        leaderboard([*a, other])
    with pytest.raises(EvaluationError, match="no such results file"):
        leaderboard([tmp_path / "missing.json"])


def test_unregistered_task_ranks_by_the_files_main_metric(tmp_path: Path) -> None:
    def run(method: str, err: float) -> Results:
        return Results(
            task="exploration-test",
            dataset="corridor",
            method=method,
            metrics={"steps": 3000, "final_error": err},
            curves={},
            provenance=Provenance(dataset_content_hash="h"),
            main_metric="final_error",
            higher_is_better=False,
        )

    paths = _write(tmp_path, [run("random", 0.4), run("rliac", 0.2), run("iac", 0.3)])
    [table] = build_tables(load_all(paths))
    assert list(table.table.index) == ["rliac", "iac", "random"]
    assert table.main_metric == "final_error"
    assert "| rliac | 3000 | 0.200 |" in render([table], "md")
