"""Fixtures of the box tests: one hand-made dataset and one synthetic room per session."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner
from eval_boxes.box_fixtures import write_dataset, write_oracle, write_segmentation

from rliac_data.cli import main as data_main
from rliac_data.frame import Frame

#: EdgeBoxes settings for 160x120 frames (the default minimum area is meant for 640x480).
SMALL_EB = {"min_box_area": 200.0}


@pytest.fixture(scope="session")
def lab(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path, list[Frame]]:
    """(dataset, segmentation layer, oracle map folder, frames) of the hand-made dataset."""
    folder = tmp_path_factory.mktemp("lab")
    frames = write_dataset(folder / "lab.mcap")
    seg = write_segmentation(folder / "lab.seg.mcap", folder / "lab.mcap", frames)
    oracle = write_oracle(folder / "oracle", frames)
    return folder / "lab.mcap", seg, oracle, frames


@pytest.fixture(scope="session")
def room(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(dataset, segmentation layer) of a generated 16-frame room at 320x240."""
    folder = tmp_path_factory.mktemp("room")
    base, seg = folder / "room.mcap", folder / "room.seg.mcap"
    runner = CliRunner()
    args = ["synth", str(base), "--building", "room", "--frames", "16", "--size", "320x240"]
    result = runner.invoke(data_main, args)
    assert result.exit_code == 0, result.output
    result = runner.invoke(data_main, ["segment", str(base), "-o", str(seg)])
    assert result.exit_code == 0, result.output
    return base, seg
