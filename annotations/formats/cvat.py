"""CVAT for images 1.1 XML: ``<mask>`` RLE over its tight box, ``<box>``.

A ``<mask>`` holds ``rle`` (comma-separated run lengths over the box
``left, top, width, height``, row by row, starting with a run of 0s) as CVAT
writes it. Written per image (``name`` = ``<frame name>.png``): a ``salient``
mask, an ``ignore`` mask, one ``<box>`` per box with its instance as an
``<attribute name="instance">``. Read: masks, ``<polygon>`` (rasterised by
OpenCV) and boxes; an ``ignore`` label is the ignore region, any other region
label salient. The area label travels as a ``<tag label="area">``. CVAT cannot
say "boxes not annotated": an image with salient pixels and no box is read
with boxes None, one with neither as annotated with no object.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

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
    tight_box,
)
from rliac_data.errors import DatasetError
from rliac_data.frame import Box

VERSION = "1.1"


def detect(path: Path) -> bool:
    """An XML file whose root is CVAT's ``<annotations>``."""
    if not path.is_file() or path.suffix.lower() != ".xml":
        return False
    try:
        for _, el in ET.iterparse(path, events=("start",)):
            return el.tag == "annotations"
    except ET.ParseError:
        return False
    return False


def _rle_mask(el: ET.Element, w: int, h: int, where: str) -> np.ndarray:
    left, top = int(float(el.attrib["left"])), int(float(el.attrib["top"]))
    bw, bh = int(float(el.attrib["width"])), int(float(el.attrib["height"]))
    counts = [int(c) for c in el.attrib["rle"].replace(" ", "").split(",") if c]
    if sum(counts) != bw * bh or left < 0 or top < 0 or left + bw > w or top + bh > h:
        msg = f"{where}: a mask whose runs ({sum(counts)}) or box do not fit {bw}x{bh} at {left},{top}"
        raise DatasetError(msg)
    flat = np.repeat(np.arange(len(counts)) % 2 == 1, counts)
    out = np.zeros((h, w), bool)
    out[top : top + bh, left : left + bw] = flat.reshape(bh, bw)
    return out


def read(path: Path) -> list[Imported]:
    """The images of a CVAT for images 1.1 XML file."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as err:
        msg = f"{path}: not a readable XML file ({err}); truncated?"
        raise DatasetError(msg) from err
    if root.tag != "annotations":
        msg = f"{path}: not a CVAT file (root <{root.tag}>, expected <annotations>)"
        raise DatasetError(msg)
    out = []
    try:
        for image in root.iter("image"):
            name = image.attrib["name"]
            w, h = int(image.attrib["width"]), int(image.attrib["height"])
            where = f"{path}: image {name}"
            salient = np.zeros((h, w), bool)
            ignore = np.zeros((h, w), bool)
            boxes = []
            for el in image:
                label = el.attrib.get("label", "")
                if el.tag == "box":
                    attrs = {a.attrib.get("name"): a.text or "" for a in el.iter("attribute")}
                    boxes.append(
                        Box(
                            float(el.attrib["xtl"]),
                            float(el.attrib["ytl"]),
                            float(el.attrib["xbr"]),
                            float(el.attrib["ybr"]),
                            label,
                            instance=attrs.get("instance", ""),
                        )
                    )
                    continue
                if el.tag == "mask":
                    region = _rle_mask(el, w, h, where)
                elif el.tag == "polygon":
                    flat = [float(v) for p in el.attrib["points"].split(";") for v in p.split(",")]
                    region = fill_polygons(w, h, [flat])
                else:
                    continue
                if label == IGNORE_LABEL:
                    ignore |= region
                else:
                    salient |= region
            area = next(
                (
                    a.text
                    for t in image.iter("tag")
                    if t.attrib.get("label") == "area"
                    for a in t.iter("attribute")
                    if a.attrib.get("name") == "area"
                ),
                None,
            )
            mask = compose(w, h, salient, ignore)
            out.append(Imported(name, w, h, mask, boxes_or_none(boxes, mask), area))
    except (KeyError, ValueError) as err:
        msg = f"{path}: malformed CVAT file ({type(err).__name__}: {err})"
        raise DatasetError(msg) from err
    return out


def _mask_element(parent: ET.Element, region: np.ndarray, label: str) -> None:
    box = tight_box(region)
    if box is None:
        return
    x0, y0, x1, y1 = box
    flat = region[y0:y1, x0:x1].ravel()
    changes = np.flatnonzero(flat[1:] != flat[:-1]) + 1
    counts = np.diff(np.concatenate(([0], changes, [flat.size]))).tolist()
    if flat[0]:
        counts = [0, *counts]
    ET.SubElement(
        parent,
        "mask",
        {
            "label": label,
            "source": "manual",
            "occluded": "0",
            "rle": ", ".join(str(c) for c in counts),
            "left": str(x0),
            "top": str(y0),
            "width": str(x1 - x0),
            "height": str(y1 - y0),
            "z_order": "0",
        },
    )


def write(frames: Sequence[Exported], dataset: str, out: Path) -> None:
    """Write ``frames`` as one CVAT for images 1.1 XML file."""
    root = ET.Element("annotations")
    ET.SubElement(root, "version").text = VERSION
    task = ET.SubElement(ET.SubElement(root, "meta"), "task")
    ET.SubElement(task, "name").text = dataset
    ET.SubElement(task, "size").text = str(len(frames))
    ET.SubElement(task, "mode").text = "annotation"
    labels_el = ET.SubElement(task, "labels")
    names = [SALIENT_LABEL, IGNORE_LABEL]
    for f in frames:
        names += sorted({b.label for b in f.boxes or ()} - set(names))
    for n in names:
        label = ET.SubElement(labels_el, "label")
        ET.SubElement(label, "name").text = n
        ET.SubElement(label, "type").text = (
            "mask" if n in (SALIENT_LABEL, IGNORE_LABEL) else "rectangle"
        )
    for i, f in enumerate(frames):
        h, w = f.mask.shape
        image = ET.SubElement(
            root, "image", {"id": str(i), "name": f.image, "width": str(w), "height": str(h)}
        )
        for b in f.boxes or ():
            el = ET.SubElement(
                image,
                "box",
                {
                    "label": b.label,
                    "source": "manual",
                    "occluded": "0",
                    "xtl": repr(float(b.x_min)),
                    "ytl": repr(float(b.y_min)),
                    "xbr": repr(float(b.x_max)),
                    "ybr": repr(float(b.y_max)),
                    "z_order": "0",
                },
            )
            ET.SubElement(el, "attribute", {"name": "instance"}).text = b.instance
        _mask_element(image, f.mask == schema.GT_SALIENT, SALIENT_LABEL)
        _mask_element(image, f.mask == schema.GT_IGNORE, IGNORE_LABEL)
        if f.area:
            tag = ET.SubElement(image, "tag", {"label": "area", "source": "manual"})
            ET.SubElement(tag, "attribute", {"name": "area"}).text = f.area
    ET.indent(root)
    ET.ElementTree(root).write(out, encoding="utf-8", xml_declaration=True)


CODEC = Codec("cvat", detect, read, write, folder=False, suffix=".xml")

__all__ = ["CODEC", "read", "write"]
