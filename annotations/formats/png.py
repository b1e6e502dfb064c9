"""A folder of PNG masks: ``<frame name>.png`` (mono8 255 / 0 / 128) and an index.

The index, ``annotations.json``, is what ``rliac-eval saliency
--annotations`` reads (``{"masks": {"<frame name>": "<png>"}}``), with the
boxes and areas beside (``"boxes"``, ``"areas"``), which that command
ignores. A folder of PNGs without an index is read too: each file's path in
the folder, less ``.png``, is its frame name, and it has no boxes.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rliac_data.annotations.file import split_mask
from rliac_data.annotations.formats import Codec, Exported, Imported, read_json
from rliac_data.errors import DatasetError
from rliac_data.files import read_png, write_png
from rliac_data.frame import Box

INDEX = "annotations.json"


def detect(path: Path) -> bool:
    """A folder holding an ``annotations.json`` index, or PNG files."""
    if path.is_file():
        return path.name == INDEX
    return path.is_dir() and ((path / INDEX).is_file() or any(path.rglob("*.png")))


def _read_mask(path: Path) -> np.ndarray:
    mask = read_png(path, kind="mono8")
    split_mask(mask, where=str(path))  # 255 / 0 / 128 only
    return mask


def read(path: Path) -> list[Imported]:
    """The masks of a PNG folder (or of its ``annotations.json``)."""
    folder = path.parent if path.is_file() else path
    index = folder / INDEX
    if index.is_file():
        doc = read_json(index, "mask index")
        if not isinstance(doc, dict) or not isinstance(doc.get("masks"), dict):
            msg = f'{index}: expected {{"masks": {{"<frame name>": "<png>"}}}}'
            raise DatasetError(msg)
        boxes = doc.get("boxes") or {}
        areas = doc.get("areas") or {}
        items = [(str(name), folder / str(rel)) for name, rel in doc["masks"].items()]
    else:
        boxes, areas = {}, {}
        items = [
            (str(p.relative_to(folder).with_suffix("")), p) for p in sorted(folder.rglob("*.png"))
        ]
    out = []
    for name, png in items:
        mask = _read_mask(png)
        h, w = mask.shape
        raw = boxes.get(name)
        found = None if raw is None else tuple(Box.from_json(b) for b in raw)
        out.append(Imported(name, w, h, mask, found, areas.get(name)))
    return out


def write(frames: Sequence[Exported], dataset: str, out: Path) -> None:
    """Write ``frames`` as ``out/<frame name>.png`` and ``out/annotations.json``."""
    out.mkdir()
    masks, boxes, areas = {}, {}, {}
    for f in frames:
        rel = f"{f.name}.png"
        write_png(out / rel, f.mask)
        masks[f.name] = rel
        if f.boxes is not None:
            boxes[f.name] = [b.to_json() for b in f.boxes]
        if f.area:
            areas[f.name] = f.area
    doc = {"dataset": dataset, "masks": masks, "boxes": boxes, "areas": areas}
    (out / INDEX).write_text(json.dumps(doc, indent=1), encoding="utf-8")


CODEC = Codec("png", detect, read, write, folder=True)

__all__ = ["CODEC", "INDEX", "read", "write"]
