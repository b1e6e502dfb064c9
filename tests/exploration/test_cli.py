from __future__ import annotations

import json
from pathlib import Path

from click.testing import CliRunner

from rliac_data.converters import write_native
from rliac_data.synth import generate
from rliac_eval.cli import main


def test_exploration_cli_end_to_end_resumes_and_imports_logs(tmp_path: Path) -> None:
    data = tmp_path / "short.mcap"
    building = generate("short-corridor", frames=50, seed=1, size=(64, 48))
    write_native("mcap", building, data, quiet=True)
    out = tmp_path / "out"
    args = [
        "exploration", str(data), "--strategy", "rliac,random", "-s", "offline",
        "--runs", "2", "--steps", "12", "--out", str(out), "--learner", "sgd",
        "--samples-per-frame", "50", "--log-format", "reference", "-q",
        "--learner-param", "alpha=0.001",
    ]  # fmt: skip
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    assert "| rliac |" in res.output and "results:" in res.output
    for name in ("error_curves.png", "time_allocation.png", "regions.png", "table.md"):
        assert (out / name).exists()
    logs = sorted((out / "runs").glob("*.log"))
    assert len(logs) == 6
    results = json.loads((out / "report" / "exploration_results.json").read_text())
    # <out>/*.json are shared-schema results, one per strategy (the leaderboard's input)
    assert sorted(p.name for p in out.glob("*.json")) == [
        "exploration-offline.json", "exploration-random.json", "exploration-rliac.json"
    ]  # fmt: skip
    assert results["parameters"]["steps"] == 12 and len(results["runs"]) == 6
    assert results["runs"][0]["spec"]["learner"] == {"name": "sgd", "params": {"alpha": 0.001}}
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.csv")}
    # a second call resumes (nothing re-run) and plots an imported reference log beside the runs
    res2 = CliRunner().invoke(main, [*args, "--import-log", str(logs[0])])
    assert res2.exit_code == 0, res2.output
    assert {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.csv")} == stamps
    assert f"| log:{logs[0].stem} |" in res2.output


def test_exploration_cli_errors_are_one_line(tmp_path: Path) -> None:
    res = CliRunner().invoke(
        main, ["exploration", str(tmp_path / "x.mcap"), "--out", str(tmp_path), "-q"]
    )
    assert res.exit_code == 1
    assert res.output.startswith("error: ") and "no such dataset" in res.output
    res = CliRunner().invoke(
        main, ["exploration", "long-corridor", "-s", "nope", "--out", str(tmp_path)]
    )
    assert res.exit_code == 2 and "unknown strategies" in res.output
