"""Fixtures of the saliency tests."""

from __future__ import annotations

from pathlib import Path

import pytest
from eval_saliency.saliency_fixtures import write_dataset

from rliac_data.frame import Frame


@pytest.fixture
def dataset(tmp_path: Path) -> tuple[Path, list[Frame]]:
    """(path, frames) of a 6-frame 160x120 dataset with 4 eval frames."""
    path = tmp_path / "boxes.mcap"
    return path, write_dataset(path)
