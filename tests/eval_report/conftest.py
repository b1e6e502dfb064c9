"""The report tests' pipeline, built once per session."""

from __future__ import annotations

import pytest
from eval_report.report_fixtures import Pipeline, build_pipeline


@pytest.fixture(scope="session")
def pipeline(tmp_path_factory: pytest.TempPathFactory) -> Pipeline:
    """Room of 40 frames at 160x120: segmentation, BMS maps saved as 'isl', saliency, boxes."""
    return build_pipeline(tmp_path_factory.mktemp("pipeline"))
