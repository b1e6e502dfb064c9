"""Helpers of the saliency tests: a small dataset written with the real DatasetWriter."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rliac_data.camera import Camera
from rliac_data.frame import Frame
from rliac_data.mcap.writer import DatasetWriter

W, H = 160, 120
N_FRAMES = 6
EVAL = ("room/room_1", "room/room_2", "room/room_4", "room/room_5")


def make_frame(k: int, rng: np.random.Generator) -> Frame:
    """A frame with one coloured box (salient) and a 128 ignore ring around it."""
    rgb = np.clip(rng.normal(110, 6, (H, W, 3)), 0, 255).astype(np.uint8)
    x0, y0 = int(rng.integers(20, 90)), int(rng.integers(20, 60))
    w, h = int(rng.integers(25, 45)), int(rng.integers(20, 35))
    rgb[y0 : y0 + h, x0 : x0 + w] = (200, 40 + 20 * k, 40)
    gt = np.zeros((H, W), np.uint8)
    gt[max(0, y0 - 2) : y0 + h + 2, max(0, x0 - 2) : x0 + w + 2] = 128
    gt[y0 : y0 + h, x0 : x0 + w] = 255
    depth = np.full((H, W), 2500, np.uint16)
    depth[y0 : y0 + h, x0 : x0 + w] = 1500
    return Frame(
        name=f"room/room_{k}",
        stamp_ns=1_000_000_000 + k * 200_000_000,
        rgb=rgb,
        depth_mm=depth,
        gt_saliency=gt,
    )


def write_dataset(path: Path, *, n: int = N_FRAMES, seed: int = 0) -> list[Frame]:
    """Write the dataset at ``path`` and return its frames."""
    rng = np.random.default_rng(seed)
    frames = [make_frame(k, rng) for k in range(n)]
    with DatasetWriter(path, dataset_name="boxes", camera=Camera.kinect(W, H)) as w:
        for frame in frames:
            w.write_frame(frame)
        w.set_eval_split([f.name for f in frames if f.name in EVAL])
    return frames


def write_maps(folder: Path, frames: list[Frame], *, noise: float = 40.0, seed: int = 1) -> None:
    """Noisy 8-bit maps of the ground truth as ``folder/<frame name>.png``."""
    import cv2

    rng = np.random.default_rng(seed)
    for frame in frames:
        assert frame.gt_saliency is not None
        base = (frame.gt_saliency == 255) * 120.0 + 60.0
        smap = np.clip(base + rng.normal(0, noise, base.shape), 0, 255).astype(np.uint8)
        path = folder / (frame.name + ".png")
        path.parent.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(path), smap)
