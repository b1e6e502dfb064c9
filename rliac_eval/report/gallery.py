"""Sample frames as in the paper's figures: RGB, ground truth, segmentation, maps, top boxes.

A row per frame; columns: the RGB image, the ground-truth mask, the depth
segmentation, each saliency map asked for (ISL, a bottom-up map...), and the
top 5 proposals of each box set read from a ``/proposals/<set>`` layer
(``rliac-eval boxes`` writes ``proposals.mcap``). Tiles are PNG data URIs.
"""

from __future__ import annotations

import base64
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rliac_data import schema
from rliac_data.errors import EvaluationError
from rliac_data.frame import Box, Frame

#: Boxes of each set drawn on a tile (the paper's figure shows the top 5).
TOP_BOXES = 5
#: Tile width (px); frames are scaled down to it.
TILE_WIDTH = 240


@dataclass(frozen=True)
class GalleryOptions:
    """What the gallery shows.

    Attributes:
        datasets: the dataset's files: base, ground-truth layer, segmentation
            layer and the proposals layer (``proposals.mcap``), opened together.
        maps: (column name, folder of ``<frame name>.png`` maps, or None to run
            the registered method of that name on the frame).
        boxes: proposal sets whose top boxes are drawn (``/proposals/<set>``).
        frames: number of sample frames, evenly spaced over the eval frames
            whose ground truth has salient pixels (all eval frames if none has).
        names: explicit frame names instead (overrides ``frames``).
    """

    datasets: tuple[Path, ...]
    maps: tuple[tuple[str, Path | None], ...] = ()
    boxes: tuple[str, ...] = ("eb", "eb+isl+sb")
    frames: int = 3
    names: tuple[str, ...] = field(default_factory=tuple)


@dataclass(frozen=True)
class Tile:
    """One image of the gallery: a column title and a PNG data URI."""

    title: str
    uri: str


@dataclass(frozen=True)
class GalleryRow:
    """One frame of the gallery."""

    frame: str
    tiles: tuple[Tile, ...]


def png_uri(image_rgb: np.ndarray) -> str:
    """``data:image/png;base64,...`` of an HxW grey or HxWx3 RGB uint8 image."""
    import cv2

    img = image_rgb if image_rgb.ndim == 2 else cv2.cvtColor(image_rgb, cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".png", img)
    if not ok:
        msg = "could not encode a gallery tile as PNG"
        raise EvaluationError(msg)
    return "data:image/png;base64," + base64.b64encode(buf.tobytes()).decode("ascii")


def _scaled(image: np.ndarray) -> tuple[np.ndarray, float]:
    import cv2

    scale = min(1.0, TILE_WIDTH / image.shape[1])
    if scale < 1.0:
        image = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    return image, scale


def _grey_tile(values: np.ndarray) -> np.ndarray:
    """A map or mask as 8-bit grey (16-bit and [0, 1] floats scaled)."""
    arr = np.asarray(values)
    if arr.dtype == np.uint16:
        arr = (arr / 257.0).round()
    elif np.issubdtype(arr.dtype, np.floating):
        arr = np.clip(arr, 0.0, 1.0) * 255.0
    return _scaled(np.asarray(arr, dtype=np.uint8))[0]


def _box_tile(rgb: np.ndarray, boxes: Sequence[Box], gt: Sequence[Box]) -> np.ndarray:
    """The RGB image with the ground-truth boxes (green) and the top boxes (red to yellow, numbered)."""
    import cv2

    tile, scale = _scaled(rgb.copy())

    def corners(b: Box) -> tuple[tuple[int, int], tuple[int, int]]:
        x0, y0, x1, y1 = (round(v * scale) for v in b.as_xyxy())
        return (x0, y0), (max(x0, x1 - 1), max(y0, y1 - 1))

    for b in gt:
        p, q = corners(b)
        cv2.rectangle(tile, p, q, (60, 220, 60), 1)
    top = list(boxes[:TOP_BOXES])
    for rank in reversed(range(len(top))):
        p, q = corners(top[rank])
        colour = (255, round(220 * rank / max(1, TOP_BOXES - 1)), 0)  # RGB: red -> yellow
        cv2.rectangle(tile, p, q, colour, 2)
        cv2.putText(tile, str(rank + 1), (p[0] + 2, p[1] + 11), 0, 0.35, colour, 1)
    return tile


