"""``rliac-eval leaderboard`` through click."""

from __future__ import annotations

from pathlib import Path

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
