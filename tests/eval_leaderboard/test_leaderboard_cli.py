"""``rliac-eval leaderboard`` through click."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from rliac_eval.cli import main
from rliac_eval.results import Provenance, Results


def _save(folder: Path, method: str, auc: float) -> Path:
    r = Results(
        task="saliency",
        dataset="office",
        method=method,
        metrics={"auc": auc, "frames_used": 3},
        curves={},
        provenance=Provenance(dataset_content_hash="h"),
    )
    return r.save(folder / f"{method}.json")


def test_leaderboard_command(tmp_path: Path) -> None:
    _save(tmp_path, "bms", 0.6)
    _save(tmp_path, "isl", 0.8)
    runner = CliRunner()
    result = runner.invoke(main, ["leaderboard", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert result.output.index("| isl") < result.output.index("| bms")
    out = tmp_path / "t.tex"
    result = runner.invoke(
        main, ["leaderboard", str(tmp_path), "--format", "latex", "-o", str(out)]
    )
    assert result.exit_code == 0 and "\\begin{tabular}" in out.read_text()
    (tmp_path / "junk.json").write_text("[1]")
    result = runner.invoke(main, ["leaderboard", str(tmp_path / "junk.json")])
    assert result.exit_code == 1 and result.output.startswith("error: ")


def _seeded(folder: Path, method: str, dataset: str, auc: float, seed: int) -> Path:
    r = Results(
        task="saliency",
        dataset=dataset,
        method=method,
        metrics={"auc": auc, "mae": 1.0 - auc, "frames_used": 3},
        curves={},
        provenance=Provenance(dataset_content_hash="h", seed=seed),
    )
    return r.save(folder / f"{method}_{dataset}_{seed}.json")


def test_pivot_command_and_latex_that_compiles(tmp_path: Path) -> None:
    """The LaTeX of both table shapes compiles with pdflatex + booktabs (skipped without TeX)."""
    import shutil
    import subprocess

    for seed, delta in enumerate((0.0, 0.02, -0.01)):
        _seeded(tmp_path, "isl_v2", "office", 0.9 + delta, seed)
        _seeded(tmp_path, "bms", "office", 0.7 + delta, seed)
        _seeded(tmp_path, "isl_v2", "rgbd_scenes", 0.8 + delta, seed)
    _seeded(tmp_path, "cam & co", "rgbd_scenes", 0.85, 0)
    runner = CliRunner()
    pivot = tmp_path / "pivot.tex"
    result = runner.invoke(
        main,
        ["leaderboard", str(tmp_path), "--metric", "auc", "--format", "latex", "-o", str(pivot)],
    )
    assert result.exit_code == 0, result.output
    text = pivot.read_text()
    assert (
        r"isl\_v2 & $\mathbf{0.903 \pm 0.015\,(3)}$ & \underline{$0.803 \pm 0.015\,(3)$} \\" in text
    )
    assert r"cam \& co" in text
    tables = tmp_path / "tables.tex"
    result = runner.invoke(
        main, ["leaderboard", str(tmp_path), "--format", "latex", "-o", str(tables)]
    )
    assert result.exit_code == 0, result.output
    result = runner.invoke(main, ["leaderboard", str(tmp_path), "--metric", "nope"])
    assert result.exit_code == 1 and result.output.startswith("error: --metric nope")
    if shutil.which("pdflatex") is None:
        pytest.skip("pdflatex is not installed (the LaTeX text was checked above)")
    doc = tmp_path / "doc.tex"
    doc.write_text(
        "\\documentclass{article}\n\\usepackage{booktabs}\n\\begin{document}\n"
        "\\input{pivot.tex}\n\\input{tables.tex}\n\\end{document}\n"
    )
    run = subprocess.run(
        ["pdflatex", "-interaction=nonstopmode", "-halt-on-error", doc.name],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert run.returncode == 0, run.stdout[-2000:]
    assert (tmp_path / "doc.pdf").stat().st_size > 1000
