"""Small hand-made environments and pixel caches for the exploration tests."""

from __future__ import annotations

import numpy as np
import pytest

from rliac_eval.exploration.environment import Environment, environment_from_layout
from rliac_eval.exploration.pixels import PixelCache


def grid_layout(rows: int, cols: int, frames_per_region: int = 4, spacing_m: float = 5.0) -> dict:
    """A rows x cols lattice of regions; the last column is a 'corridor'."""
    centroids = {}
    edges = []
    frame_region = {}
    area = {}
    for r in range(rows):
        for c in range(cols):
            i = r * cols + c
            centroids[i] = (c * spacing_m, r * spacing_m)
            area[i] = "corridor" if c == cols - 1 else "room"
            if c + 1 < cols:
                edges.append((i, i + 1, "right"))
            if r + 1 < rows:
                edges.append((i, i + cols, "up"))
            for k in range(frames_per_region):
                frame_region[f"r{i}/f{k}"] = i
    return {
        "centroids_m": centroids,
        "edges": edges,
        "frame_region": frame_region,
        "region_area": area,
    }


def toy_env(rows: int = 2, cols: int = 3, frames_per_region: int = 4) -> Environment:
    layout = grid_layout(rows, cols, frames_per_region)
    names = list(layout["frame_region"])
    eval_names = [n for n in names if n.endswith("/f0")]
    rng = np.random.default_rng(1)
    pos = np.array([layout["centroids_m"][layout["frame_region"][n]] for n in names], dtype=float)
    pos += rng.uniform(-1, 1, pos.shape)
    return environment_from_layout(
        "toy", layout=layout, frame_names=names, positions_m=pos, eval_names=eval_names
    )


def toy_pixels(env: Environment, k: int = 60, d: int = 3, seed: int = 0) -> PixelCache:
    """Separable features: salient pixels have mean +1, others -1; corridors have no salient pixel."""
    rng = np.random.default_rng(seed)
    f = len(env.frame_names)
    labels = np.zeros((f, k), dtype=np.int8)
    for i in range(f):
        region = env.frame_region[i]
        if env.region_area[region] != "corridor":
            labels[i, : k // 3] = 1
    labels[:, -5:] = -1
    feats = rng.normal(0, 0.8, (f, k, d)).astype(np.float32)
    feats += np.where(labels == 1, 1.0, -1.0)[..., None].astype(np.float32)
    grid = np.arange(0, k, 3)  # stands for the reference code's fixed sampling grid
    return PixelCache(
        env.frame_names,
        feats,
        labels,
        "toy",
        grid_features=feats[:, grid].copy(),
        grid_labels=labels[:, grid].copy(),
    )


@pytest.fixture
def env() -> Environment:
    return toy_env()


@pytest.fixture
def pixels(env: Environment) -> PixelCache:
    return toy_pixels(env)
