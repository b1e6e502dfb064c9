"""Leaderboard tables from results files written by the real Results.save."""

from __future__ import annotations

import io
import math
from pathlib import Path

import pandas as pd
import pytest

from rliac_data.errors import EvaluationError
from rliac_eval.leaderboard import (
    CSV_COLUMNS,
    LeaderboardWarning,
    build_entries,
    leaderboard,
    load_all,
    render,
    task_tables,
)
from rliac_eval.results import Provenance, Results, load_results


def _result(
    method: str,
    auc: float,
    *,
    dataset: str = "office",
    task: str = "saliency",
    seed: int | None = 3,
    gt: str = "g1",
    content: str = "abc",
) -> Results:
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
        provenance=Provenance(
            dataset_content_hash=content,
            parameters={"p": Path("/x")},
            seed=seed,
            ground_truth_hash=gt,
            ground_truth="layer",
        ),
    )


def _write(tmp_path: Path, results: list[Results]) -> list[Path]:
    return [r.save(tmp_path / f"r{k}.json") for k, r in enumerate(results)]


def test_results_round_trip(tmp_path: Path) -> None:
    r = _result("bms", 0.7)
    back = load_results(r.save(tmp_path / "r.json"))
    assert back.method == "bms" and back.metrics["auc"] == 0.7
    assert back.metrics["mae"] is None  # NaN is written as null
    assert back.curves["roc"]["thresholds"][0] is None
    assert back.provenance.parameters == {"p": "/x"}
    assert back.provenance.seed == 3 and back.provenance.created.endswith("Z")
    assert back.provenance.ground_truth_hash == "g1" and back.provenance.ground_truth == "layer"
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
            _result("rliac", 0.2, task="exploration-x"),
        ],
    )
    (tmp_path / "notes.json").write_text("{}")  # not a results file: skipped in folders
    grids = task_tables(build_entries(load_all([tmp_path])))
    assert [g.title for g in grids] == [
        "exploration-x — office",
        "saliency — ciptadi",
        "saliency — office",
    ]
    office = grids[2]
    assert [row[0].text for row in office.rows] == ["isl", "bms", "spectral"]
    assert office.header[:3] == ("method", "n", "auc")
    assert office.caption == "saliency on office, sorted by auc (higher is better)"


def test_seeds_are_aggregated_with_a_t_interval(tmp_path: Path) -> None:
    from scipy import stats

    aucs = [0.81, 0.84, 0.79, 0.86, 0.80]
    runs = [_result("isl", a, seed=s) for s, a in enumerate(aucs)]
    [entry] = build_entries(load_all(_write(tmp_path, runs)))
    s = entry.metrics["auc"]
    mean = sum(aucs) / 5
    std = math.sqrt(sum((a - mean) ** 2 for a in aucs) / 4)
    low, high = stats.t.interval(0.95, 4, loc=mean, scale=std / math.sqrt(5))
    assert (s.n, s.mean, s.std) == (5, pytest.approx(mean), pytest.approx(std))
    assert (s.ci_low, s.ci_high) == (pytest.approx(low), pytest.approx(high))
    # t_{0.975, 4} = 2.776445 by hand from the tables
    assert s.half_width == pytest.approx(2.776445 * std / math.sqrt(5), rel=1e-6)
    assert entry.seeds == (0, 1, 2, 3, 4)
    md = render([entry], "md")
    assert f"| isl | 5 | **{mean:.3f} ± {std:.3f}** |" in md
    assert f"[{low:.3f}, {high:.3f}]" in md
    assert "n = 5 runs" in md and "Student's t" in md


def test_duplicate_seed_is_an_error_and_mixed_versions_are_said(tmp_path: Path) -> None:
    a = _write(tmp_path, [_result("bms", 0.7)])
    b = _result("bms", 0.8).save(tmp_path / "again.json")
    with pytest.raises(EvaluationError, match=r"two saliency results for method 'bms'.*seed 3"):
        leaderboard([*a, b])
    other = _result("isl", 0.9, content="zzz", gt="g2").save(tmp_path / "isl.json")
    with pytest.warns(LeaderboardWarning, match="2 different dataset versions"):
        md = leaderboard([*a, other])
    assert "rows were computed on 2 different dataset versions: abc... (bms); zzz... (isl)" in md
    assert "2 different ground truths: g1... (bms); g2... (isl)" in md
    with pytest.raises(EvaluationError, match="no such results file"):
        leaderboard([tmp_path / "missing.json"])


