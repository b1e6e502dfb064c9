"""Shared small buildings for the generator tests (small images, few frames)."""

from __future__ import annotations

import numpy as np
import pytest

from rliac_data.synth import SyntheticBuilding, generate

SIZE = (160, 120)


@pytest.fixture(scope="session")
def office() -> SyntheticBuilding:
    return generate("office", frames=120, seed=0, size=SIZE)


@pytest.fixture(scope="session")
def room() -> SyntheticBuilding:
    return generate("room", frames=30, seed=0, size=SIZE)


@pytest.fixture(scope="session")
def short_corridor() -> SyntheticBuilding:
    return generate("short-corridor", frames=60, seed=0, size=SIZE)


@pytest.fixture(scope="session")
def size() -> tuple[int, int]:
    return SIZE


def _visible_frames(
    b: SyntheticBuilding, center_m: tuple[float, float, float]
) -> list[tuple[str, int]]:
    """(sequence, index) of frames whose camera sees the point ``center_m`` (m, map) within 3 m."""
    out = []
    p = np.array([*center_m, 1.0])
    for s in b.sequences:
        inv = np.linalg.inv(s.poses)
        pc = (inv @ p)[:, :3]
        z = pc[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = b.camera.fx * pc[:, 0] / z + b.camera.cx
            v = b.camera.fy * pc[:, 1] / z + b.camera.cy
        ok = (z > 0.6) & (z < 3.0) & (u > 10) & (u < b.camera.width - 10)
        ok &= (v > 10) & (v < b.camera.height - 10)
        out += [(s.name, int(i)) for i in np.flatnonzero(ok)]
    return out


@pytest.fixture(scope="session")
def visible_frames():  # type: ignore[no-untyped-def]
    return _visible_frames
