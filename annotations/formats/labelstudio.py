"""Label Studio JSON export: brush masks (RLE) and rectangles in percent.

A brush result's ``rle`` is Label Studio's own encoding (its ``rle-pack``
bit stream over the RGBA image, 4 bytes a pixel; the mask is the alpha
channel): a 32-bit value count, a 5-bit word size less one, four 4-bit run
size fields less one, then chunks of a repeat flag, a 2-bit run size index,
the run length less one and one word (repeat) or run-length words
(literal). Written per task: ``data.image`` = ``<frame name>.png`` (and
``rliac_frame``), one ``salient`` and one ``ignore`` brush result, one
``rectanglelabels`` result per box (x, y, width, height in percent of the
image; the instance in ``meta.text``). Read: the first annotation of each
task, brush and polygon results (polygons rasterised by OpenCV), rectangles.
Label Studio cannot say "boxes not annotated" (see :func:`boxes_or_none`).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data import schema
from rliac_data.annotations.formats import (
    IGNORE_LABEL,
    SALIENT_LABEL,
    Codec,
    Exported,
    Imported,
    boxes_or_none,
    compose,
    fill_polygons,
    json_is,
    read_json,
)
from rliac_data.errors import DatasetError
from rliac_data.frame import Box

#: Run-size fields Label Studio's encoder uses (bits of a run length).
RUN_BITS = (3, 4, 8, 16)


class _Bits:
    """A big-endian bit reader over bytes."""

    def __init__(self, data: bytes) -> None:
        self.bits = np.unpackbits(np.frombuffer(data, np.uint8))
        self.pos = 0

    def read(self, n: int) -> int:
        if self.pos + n > self.bits.size:
            msg = "Label Studio RLE ends early (truncated?)"
            raise DatasetError(msg)
        chunk = self.bits[self.pos : self.pos + n]
        self.pos += n
        return int("".join("1" if b else "0" for b in chunk) or "0", 2)


def decode_brush(data: Sequence[int]) -> np.ndarray:
    """The flat uint8 values of a Label Studio brush RLE (RGBA, 4 per pixel)."""
    stream = _Bits(bytes(int(v) & 0xFF for v in data))
    count = stream.read(32)
    word = stream.read(5) + 1
    sizes = [stream.read(4) + 1 for _ in range(4)]
    out = np.zeros(count, np.uint8)
    i = 0
    while i < count:
        repeat = stream.read(1)
        j = i + 1 + stream.read(sizes[stream.read(2)])
        if j > count:
            msg = f"Label Studio RLE: a run past the {count} values it announces"
            raise DatasetError(msg)
        if repeat:
            out[i:j] = stream.read(word)
        else:
            for k in range(i, j):
                out[k] = stream.read(word)
        i = j
    return out


def encode_brush(mask: np.ndarray) -> list[int]:
    """Label Studio brush RLE of a boolean HxW mask (255 in every RGBA channel where set)."""
    flat = np.repeat(np.where(np.asarray(mask).ravel(), 255, 0).astype(np.uint8), 4)
    changes = np.flatnonzero(flat[1:] != flat[:-1]) + 1
    starts = np.concatenate(([0], changes))
    lengths = np.diff(np.concatenate((starts, [flat.size])))
    parts = [f"{flat.size:032b}", f"{8 - 1:05b}", "".join(f"{b - 1:04b}" for b in RUN_BITS)]
    for start, length in zip(starts.tolist(), lengths.tolist(), strict=True):
        value = f"{int(flat[start]):08b}"
        while length > 0:
            run = min(length, 1 << RUN_BITS[-1])
            index = next(k for k, b in enumerate(RUN_BITS) if run <= 1 << b)
            parts.append(f"1{index:02b}{run - 1:0{RUN_BITS[index]}b}{value}")
            length -= run
    bits = "".join(parts)
    bits += "0" * (-len(bits) % 8)
    return np.packbits(np.frombuffer(bits.encode(), np.uint8) - ord("0")).tolist()


def _is_labelstudio(doc: object) -> bool:
    return (
        isinstance(doc, list)
        and bool(doc)
        and all(isinstance(t, dict) and "data" in t for t in doc[:3])
        and any("annotations" in t or "predictions" in t for t in doc[:3])
    )


def _key_of(task: dict[str, Any]) -> str:
    data = task["data"]
    if data.get("rliac_frame"):
        return str(data["rliac_frame"])
    image = str(data.get("image") or next(iter(data.values())))
    # uploads are stored as /data/upload/<project>/<8 hex>-<file name>
    name = image.split("?d=")[-1].rsplit("/", 1)[-1]
    head, sep, tail = name.partition("-")
    if sep and len(head) == 8 and all(c in "0123456789abcdef" for c in head):
        name = tail
    return name


def read(path: Path) -> list[Imported]:
    """The tasks of a Label Studio JSON export."""
    doc = read_json(path, "Label Studio file")
    if not _is_labelstudio(doc):
        msg = f"{path}: not a Label Studio JSON export (expected a list of tasks with 'data')"
        raise DatasetError(msg)
    assert isinstance(doc, list)
    out = []
    try:
        for task in doc:
            annotations = task.get("annotations") or task.get("predictions") or []
            results = annotations[0].get("result", []) if annotations else []
            sizes = [
                (r["original_width"], r["original_height"])
                for r in results
                if "original_width" in r
            ]
            data = task["data"]
            if not sizes and annotations and "rliac_width" in data:
                sizes = [(data["rliac_width"], data["rliac_height"])]  # annotated: nothing there
            if not sizes:
                continue  # a task nobody annotated
            w, h = (int(v) for v in sizes[0])
            salient = np.zeros((h, w), bool)
            ignore = np.zeros((h, w), bool)
            boxes = []
            area = None
            for r in results:
                kind, value = r.get("type", ""), r.get("value", {})
                labels = value.get(kind, [])
                label = str(labels[0]) if labels else ""
                if kind == "rectanglelabels":
                    x, y = value["x"] * w / 100, value["y"] * h / 100
                    bw, bh = value["width"] * w / 100, value["height"] * h / 100
                    instance = (r.get("meta") or {}).get("text", [""])[0]
                    x0, y0, x1, y1 = (round(v, 6) for v in (x, y, x + bw, y + bh))
                    boxes.append(Box(x0, y0, x1, y1, label, instance=instance))
                    continue
                if kind == "choices" and r.get("from_name") == "area":
                    area = value.get("choices", [None])[0]
                    continue
                if kind == "brushlabels":
                    flat = decode_brush(value["rle"])
                    if flat.size != w * h * 4:
                        msg = f"{path}: a brush of {flat.size // 4} pixels on a {w}x{h} image"
                        raise DatasetError(msg)
                    region = flat.reshape(h, w, 4)[:, :, 3] > 0
                elif kind == "polygonlabels":
                    flat_xy = [
                        c * s / 100 for p in value["points"] for c, s in zip(p, (w, h), strict=True)
                    ]
                    region = fill_polygons(w, h, [flat_xy])
                else:
                    continue
                if label == IGNORE_LABEL:
                    ignore |= region
                else:
                    salient |= region
            mask = compose(w, h, salient, ignore)
            out.append(Imported(_key_of(task), w, h, mask, boxes_or_none(boxes, mask), area))
    except (KeyError, TypeError, ValueError, IndexError) as err:
        msg = f"{path}: malformed Label Studio file ({type(err).__name__}: {err})"
        raise DatasetError(msg) from err
    return out


def _result(kind: str, ident: str, w: int, h: int, value: dict[str, Any]) -> dict[str, Any]:
    return {
        "id": ident,
        "type": kind,
        "from_name": "label" if kind != "choices" else "area",
        "to_name": "image",
        "original_width": w,
        "original_height": h,
        "image_rotation": 0,
        "value": value,
    }


def write(frames: Sequence[Exported], dataset: str, out: Path) -> None:
    """Write ``frames`` as one Label Studio JSON export."""
    del dataset
    tasks = []
    for i, f in enumerate(frames, start=1):
        h, w = f.mask.shape
        results = []
        for label, value in ((SALIENT_LABEL, schema.GT_SALIENT), (IGNORE_LABEL, schema.GT_IGNORE)):
            region = f.mask == value
            if region.any():
                brush = {"format": "rle", "rle": encode_brush(region), "brushlabels": [label]}
                results.append(_result("brushlabels", f"{label}-{i}", w, h, brush))
        for k, b in enumerate(f.boxes or ()):
            rect = {
                "x": 100 * b.x_min / w,
                "y": 100 * b.y_min / h,
                "width": 100 * b.width / w,
                "height": 100 * b.height / h,
                "rotation": 0,
                "rectanglelabels": [b.label],
            }
            r = _result("rectanglelabels", f"box-{i}-{k}", w, h, rect)
            r["meta"] = {"text": [b.instance]}
            results.append(r)
        if f.area:
            results.append(_result("choices", f"area-{i}", w, h, {"choices": [f.area]}))
        tasks.append(
            {
                "id": i,
                "data": {
                    "image": f.image,
                    "rliac_frame": f.name,
                    "rliac_width": w,
                    "rliac_height": h,
                },
                "annotations": [{"id": i, "result": results, "was_cancelled": False}],
            }
        )
    out.write_text(json.dumps(tasks), encoding="utf-8")


CODEC = Codec(
    "labelstudio", lambda p: json_is(p, _is_labelstudio), read, write, folder=False, suffix=".json"
)

__all__ = ["CODEC", "decode_brush", "encode_brush", "read", "write"]