def test_pivot_marks_best_and_second_in_every_format(tmp_path: Path) -> None:
    rows = [
        _result("isl", 0.90, seed=0),
        _result("isl", 0.92, seed=1),
        _result("bms", 0.70),
        _result("cam", 0.80),
        _result("isl", 0.60, dataset="ciptadi"),
        _result("bms", 0.65, dataset="ciptadi"),
    ]
    paths = _write(tmp_path, rows)
    md = leaderboard(paths, "md", metric="auc")
    assert md.splitlines()[2] == "| method | ciptadi | office |"
    assert "| isl | <ins>0.600 (1)</ins> | **0.910 ± 0.014 (2)** |" in md
    assert "| bms | **0.650 (1)** | 0.700 (1) |" in md
    assert "| cam | - | <ins>0.800 (1)</ins> |" in md
    tex = leaderboard(paths, "latex", metric="auc")
    assert r"\toprule" in tex and r"\midrule" in tex and r"\bottomrule" in tex
    assert r"\begin{tabular}{lrr}" in tex
    assert r"$\mathbf{0.910 \pm 0.014\,(2)}$" in tex and r"\underline{$0.600\,(1)$}" in tex
    assert r"\caption{saliency: auc of each method on each dataset}" in tex
    assert r"\label{tab:saliency-auc}" in tex
    page = leaderboard(paths, "html", metric="auc")
    assert "<td class=num><b>0.910 ± 0.014 (2)</b></td>" in page
    assert "<td class=num><u>0.800 (1)</u></td>" in page
    # lower is better for mae; an unranked metric gets no marks
    (tmp_path / "mae").mkdir()
    lower = [_result(m, 0.5) for m in ("a", "b")]
    lower = [
        Results(**{**r.__dict__, "metrics": {**r.metrics, "mae": v}})
        for r, v in zip(lower, (0.2, 0.1), strict=True)
    ]
    md = render(build_entries(load_all(_write(tmp_path / "mae", lower))), "md", metric="mae")
    assert "| b | **0.100** |" in md and "| a | <ins>0.200</ins> |" in md
    md = leaderboard(paths, "md", metric="max_f_threshold")
    assert "**" not in md and "No best marked" in md
    with pytest.raises(EvaluationError, match="--metric nope: no results have it"):
        leaderboard(paths, "md", metric="nope")


def test_long_csv(tmp_path: Path) -> None:
    paths = _write(tmp_path, [_result("isl", 0.9, seed=0), _result("isl", 0.8, seed=1)])
    csv = pd.read_csv(io.StringIO(leaderboard(paths, "csv")), dtype={"seeds": str})
    assert tuple(csv.columns) == CSV_COLUMNS
    auc = csv[csv.metric == "auc"].iloc[0]
    assert (auc.task, auc.dataset, auc.method, auc.n, auc.seeds) == (
        "saliency",
        "office",
        "isl",
        2,
        "0;1",
    )
    assert auc["value"] == pytest.approx(0.85) and auc["std"] == pytest.approx(math.sqrt(0.005))
    assert (auc.dataset_hash, auc.ground_truth_hash, auc.ci_method) == ("abc", "g1", "t")
    assert auc.version and auc.date.endswith("Z")
    assert set(csv.metric) >= {"auc", "mae", "frames_used"}
    only = pd.read_csv(io.StringIO(leaderboard(paths, "csv", metric="auc")))
    assert only.metric.tolist() == ["auc"]
    with pytest.raises(EvaluationError, match="format"):
        render([], "pdf")


def test_files_that_summarise_runs_are_pooled(tmp_path: Path) -> None:
    """Exploration results hold auc_mean/auc_std (population std) over ``runs`` runs."""
    import numpy as np

    samples = [np.array([0.30, 0.34, 0.31]), np.array([0.28, 0.36])]

    def summary(k: int, x: np.ndarray) -> Results:
        return Results(
            task="exploration",
            dataset="short",
            method="rliac",
            metrics={"runs": len(x), "auc_mean": float(x.mean()), "auc_std": float(x.std())},
            curves={},
            provenance=Provenance(
                dataset_content_hash="h", seed=k, parameters={"reference": "segmentation"}
            ),
        )

    paths = _write(tmp_path, [summary(k, x) for k, x in enumerate(samples)])
    [entry] = build_entries(load_all(paths))
    every = np.concatenate(samples)
    s = entry.metrics["auc_mean"]
    assert (
        s.n == 5
        and s.mean == pytest.approx(every.mean())
        and s.std == pytest.approx(every.std(ddof=1))
    )
    md = render([entry], "md")
    assert "auc_std" not in md and "| reference |" in md.splitlines()[2] + " |"
    assert md.splitlines()[4].endswith("| segmentation |")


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
    [grid] = task_tables(build_entries(load_all(paths)))
    assert [row[0].text for row in grid.rows] == ["rliac", "iac", "random"]
    assert "| rliac | 1 | 3000 | **0.200** | - |" in render(build_entries(load_all(paths)), "md")
