"""Fixtures of the Washington tests."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from rliac_data.camera import Camera


def _camera_profile(camera: Camera, path: Path) -> Path:
    """A profile holding only ``[camera]``: the generator's intrinsics over the release's."""
    path.write_text(
        f"[camera]\nwidth = {camera.width}\nheight = {camera.height}\n"
        f"fx = {camera.fx}\nfy = {camera.fy}\ncx = {camera.cx}\ncy = {camera.cy}\n"
    )
    return path


@pytest.fixture(scope="session")
def profile_for() -> Callable[[Camera, Path], Path]:
    """Writes a Washington profile whose camera is the given one (the rest stays the default)."""
    return _camera_profile
