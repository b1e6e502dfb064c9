"""Hand-made frames for the box tests, written with the real DatasetWriter.

Each 160x120 frame holds three flat-coloured rectangles (the objects, 1.5 m
away) on a smooth grey gradient (3 m away); the ground-truth boxes are the
rectangles; a segmentation layer holds one SegBox per object plus a rejected
candidate; an oracle map (the objects at 255) can be written as PNGs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rliac_data.camera import Camera
from rliac_data.frame import Box, Frame
from rliac_data.mcap.reader import open_dataset
from rliac_data.mcap.writer import DatasetWriter

W, H = 160, 120
N_FRAMES = 6
EVAL = ("lab/lab_1", "lab/lab_2", "lab/lab_4", "lab/lab_5")
COLOURS = ((200, 40, 40), (40, 180, 60), (40, 60, 200))


def object_boxes(k: int) -> list[tuple[int, int, int, int]]:
    """The three rectangles of frame ``k`` as (x0, y0, x1, y1) px."""
    rng = np.random.default_rng(100 + k)
    out = []
    for i in range(3):
        x0 = 8 + 50 * i + int(rng.integers(0, 8))
        y0 = int(rng.integers(10, 60))
        out.append((x0, y0, x0 + int(rng.integers(30, 40)), y0 + int(rng.integers(30, 45))))
    return out


def make_frame(k: int) -> Frame:
    """Frame ``k`` with its ground-truth boxes."""
    ramp = np.linspace(90, 150, W, dtype=np.float32)[None, :, None]
    rgb = np.repeat(np.repeat(ramp, H, axis=0), 3, axis=2).astype(np.uint8)
    depth = np.full((H, W), 3000, np.uint16)
    gt = np.zeros((H, W), np.uint8)
    boxes = []
    for i, (x0, y0, x1, y1) in enumerate(object_boxes(k)):
        rgb[y0:y1, x0:x1] = COLOURS[i]
        depth[y0:y1, x0:x1] = 1500
        gt[y0:y1, x0:x1] = 255
        boxes.append(Box(x0, y0, x1, y1, label=f"object_{i}", instance=f"o{i}"))
    return Frame(
        name=f"lab/lab_{k}",
        stamp_ns=1_000_000_000 + k * 200_000_000,
        rgb=rgb,
        depth_mm=depth,
        gt_saliency=gt,
        gt_boxes=tuple(boxes),
    )


def write_dataset(path: Path, *, n: int = N_FRAMES, no_boxes: tuple[int, ...] = ()) -> list[Frame]:
    """Write the dataset at ``path`` (frames in ``no_boxes`` without ground-truth boxes)."""
    frames = [make_frame(k) for k in range(n)]
    with DatasetWriter(path, dataset_name="lab", camera=Camera.kinect(W, H)) as w:
        for k, frame in enumerate(frames):
            if k in no_boxes:
                frame = Frame(
                    frame.name,
                    frame.stamp_ns,
                    frame.rgb,
                    frame.depth_mm,
                    gt_saliency=frame.gt_saliency,
                )
            w.write_frame(frame)
        w.set_eval_split([f.name for f in frames if f.name in EVAL])
    return frames


def write_segmentation(path: Path, dataset: Path, frames: list[Frame]) -> Path:
    """A segmentation layer: one kept SegBox per object and one rejected wide candidate."""
    with (
        open_dataset(dataset) as ds,
        DatasetWriter.layer(path, source=ds, layer_name="segmentation") as w,
    ):
        for frame in frames:
            assert frame.gt_boxes is not None
            kept = [Box(*b.as_xyxy(), label="object", score=1.0) for b in frame.gt_boxes]
            rejected = Box(0, 100, 160, 120, label="too_large", score=0.0)
            mask = np.zeros((H, W), np.uint8)
            w.write_layer(
                frame.name, frame.stamp_ns, segmentation=mask, seg_boxes=[rejected, *kept]
            )
    return path


def write_oracle(folder: Path, frames: list[Frame]) -> Path:
    """The ground-truth masks as maps ``folder/<frame name>.png``."""
    import cv2

    for frame in frames:
        assert frame.gt_saliency is not None
        path = folder / (frame.name + ".png")
        path.parent.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(path), frame.gt_saliency)
    return folder
