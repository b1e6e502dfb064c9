"""End to end on the synthetic generator's output: synth -> segment -> saliency -> leaderboard."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from rliac_data.cli import main as data_main
from rliac_eval.cli import main as eval_main


@pytest.fixture(scope="module")
def room(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("synth")
    base, seg = folder / "room.mcap", folder / "room.seg.mcap"
    runner = CliRunner()
    args = ["synth", str(base), "--building", "room", "--frames", "8", "--size", "160x120"]
    result = runner.invoke(data_main, [*args, "--seed", "1"])
    assert result.exit_code == 0, result.output
    result = runner.invoke(data_main, ["segment", str(base), "-o", str(seg)])
    assert result.exit_code == 0, result.output
    return base, seg


def test_builtins_on_a_synthetic_room(room: tuple[Path, Path], tmp_path: Path) -> None:
    base, seg = room
    out = tmp_path / "res"
    runner = CliRunner()
    args = ["saliency", str(base), str(seg), "-b", "all", "--split", "all", "-o", str(out), "-q"]
    result = runner.invoke(eval_main, args)
    assert result.exit_code == 0, result.output
    table = result.stdout.splitlines()[1:-1]  # header, one row per method, results line
    assert {line.split()[0] for line in table} == {"bms", "spectral", "finegrained", "segmentation"}
    result = runner.invoke(eval_main, ["leaderboard", str(out), "--format", "csv"])
    assert result.exit_code == 0, result.output
    rows = result.stdout.strip().splitlines()
    assert rows[0].startswith("task,dataset,method,metric,value,std,n")
    aucs = {r.split(",")[2]: float(r.split(",")[4]) for r in rows[1:] if r.split(",")[3] == "auc"}
    assert set(aucs) == {"bms", "spectral", "finegrained", "segmentation"}
    assert all(0.0 <= a <= 1.0 for a in aucs.values())
