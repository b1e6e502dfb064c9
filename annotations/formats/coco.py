"""COCO JSON (instances): RLE masks, boxes, the ignore region as ``iscrowd``.

Written: one image per frame (``file_name`` = ``<frame name>.png``, plus
``rliac_frame`` and ``rliac_area``); one annotation per box (category = the
box's label, ``bbox`` = the box, ``segmentation`` = the salient pixels inside
it as compressed RLE, ``rliac_instance``); one ``salient`` annotation for the
salient pixels outside every box; one ``iscrowd`` annotation of the ignore
region (COCO's way of saying "do not score here"). Read: the salient mask is
the union of the non-crowd segmentations (RLE, compressed or not, or
polygons, rasterised as ``pycocotools`` does), the ignore mask the union of
the crowd ones, the boxes the ``bbox`` of non-crowd annotations of a
category other than ``salient``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data import schema
from rliac_data.annotations import rle
from rliac_data.annotations.formats import (
    SALIENT_LABEL,
    Codec,
    Exported,
    Imported,
    compose,
    json_is,
    read_json,
    tight_box,
)
from rliac_data.errors import DatasetError
from rliac_data.frame import Box


def polygon_mask(flat: Sequence[float], height: int, width: int) -> np.ndarray:
    """HxW bool of one COCO polygon ``[x0, y0, x1, y1, ...]`` (px), as ``pycocotools`` fills it.

    The COCO API's own rasterisation (``rleFrPoly``): the outline upsampled
    five times, the points where it crosses each pixel column's centre taken
    as run boundaries. Written again here so that an imported polygon gives
    the pixels the COCO tools give.
    """
    scale = 5.0
    xy = np.asarray(flat, dtype=np.float64).reshape(-1, 2)
    k = len(xy)
    if k == 0:
        return np.zeros((height, width), bool)
    # (int)(v + .5) in C truncates towards zero
    x = [math.trunc(scale * v + 0.5) for v in xy[:, 0]]
    y = [math.trunc(scale * v + 0.5) for v in xy[:, 1]]
    x.append(x[0])
    y.append(y[0])
    u: list[int] = []
    v: list[int] = []
    for j in range(k):
        xs, xe, ys, ye = x[j], x[j + 1], y[j], y[j + 1]
        dx, dy = abs(xe - xs), abs(ys - ye)
        flip = (dx >= dy and xs > xe) or (dx < dy and ys > ye)
        if flip:
            xs, xe, ys, ye = xe, xs, ye, ys
        if dx >= dy:
            s = (ye - ys) / dx if dx else 0.0
            for d in range(dx + 1):
                t = dx - d if flip else d
                u.append(t + xs)
                v.append(math.trunc(ys + s * t + 0.5))
        else:
            s = (xe - xs) / dy
            for d in range(dy + 1):
                t = dy - d if flip else d
                v.append(t + ys)
                u.append(math.trunc(xs + s * t + 0.5))
    starts: list[int] = []
    for j in range(1, len(u)):
        if u[j] == u[j - 1]:
            continue
        xd = (u[j] if u[j] < u[j - 1] else u[j] - 1) + 0.5
        xd = xd / scale - 0.5
        if math.floor(xd) != xd or xd < 0 or xd > width - 1:
            continue
        yd = (v[j] if v[j] < v[j - 1] else v[j - 1]) + 0.5
        yd = yd / scale - 0.5
        yd = min(max(yd, 0.0), float(height))
        starts.append(int(xd) * height + math.ceil(yd))
    bounds = sorted([*starts, height * width])
    counts = np.diff([0, *bounds]).tolist()
    # merge empty runs as the COCO API does: a zero-length run joins its neighbours
    merged = [counts[0]]
    i = 1
    while i < len(counts):
        if counts[i] > 0:
            merged.append(counts[i])
            i += 1
        else:
            i += 1
            if i < len(counts):
                merged[-1] += counts[i]
                i += 1
    return rle.decode({"size": [height, width], "counts": merged})


def segmentation_mask(segm: Any, height: int, width: int, where: str) -> np.ndarray:
    """HxW bool of a COCO ``segmentation``: RLE (compressed or not) or polygons."""
    if isinstance(segm, dict):
        mask = rle.decode(segm)
        if mask.shape != (height, width):
            msg = f"{where}: mask of {mask.shape[1]}x{mask.shape[0]}, image of {width}x{height}"
            raise DatasetError(msg)
        return mask
    if isinstance(segm, list):
        out = np.zeros((height, width), bool)
        for poly in segm:
            if len(poly) >= 6:
                out |= polygon_mask(poly, height, width)
        return out
    msg = f"{where}: expected a segmentation as RLE or polygons, but got {type(segm).__name__}"
    raise DatasetError(msg)


def _is_coco(doc: object) -> bool:
    return isinstance(doc, dict) and "images" in doc and "annotations" in doc


def read(path: Path) -> list[Imported]:
    """The images of a COCO JSON file."""
    doc = read_json(path, "COCO file")
    if not _is_coco(doc):
        msg = f"{path}: not a COCO file (expected 'images' and 'annotations')"
        raise DatasetError(msg)
    assert isinstance(doc, dict)
    try:
        categories = {int(c["id"]): str(c["name"]) for c in doc.get("categories", [])}
        by_image: dict[int, list[dict[str, Any]]] = {}
        for a in doc["annotations"]:
            by_image.setdefault(int(a["image_id"]), []).append(a)
        out = []
        for image in doc["images"]:
            w, h = int(image["width"]), int(image["height"])
            key = str(image.get("rliac_frame") or image["file_name"])
            salient = np.zeros((h, w), bool)
            ignore = np.zeros((h, w), bool)
            boxes = []
            for a in by_image.get(int(image["id"]), []):
                where = f"{path}: annotation {a.get('id')} of {image['file_name']}"
                mask = segmentation_mask(a.get("segmentation", []), h, w, where)
                label = categories.get(int(a["category_id"]), "")
                if a.get("iscrowd"):
                    ignore |= mask
                    continue
                salient |= mask
                if label != SALIENT_LABEL:
                    x, y, bw, bh = (float(v) for v in a["bbox"])
                    instance = str(a.get("rliac_instance", ""))
                    boxes.append(Box(x, y, x + bw, y + bh, label, instance=instance))
            annotated = image.get("rliac_boxes", True)
            out.append(
                Imported(
                    key,
                    w,
                    h,
                    compose(w, h, salient, ignore),
                    tuple(boxes) if annotated else None,
                    image.get("rliac_area"),
                )
            )
    except (KeyError, TypeError, ValueError) as err:
        msg = f"{path}: malformed COCO file ({type(err).__name__}: {err})"
        raise DatasetError(msg) from err
    return out


def _annotation(
    ident: int, image_id: int, category: int, mask: np.ndarray, bbox: list[float], crowd: bool
) -> dict[str, Any]:
    return {
        "id": ident,
        "image_id": image_id,
        "category_id": category,
        "segmentation": rle.encode(mask),
        "area": int(np.count_nonzero(mask)),
        "bbox": bbox,
        "iscrowd": int(crowd),
    }


def _bbox_of(mask: np.ndarray) -> list[float]:
    box = tight_box(mask)
    if box is None:
        return [0.0, 0.0, 0.0, 0.0]
    x0, y0, x1, y1 = box
    return [float(x0), float(y0), float(x1 - x0), float(y1 - y0)]


def write(frames: Sequence[Exported], dataset: str, out: Path) -> None:
    """Write ``frames`` as one COCO JSON file."""
    labels = [SALIENT_LABEL]
    for f in frames:
        labels += sorted({b.label for b in f.boxes or ()} - set(labels))
    category = {name: i + 1 for i, name in enumerate(labels)}
    images: list[dict[str, Any]] = []
    annotations: list[dict[str, Any]] = []
    for image_id, f in enumerate(frames, start=1):
        h, w = f.mask.shape
        images.append(
            {
                "id": image_id,
                "file_name": f.image,
                "width": w,
                "height": h,
                "rliac_frame": f.name,
                "rliac_area": f.area,
                "rliac_boxes": f.boxes is not None,
            }
        )
        salient = f.mask == schema.GT_SALIENT
        covered = np.zeros_like(salient)
        for box in f.boxes or ():
            inside = np.zeros_like(salient)
            x0, y0 = max(0, math.floor(box.x_min)), max(0, math.floor(box.y_min))
            inside[y0 : math.ceil(box.y_max), x0 : math.ceil(box.x_max)] = True
            part = salient & inside
            covered |= part
            a = _annotation(
                len(annotations) + 1,
                image_id,
                category[box.label],
                part,
                [box.x_min, box.y_min, box.width, box.height],
                False,
            )
            a["rliac_instance"] = box.instance
            annotations.append(a)
        rest = salient & ~covered
        if rest.any():
            annotations.append(
                _annotation(
                    len(annotations) + 1,
                    image_id,
                    category[SALIENT_LABEL],
                    rest,
                    _bbox_of(rest),
                    False,
                )
            )
        ignore = f.mask == schema.GT_IGNORE
        if ignore.any():
            annotations.append(
                _annotation(
                    len(annotations) + 1,
                    image_id,
                    category[SALIENT_LABEL],
                    ignore,
                    _bbox_of(ignore),
                    True,
                )
            )
    doc = {
        "info": {"description": f"rliac annotations of {dataset}", "version": "1.0"},
        "licenses": [],
        "images": images,
        "annotations": annotations,
        "categories": [{"id": i, "name": n, "supercategory": ""} for n, i in category.items()],
    }
    out.write_text(json.dumps(doc), encoding="utf-8")


CODEC = Codec("coco", lambda p: json_is(p, _is_coco), read, write, folder=False, suffix=".json")

__all__ = ["CODEC", "polygon_mask", "read", "segmentation_mask", "write"]
