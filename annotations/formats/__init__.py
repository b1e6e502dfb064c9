"""Interchange with the tools annotators already use: one small codec per format.

Each codec reads a file (or folder) of its tool into :class:`Imported`
frames and writes checked frames of an annotation file, round-tripping our
255 / 0 / 128 masks pixel for pixel (holes and ignore regions included).
None of the tools' SDKs is a dependency. The codecs:

====================  ==========================================================
``coco``              COCO JSON: RLE masks, one annotation per box, the ignore
                      region as an ``iscrowd`` annotation (polygons read too)
``labelme``           a folder of LabelMe JSON files: ``mask`` and
                      ``rectangle`` shapes (``__ignore__`` for ignore)
``cvat``              CVAT for images 1.1 XML: ``<mask>`` RLE over its tight
                      box, ``<box>``
``labelstudio``       Label Studio JSON export: brush RLE, rectangles in percent
``png``               a folder of ``<frame name>.png`` masks and an
                      ``annotations.json`` index (what ``rliac-eval saliency
                      --annotations`` reads)
====================  ==========================================================

Frames are named by the image file name the tool knows, ``<frame name>.png``
(the layout of ``rliac-data export --format png``); on import they are
matched by frame name, else by image file name.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rliac_data import schema
from rliac_data.errors import DatasetError
from rliac_data.frame import Box
from rliac_data.registry import Registry

#: Label of the salient region in the tools.
SALIENT_LABEL = "salient"
#: Label of the ignore region in the tools (LabelMe's own convention is ``__ignore__``).
IGNORE_LABEL = "ignore"


@dataclass(frozen=True, eq=False)
class Imported:
    """One image's annotation as a tool stored it.

    Attributes:
        key: the frame name or image file name the tool knows it by.
        width, height: image size (px) the tool states.
        mask: HxW uint8 of 255 / 0 / 128, or None (the tool holds no mask for it).
        boxes: object boxes (px), None when the tool says nothing of boxes.
        area: area label, where the format can carry one.
    """

    key: str
    width: int
    height: int
    mask: np.ndarray | None
    boxes: tuple[Box, ...] | None = None
    area: str | None = None


@dataclass(frozen=True)
class Exported:
    """One frame to write: its name, image file name and annotation.

    Attributes:
        name: frame name.
        image: image file name (``<frame name>.png``).
        mask: HxW uint8 of 255 / 0 / 128.
        boxes: boxes (px), None = not annotated.
        area: area label or None.
    """

    name: str
    image: str
    mask: np.ndarray
    boxes: tuple[Box, ...] | None
    area: str | None


@dataclass(frozen=True)
class Codec:
    """A format: how to recognise, read and write it.

    Attributes:
        name: the ``--format`` name.
        detect: whether a path holds this format.
        read: the images of a path.
        write: write frames to a path (a file or a new folder).
        folder: the format is a folder, not a file.
        suffix: file suffix of a file format.
    """

    name: str
    detect: Callable[[Path], bool]
    read: Callable[[Path], list[Imported]]
    write: Callable[[Sequence[Exported], str, Path], None]
    folder: bool = False
    suffix: str = ""


FORMATS: Registry[Codec] = Registry("annotation format", error=DatasetError, group="rliac.codecs")
FORMATS.lazy("coco", "rliac_data.annotations.formats.coco:CODEC")
FORMATS.lazy("labelme", "rliac_data.annotations.formats.labelme:CODEC")
FORMATS.lazy("cvat", "rliac_data.annotations.formats.cvat:CODEC")
FORMATS.lazy("labelstudio", "rliac_data.annotations.formats.labelstudio:CODEC")
FORMATS.lazy("png", "rliac_data.annotations.formats.png:CODEC")


def detect(path: Path) -> Codec:
    """The codec of ``path``.

    Raises:
        DatasetError: no format recognises it (or it does not exist).
    """
    path = Path(path)
    if not path.exists():
        msg = f"{path}: no such file or folder"
        raise DatasetError(msg)
    for name in FORMATS.names():
        codec = FORMATS.get(name)
        if codec.detect(path):
            return codec
    msg = (
        f"{path}: not a recognised annotation file (expected one of "
        f"{', '.join(FORMATS.names())}); pass --format to say which"
    )
    raise DatasetError(msg)


# -- shared pieces ----------------------------------------------------------------------


def compose(
    width: int, height: int, salient: np.ndarray | None, ignore: np.ndarray | None
) -> np.ndarray:
    """The 255 / 0 / 128 mask of boolean ``salient`` and ``ignore`` (ignore wins)."""
    mask = np.zeros((height, width), np.uint8)
    if salient is not None:
        mask[salient] = schema.GT_SALIENT
    if ignore is not None:
        mask[ignore] = schema.GT_IGNORE
    return mask


def tight_box(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    """(x0, y0, x1, y1) px, exclusive ends, of the set pixels of ``mask``; None if empty."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    return int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1


def fill_polygons(width: int, height: int, polygons: Iterable[Sequence[float]]) -> np.ndarray:
    """HxW bool of polygons given as flat ``[x0, y0, x1, y1, ...]`` (px), filled by OpenCV."""
    import cv2

    canvas = np.zeros((height, width), np.uint8)
    for flat in polygons:
        pts = np.round(np.asarray(flat, dtype=np.float64).reshape(-1, 2)).astype(np.int32)
        if len(pts) >= 3:
            cv2.fillPoly(canvas, [pts], 1)
    return canvas.astype(bool)


def boxes_or_none(boxes: Sequence[Box], mask: np.ndarray) -> tuple[Box, ...] | None:
    """Boxes read from a format that cannot say "boxes not annotated".

    No box beside salient pixels means the boxes were not drawn (None); no
    box and no salient pixel means a frame without objects (``()``).
    """
    if boxes or not (mask == schema.GT_SALIENT).any():
        return tuple(boxes)
    return None


def image_name(frame_name: str) -> str:
    """The image file name of a frame, as ``rliac-data export --format png`` writes it."""
    return f"{frame_name}.png"


def read_json(path: Path, what: str) -> object:
    """The JSON document of ``path``, with errors that name it."""
    import json

    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as err:
        msg = f"{path}: cannot read the {what} ({err.strerror or err})"
        raise DatasetError(msg) from err
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        msg = f"{path}: not valid JSON ({err}); truncated?"
        raise DatasetError(msg) from err


def json_is(path: Path, check: Callable[[object], bool]) -> bool:
    """Whether ``path`` is a JSON file whose document passes ``check`` (for detection)."""
    if not path.is_file() or path.suffix.lower() != ".json":
        return False
    try:
        return check(read_json(path, "file"))
    except DatasetError:
        return False


__all__ = [
    "FORMATS",
    "IGNORE_LABEL",
    "SALIENT_LABEL",
    "Codec",
    "Exported",
    "Imported",
    "boxes_or_none",
    "compose",
    "detect",
    "fill_polygons",
    "image_name",
    "json_is",
    "read_json",
    "tight_box",
]
