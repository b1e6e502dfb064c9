"""Datasets of the annotation tests: a generated room with its truth, and the same come alone."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from click.testing import CliRunner

from rliac_data import DatasetWriter, open_dataset
from rliac_data.cli import main

#: Image size of the test room (px).
WIDTH, HEIGHT = 320, 240


@pytest.fixture(scope="session")
def room(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The synthetic room, 30 frames of 320x240, with its ground truth and eval split.

    The plain look: the bootstrap's quality thresholds (test_bootstrap) were measured on it.
    """
    path = tmp_path_factory.mktemp("room") / "room.mcap"
    args = ["synth", str(path), "--building", "room", "--frames", "30", "--style", "plain"]
    result = CliRunner().invoke(main, [*args, "--size", f"{WIDTH}x{HEIGHT}", "-q"])
    assert result.exit_code == 0, result.output
    return path


@pytest.fixture(scope="session")
def bare_room(room: Path) -> Path:
    """The room as a recording that came alone: no ground truth, areas or eval split."""
    path = room.with_name("bare.mcap")
    with (
        open_dataset(room) as ds,
        DatasetWriter(
            path, dataset_name="bare-room", camera=ds.camera, segmentation_profile="tabletop"
        ) as w,
    ):
        for f in ds.iter_frames(fields=("rgb", "depth_mm", "pose_map_camera")):
            w.write_frame(replace(f, gt_saliency=None, gt_boxes=None, area=None))
    return path
