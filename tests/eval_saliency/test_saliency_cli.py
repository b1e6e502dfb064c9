"""``rliac-eval saliency`` and ``rliac-eval predict`` through click."""

from __future__ import annotations

import json
from pathlib import Path

from click.testing import CliRunner
from eval_saliency.saliency_fixtures import write_maps

from rliac_data.frame import Frame
from rliac_eval.cli import main
from rliac_eval.results import load_results


def test_saliency_command(dataset: tuple[Path, list[Frame]], tmp_path: Path) -> None:
    path, frames = dataset
    write_maps(tmp_path / "maps", frames)
    out = tmp_path / "res"
    args = ["saliency", str(path), "-m", f"noisy={tmp_path / 'maps'}", "-b", "spectral"]
    result = CliRunner().invoke(main, [*args, "--out", str(out), "-q"])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0].split()[:3] == ["method", "AUC", "mean"]
    assert lines[1].split()[0] == "noisy"  # the better method first
    assert {p.name for p in out.iterdir()} == {
        "roc.csv",
        "roc.png",
        "saliency_boxes_noisy.json",
        "saliency_boxes_noisy.frames.npz",
        "saliency_boxes_spectral.json",
        "saliency_boxes_spectral.frames.npz",
    }
    assert load_results(out / "saliency_boxes_noisy.json").metrics["frames_used"] == 4
    result = CliRunner().invoke(main, [*args, "--out", str(out), "-q", "--json"])
    records = json.loads(result.stdout)
    assert [r["method"] for r in records] == ["noisy", "spectral"]
    assert records[0]["frames"] == 4 and 0.5 < records[0]["AUC"] <= 1.0


def test_saliency_command_errors_are_one_line(
    dataset: tuple[Path, list[Frame]], tmp_path: Path
) -> None:
    path, frames = dataset
    write_maps(tmp_path / "maps", frames[:2])
    runner = CliRunner()
    result = runner.invoke(
        main, ["saliency", str(path), "-m", f"m={tmp_path / 'maps'}", "-o", str(tmp_path / "o")]
    )
    assert result.exit_code == 1
    assert result.output.startswith("error: method m: no map for 3 of 4 eval frames")
    assert "Traceback" not in result.output
    result = runner.invoke(main, ["saliency", str(path), "-b", "nope", "-o", str(tmp_path / "o")])
    assert result.exit_code == 1
    assert "Unknown saliency method 'nope'" in result.output
    result = runner.invoke(main, ["saliency", str(path), "-o", str(tmp_path / "o")])
    assert result.exit_code == 1
    assert "at least one method" in result.output


def test_predict_command(dataset: tuple[Path, list[Frame]], tmp_path: Path) -> None:
    path, _ = dataset
    out = tmp_path / "bms"
    result = CliRunner().invoke(
        main, ["predict", str(path), "-m", "bms", "-p", "opening=3", "--bits", "16", "-o", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert "4 maps of bms written (16-bit PNG)" in result.output
    import cv2

    smap = cv2.imread(str(out / "room" / "room_1.png"), cv2.IMREAD_UNCHANGED)
    assert smap.dtype.name == "uint16" and smap.shape == (120, 160)
    result = CliRunner().invoke(main, ["predict", str(path), "-m", "bms", "-p", "x", "-o", "o"])
    assert result.exit_code == 2 and "expected KEY=VALUE" in result.output  # a usage error
    result = CliRunner().invoke(
        main, ["predict", str(path), "-m", "bms", "-p", "sigma=2", "-o", "o"]
    )
    assert result.exit_code == 1
    assert "method bms: got an unexpected keyword argument 'sigma'" in result.output
    assert "its parameters are: step, opening, dilation, max_side, variant" in result.output
