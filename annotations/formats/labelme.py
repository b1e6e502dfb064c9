"""LabelMe JSON: a folder of one ``<frame name>.json`` per image.

Written per frame: a ``mask`` shape labelled ``salient`` (``points`` = the
top-left and bottom-right pixels of its tight box, inclusive as LabelMe has
them, ``mask`` = base64 PNG of the crop), a ``mask`` shape labelled
``__ignore__`` (LabelMe's own name of the region to ignore) and one
``rectangle`` per box (its instance in ``description``); ``imagePath`` is the
image file beside the JSON (``<frame>.png``). Read: ``mask`` shapes, and
``polygon`` shapes rasterised by OpenCV (LabelMe itself draws them with
Pillow: a boundary pixel may differ), ``rectangle`` shapes as boxes.
Frames are matched by the JSON file's path in the folder.
"""

from __future__ import annotations

import base64
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from rliac_data import schema
from rliac_data.annotations.formats import (
    IGNORE_LABEL,
    Codec,
    Exported,
    Imported,
    boxes_or_none,
    compose,
    fill_polygons,
    read_json,
    tight_box,
)
from rliac_data.errors import DatasetError
from rliac_data.frame import Box

#: LabelMe's label of the region to ignore (``labelme2voc`` maps it to -1).
LABELME_IGNORE = "__ignore__"
VERSION = "5.5.0"


def _is_labelme(doc: object) -> bool:
    return isinstance(doc, dict) and "shapes" in doc and "imagePath" in doc


def _files(path: Path) -> list[Path]:
    if path.is_file():
        return [path]
    return sorted(p for p in path.rglob("*.json") if not p.name.startswith("."))


def detect(path: Path) -> bool:
    """A LabelMe JSON file, or a folder whose JSON files are LabelMe's."""
    files = _files(path) if path.exists() else []
    if not files or (path.is_dir() and (path / "annotations.json").exists()):
        return False
    try:
        return all(_is_labelme(read_json(f, "LabelMe file")) for f in files[:3])
    except DatasetError:
        return False


def _mask_of(shape: dict[str, Any], w: int, h: int, where: str) -> np.ndarray:
    (x0, y0), (x1, y1) = shape["points"][:2]
    x0, y0, x1, y1 = (round(float(v)) for v in (x0, y0, x1, y1))
    data = np.frombuffer(base64.b64decode(shape["mask"]), np.uint8)
    crop = cv2.imdecode(data, cv2.IMREAD_UNCHANGED)
    if crop is None:
        msg = f"{where}: the mask of a {shape.get('label')!r} shape is not a readable PNG"
        raise DatasetError(msg)
    if crop.ndim == 3:
        crop = crop[:, :, 0]
    if crop.shape != (y1 - y0 + 1, x1 - x0 + 1) or x0 < 0 or y0 < 0 or x1 >= w or y1 >= h:
        msg = f"{where}: a mask of {crop.shape[1]}x{crop.shape[0]} does not fit its points"
        raise DatasetError(msg)
    out = np.zeros((h, w), bool)
    out[y0 : y1 + 1, x0 : x1 + 1] = crop > 0
    return out


def read(path: Path) -> list[Imported]:
    """The images of a LabelMe JSON file or folder."""
    out = []
    for f in _files(path):
        doc = read_json(f, "LabelMe file")
        if not _is_labelme(doc):
            msg = f"{f}: not a LabelMe file (expected 'shapes' and 'imagePath')"
            raise DatasetError(msg)
        assert isinstance(doc, dict)
        try:
            w, h = int(doc["imageWidth"]), int(doc["imageHeight"])
            key = str(f.relative_to(path).with_suffix("")) if path.is_dir() else doc["imagePath"]
            salient = np.zeros((h, w), bool)
            ignore = np.zeros((h, w), bool)
            boxes: list[Box] = []
            has_mask = False
            for shape in doc["shapes"]:
                kind = shape.get("shape_type") or "polygon"
                label = str(shape.get("label", ""))
                is_ignore = label in (LABELME_IGNORE, IGNORE_LABEL)
                if kind == "rectangle":
                    (x0, y0), (x1, y1) = shape["points"][:2]
                    box = Box(
                        min(x0, x1),
                        min(y0, y1),
                        max(x0, x1),
                        max(y0, y1),
                        label,
                        instance=str(shape.get("description") or ""),
                    )
                    boxes.append(box)
                    continue
                if kind == "mask":
                    region = _mask_of(shape, w, h, str(f))
                elif kind == "polygon":
                    flat = [float(c) for p in shape["points"] for c in p]
                    region = fill_polygons(w, h, [flat])
                else:
                    continue  # points, lines, circles: not a region of ours
                has_mask = True
                if is_ignore:
                    ignore |= region
                else:
                    salient |= region
            flags = doc.get("flags") or {}
            mask = compose(w, h, salient, ignore) if has_mask or not boxes else None
            found = tuple(boxes) if mask is None else boxes_or_none(boxes, mask)
            out.append(Imported(key, w, h, mask, found, flags.get("rliac_area") or None))
        except (KeyError, TypeError, ValueError) as err:
            msg = f"{f}: malformed LabelMe file ({type(err).__name__}: {err})"
            raise DatasetError(msg) from err
    return out


def _mask_shape(region: np.ndarray, label: str) -> dict[str, Any] | None:
    box = tight_box(region)
    if box is None:
        return None
    x0, y0, x1, y1 = box
    ok, png = cv2.imencode(".png", region[y0:y1, x0:x1].astype(np.uint8))
    assert ok
    return {
        "label": label,
        "points": [[float(x0), float(y0)], [float(x1 - 1), float(y1 - 1)]],
        "group_id": None,
        "description": "",
        "shape_type": "mask",
        "flags": {},
        "mask": base64.b64encode(png.tobytes()).decode("ascii"),
    }


def write(frames: Sequence[Exported], dataset: str, out: Path) -> None:
    """Write ``frames`` as a folder of LabelMe JSON files (``out`` is created)."""
    del dataset
    out.mkdir()
    for f in frames:
        h, w = f.mask.shape
        shapes = [
            s
            for s in (
                _mask_shape(f.mask == schema.GT_SALIENT, "salient"),
                _mask_shape(f.mask == schema.GT_IGNORE, LABELME_IGNORE),
            )
            if s is not None
        ]
        for b in f.boxes or ():
            shapes.append(
                {
                    "label": b.label,
                    "points": [[b.x_min, b.y_min], [b.x_max, b.y_max]],
                    "group_id": None,
                    "description": b.instance,
                    "shape_type": "rectangle",
                    "flags": {},
                }
            )
        doc = {
            "version": VERSION,
            "flags": {"rliac_area": f.area} if f.area else {},
            "shapes": shapes,
            "imagePath": Path(f.image).name,
            "imageData": None,
            "imageHeight": h,
            "imageWidth": w,
        }
        target = out / f"{f.name}.json"
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(json.dumps(doc, indent=1), encoding="utf-8")


CODEC = Codec("labelme", detect, read, write, folder=True)

__all__ = ["CODEC", "LABELME_IGNORE", "read", "write"]
