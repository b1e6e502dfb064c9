"""Shared fixtures: small datasets written with the real writer."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fresh_env import FreshEnv, build_dists, make_fresh_env
from hypothesis import settings

from rliac_data.camera import Camera
from rliac_data.frame import Box, Frame
from rliac_data.grid import OccupancyGrid
from rliac_data.mcap.writer import DatasetWriter
from rliac_eval.report import CHROMIUM_FLAGS

# No hypothesis deadline anywhere: these machines are shared and noisy, a first example pays for
# numba's compilation, and speed is measured in benchmarks/, never in unit tests.
settings.register_profile("rliac", deadline=None)
settings.load_profile("rliac")


def make_frames(n: int, *, width: int = 64, height: int = 48, seed: int = 0) -> list[Frame]:
    """``n`` frames of random rgb/depth with poses, GT and boxes (5 Hz stamps)."""
    rng = np.random.default_rng(seed)
    frames = []
    for i in range(n):
        pose = np.eye(4)
        pose[:3, 3] = [0.1 * i, 0.05 * i, 1.0]
        gt = np.zeros((height, width), np.uint8)
        gt[10:20, 5:25] = 255
        gt[0, :] = 128
        frames.append(
            Frame(
                name=f"seq/seq_{i}",
                stamp_ns=1_000_000_000 + i * 200_000_000,
                rgb=rng.integers(0, 256, (height, width, 3), dtype=np.uint8),
                depth_mm=rng.integers(0, 65536, (height, width), dtype=np.uint16),
                pose_map_camera=pose,
                gt_saliency=gt,
                gt_boxes=(Box(5, 10, 25, 20, "mug", 1.0, "mug_1"),),
                area="lab" if i % 2 else "corridor",
            )
        )
    return frames


@pytest.fixture(scope="session")
def built_dists(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(wheel, sdist) of the checkout, built once a session by ``python -m build``."""
    return build_dists(tmp_path_factory.mktemp("dist"))


@pytest.fixture(scope="session")
def fresh_env(tmp_path_factory: pytest.TempPathFactory, built_dists: tuple[Path, Path]) -> FreshEnv:
    """rliac installed from its wheel into a new venv outside the checkout (tests/fresh_env.py);
    the wheel test and the plug-in test share it."""
    return make_fresh_env(tmp_path_factory.mktemp("fresh-env"), built_dists[0])


#: Debian's chromium, driven by Playwright (its own browser download does not work here).
CHROMIUM = "/usr/bin/chromium"


@pytest.fixture(scope="session")
def browser() -> Iterator[Any]:
    """One headless chromium for the session (skips when Playwright or chromium is missing)."""
    sync_api = pytest.importorskip("playwright.sync_api")
    if not Path(CHROMIUM).exists():
        pytest.skip(f"{CHROMIUM} missing (scripts/setup.sh installs chromium)")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=list(CHROMIUM_FLAGS))
        yield b
        b.close()


class CachedBuilding:
    """A real generated building whose views are rendered once for all tests."""

    def __init__(self, building: Any) -> None:
        self._b = building
        self._views = list(building.views())

    def __getattr__(self, name: str) -> Any:
        return getattr(self._b, name)

    def views(self) -> Any:
        return iter(self._views)


@pytest.fixture
def small_camera() -> Camera:
    """Kinect intrinsics scaled to 64x48 px."""
    return Camera.kinect(64, 48)


@pytest.fixture
def write_dataset(tmp_path: Path, small_camera: Camera) -> Callable[..., Path]:
    """Write ``n`` frames to ``tmp_path/name`` and return the path."""

    def write(n: int = 5, name: str = "small.mcap", seed: int = 0) -> Path:
        path = tmp_path / name
        frames = make_frames(n, width=small_camera.width, height=small_camera.height, seed=seed)
        grid = OccupancyGrid(np.full((20, 30), -1, np.int8), 0.05, -0.5, -0.5)
        with DatasetWriter(path, dataset_name="small", camera=small_camera) as w:
            w.write_map(grid)
            for f in frames:
                w.write_frame(f)
            w.set_eval_split([frames[-1].name])
        return path

    return write