def proposals(ds: object, set_name: str, frame: str) -> tuple[Box, ...] | None:
    """Boxes of set ``set_name`` on ``frame`` from the datasets' proposals layer, best first.

    None when no file holds ``/proposals/<set>`` or the frame has no message there.
    """
    from rliac_data.mcap.messages import boxes_from_msg
    from rliac_data.mcap.typestore import deserialize

    topic = schema.proposals_topic(set_name).name
    stamp = ds.stamp_ns(frame)  # type: ignore[attr-defined]
    for f in ds.files:  # type: ignore[attr-defined]
        if topic not in f.topic_types:
            continue
        for _, msgtype, _, data in f.iter_raw([topic], stamp, stamp + 1):
            return boxes_from_msg(deserialize(data, msgtype))
    return None


def _pick(names: Sequence[str], count: int) -> list[str]:
    if count <= 0 or not names:
        return []
    picks = np.linspace(0, len(names) - 1, min(count, len(names))).round().astype(int)
    return [names[i] for i in dict.fromkeys(picks.tolist())]


def gallery(options: GalleryOptions) -> list[GalleryRow]:
    """The rows of the gallery.

    Raises:
        EvaluationError: no dataset file, a frame name the dataset lacks, a map
            folder without the frame's map, or a box set no file holds.
    """
    from rliac_data.mcap.reader import open_dataset
    from rliac_eval.maps import map_path, read_map_png
    from rliac_eval.methods import get_method

    if not options.datasets:
        msg = "the gallery needs the dataset (--gallery-dataset FILE, repeatable)"
        raise EvaluationError(msg)
    with open_dataset([str(p) for p in options.datasets]) as ds:
        pool = list(ds.eval_split or ds.names)
        if not options.names:
            # as the paper's figures: frames that show something salient, when there are any
            shown = [
                f.name
                for f in ds.iter_frames(fields=("gt_saliency",), names=pool)
                if f.gt_saliency is not None and bool((f.gt_saliency == 255).any())
            ]
            pool = shown or pool
        names = list(options.names) or _pick(pool, options.frames)
        for n in names:
            if n not in ds:
                msg = f"gallery frame {n!r} is not in {options.datasets[0]}"
                raise EvaluationError(msg)
        methods = {name: get_method(name) for name, folder in options.maps if folder is None}
        fields = {"rgb", "gt_saliency", "gt_boxes", "segmentation"}
        for m in methods.values():
            fields |= set(m.fields)
        rows = []
        for name in names:
            frame: Frame = ds.read(name, tuple(sorted(fields)))
            rgb = frame.need("rgb")
            tiles = [Tile("RGB", png_uri(_scaled(rgb)[0]))]
            if frame.gt_saliency is not None:
                tiles.append(Tile("ground truth", png_uri(_grey_tile(frame.gt_saliency))))
            if frame.segmentation is not None:
                tiles.append(Tile("segmentation", png_uri(_grey_tile(frame.segmentation))))
            for title, folder in options.maps:
                if folder is None:
                    smap = np.asarray(methods[title].predict(frame))
                else:
                    path = map_path(folder, name)
                    if not path.exists():
                        msg = f"gallery map {title}: {path} is missing (frame {name})"
                        raise EvaluationError(msg)
                    smap = read_map_png(path)
                tiles.append(Tile(title, png_uri(_grey_tile(smap))))
            for set_name in options.boxes:
                boxes = proposals(ds, set_name, name)
                if boxes is None:
                    msg = (
                        f"gallery boxes {set_name}: no {schema.proposals_topic(set_name).name} "
                        f"for frame {name} in the files given (add the proposals.mcap of "
                        "rliac-eval boxes)"
                    )
                    raise EvaluationError(msg)
                tiles.append(
                    Tile(
                        f"{set_name} top {TOP_BOXES}",
                        png_uri(_box_tile(rgb, boxes, frame.gt_boxes or ())),
                    )
                )
            rows.append(GalleryRow(name, tuple(tiles)))
    return rows


__all__ = [
    "TILE_WIDTH",
    "TOP_BOXES",
    "GalleryOptions",
    "GalleryRow",
    "Tile",
    "gallery",
    "png_uri",
    "proposals",
]
