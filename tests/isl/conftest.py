"""Fixtures of the ISL tests: tiny synthetic RGB + segmentation sequences."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from rliac_data.frame import Frame
from rliac_data.schema import NOT_SALIENT, SALIENT, UNAVAILABLE, UNDETERMINED

Scene = Callable[..., Frame]


def scene(i: int, *, width: int = 160, height: int = 120, seq: str = "room") -> Frame:
    """A floor/wall view with 3 coloured objects (salient) and a wall poster (not salient).

    The segmentation marks objects 255, floor and wall 0, the poster 0, a top
    band 75 (unavailable) and a one-pixel ring around objects 125.
    """
    rng = np.random.default_rng(i)
    h, w = height, width
    rgb = np.empty((h, w, 3), np.float64)
    rgb[:] = (120.0, 115.0, 110.0)  # floor
    rgb[: h // 3] = (205.0, 200.0, 185.0)  # wall
    rgb += rng.normal(0.0, 4.0, rgb.shape)
    labels = np.full((h, w), NOT_SALIENT, np.uint8)
    px = int(rng.integers(0, w - w // 6))
    rgb[h // 30 : h // 4, px : px + w // 6] = rng.integers(0, 256, 3)  # poster
    for _ in range(3):
        s = int(rng.integers(h // 8, h // 4))
        y0 = int(rng.integers(h // 3 + 2, h - s - 1))
        x0 = int(rng.integers(1, w - s - 1))
        colour = rng.integers(0, 256, 3)
        labels[y0 - 1 : y0 + s + 1, x0 - 1 : x0 + s + 1] = UNDETERMINED
        labels[y0 : y0 + s, x0 : x0 + s] = SALIENT
        rgb[y0 : y0 + s, x0 : x0 + s] = colour
        rgb[y0 : y0 + s : 3, x0 : x0 + s] *= 0.7  # striped texture
    labels[: h // 30] = UNAVAILABLE
    return Frame(
        name=f"{seq}/{seq}_{i}",
        stamp_ns=1_000_000_000 + 200_000_000 * i,
        rgb=np.clip(rgb, 0, 255).astype(np.uint8),
        depth_mm=np.full((h, w), 1500, np.uint16),
        segmentation=labels,
    )


@pytest.fixture
def make_scene() -> Scene:
    """The :func:`scene` maker (frame i of a sequence, any size)."""
    return scene


@pytest.fixture
def frames() -> list[Frame]:
    """30 training frames of one sequence."""
    return [scene(i) for i in range(30)]


@pytest.fixture
def held_out() -> list[Frame]:
    """4 other frames."""
    return [scene(1000 + i) for i in range(4)]
