"""A first mask for every selected frame, and the superpixels a person paints with.

Modes (``--bootstrap``):

- ``seg``: the depth segmentation's salient pixels (a stored segmentation
  layer when the dataset was opened with one, else
  :class:`~rliac_data.segmentation.SequenceSegmenter`);
- ``grabcut``: OpenCV GrabCut inside each box of the frame (the dataset's
  boxes, e.g. Washington v1's; a frame without boxes gets an empty mask, and
  the person draws boxes in the annotator, where each runs GrabCut);
- ``seg+grabcut``: GrabCut seeded by the segmentation: its salient pixels
  are probable foreground (their eroded core sure foreground), everything
  else probable background, the crop's border sure background. It runs in
  the dataset's boxes when the frame has some, else around each group of
  segmented objects;
- ``none``: no mask (frames stay ``todo``).

GrabCut always runs on a crop around the box (the box plus half its size on
each side), never on the whole image. Superpixels are OpenCV's SEEDS at two
scales (about 300 and 1200 superpixels for 640x480, scaled by pixel count).
Images are HxWx3 uint8 RGB; masks HxW uint8 of 255 (salient) and 0; boxes in
pixels.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from rliac_data import schema
from rliac_data.annotations.file import AnnotationFile
from rliac_data.errors import DatasetError
from rliac_data.frame import Box, Frame
from rliac_data.opencv import seeds_labels
from rliac_data.progress import progress
from rliac_data.segmentation import SegmentationParams, SequenceSegmenter

#: ``--bootstrap`` modes.
MODES = ("seg", "grabcut", "seg+grabcut", "none")
#: Superpixels of the two SEEDS scales for a 640x480 image (scaled by pixel count).
SUPERPIXELS_640x480 = (300, 1200)
#: GrabCut iterations.
GRABCUT_ITERATIONS = 3
#: Margin of a GrabCut crop around its box, as a fraction of the box's larger side.
CROP_MARGIN = 0.5
#: Least margin of a crop (px).
CROP_MARGIN_MIN_PX = 8
#: Connected components smaller than this fraction of the image get no box.
MIN_BOX_AREA_FRACTION = 5e-4

_ERODE = np.ones((5, 5), np.uint8)


def check_mode(mode: str) -> str:
    """``mode`` if it is one of :data:`MODES`.

    Raises:
        DatasetError: another value.
    """
    if mode not in MODES:
        msg = f"Expected --bootstrap in {'|'.join(MODES)}, but got {mode!r}"
        raise DatasetError(msg)
    return mode


# -- superpixels ------------------------------------------------------------------------


def superpixel_counts(width: int, height: int) -> tuple[int, int]:
    """(coarse, fine) SEEDS superpixel counts for an image of ``width`` x ``height`` px."""
    scale = width * height / (640 * 480)
    return tuple(max(16, round(n * scale)) for n in SUPERPIXELS_640x480)  # type: ignore[return-value]


def superpixels(rgb: np.ndarray, count: int, *, iterations: int = 4) -> np.ndarray:
    """SEEDS superpixels of ``rgb``: HxW uint16 labels 0..n-1 (deterministic)."""
    return seeds_labels(np.asarray(rgb), count, iterations=iterations).astype(np.uint16)


def superpixel_scales(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(coarse, fine) superpixel label maps of ``rgb`` (HxW uint16 each)."""
    h, w = rgb.shape[:2]
    coarse, fine = superpixel_counts(w, h)
    return superpixels(rgb, coarse), superpixels(rgb, fine)


# -- boxes ------------------------------------------------------------------------------


def boxes_from_mask(mask: np.ndarray, *, label: str = "object") -> tuple[Box, ...]:
    """One box (px) per 8-connected component of the salient pixels (255) of ``mask``.

    Components smaller than :data:`MIN_BOX_AREA_FRACTION` of the image are
    left out (specks of paint, not objects). Boxes are ordered by position.
    """
    salient = (np.asarray(mask) == schema.GT_SALIENT).astype(np.uint8)
    n, _, stats, _ = cv2.connectedComponentsWithStats(salient, connectivity=8)
    least = MIN_BOX_AREA_FRACTION * salient.size
    out = []
    for i in range(1, n):
        x, y, w, h, area = (int(v) for v in stats[i])
        if area >= least:
            out.append(Box(x, y, x + w, y + h, label))
    return tuple(sorted(out, key=lambda b: (b.y_min, b.x_min)))


def _int_box(box: Box | Sequence[float], width: int, height: int) -> tuple[int, int, int, int]:
    x0, y0, x1, y1 = box.as_xyxy() if isinstance(box, Box) else box
    return (
        max(0, min(width, math.floor(x0))),
        max(0, min(height, math.floor(y0))),
        max(0, min(width, math.ceil(x1))),
        max(0, min(height, math.ceil(y1))),
    )


def _crop_of(rect: tuple[int, int, int, int], width: int, height: int) -> tuple[int, ...]:
    x0, y0, x1, y1 = rect
    m = max(CROP_MARGIN_MIN_PX, round(CROP_MARGIN * max(x1 - x0, y1 - y0)))
    return max(0, x0 - m), max(0, y0 - m), min(width, x1 + m), min(height, y1 + m)


def _merge_overlapping(rects: list[tuple[int, ...]]) -> list[tuple[int, ...]]:
    """Rectangles (x0, y0, x1, y1) merged until none overlaps another."""
    rects = list(rects)
    merged = True
    while merged:
        merged = False
        for i in range(len(rects)):
            for j in range(i + 1, len(rects)):
                a, b = rects[i], rects[j]
                if a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]:
                    rects[i] = (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))
                    del rects[j]
                    merged = True
                    break
            if merged:
                break
    return rects


# -- GrabCut ----------------------------------------------------------------------------


def _grabcut(bgr: np.ndarray, labels: np.ndarray, rect: tuple[int, int, int, int] | None) -> None:
    """Run GrabCut in place on ``labels`` (from a rectangle when ``rect`` is given).

    A crop without any background (or foreground) to learn from is left as
    it is: GrabCut cannot model a class it has no sample of.
    """
    bgd, fgd = np.zeros((1, 65)), np.zeros((1, 65))
    if rect is not None:
        x, y, w, h = rect
        if x <= 0 and y <= 0 and x + w >= bgr.shape[1] and y + h >= bgr.shape[0]:
            return
        cv2.grabCut(bgr, labels, rect, bgd, fgd, GRABCUT_ITERATIONS, cv2.GC_INIT_WITH_RECT)
        return
    fg = (labels == cv2.GC_FGD) | (labels == cv2.GC_PR_FGD)
    if fg.all() or not fg.any():
        return
    no_rect = (0, 0, 0, 0)  # ignored with GC_INIT_WITH_MASK
    cv2.grabCut(bgr, labels, no_rect, bgd, fgd, GRABCUT_ITERATIONS, cv2.GC_INIT_WITH_MASK)


def _seeded_labels(seg_crop: np.ndarray) -> np.ndarray | None:
    """GrabCut labels of a crop from the segmentation; None without foreground or background."""
    salient = seg_crop == schema.SALIENT
    labels = np.full(seg_crop.shape, cv2.GC_PR_BGD, np.uint8)
    labels[salient] = cv2.GC_PR_FGD
    labels[cv2.erode(salient.astype(np.uint8), _ERODE).astype(bool)] = cv2.GC_FGD
    border = np.ones(labels.shape, bool)
    border[2:-2, 2:-2] = False
    labels[border & (labels != cv2.GC_FGD)] = cv2.GC_BGD
    fg = (labels == cv2.GC_FGD) | (labels == cv2.GC_PR_FGD)
    if not fg.any() or fg.all():
        return None
    return labels


def grabcut_box(
    rgb: np.ndarray, box: Box | Sequence[float], *, segmentation: np.ndarray | None = None
) -> np.ndarray:
    """HxW bool: the object GrabCut finds in ``box`` (px), on a crop around it.

    Without ``segmentation`` GrabCut starts from the box alone; with it (HxW
    uint8 0/75/125/255), the box is probable foreground except the
    segmentation's plane and walls (probable background) and the eroded core
    of its salient pixels (sure foreground). The result never leaves the box.
    """
    h, w = rgb.shape[:2]
    out = np.zeros((h, w), bool)
    x0, y0, x1, y1 = _int_box(box, w, h)
    if x1 - x0 < 2 or y1 - y0 < 2:
        return out
    cx0, cy0, cx1, cy1 = _crop_of((x0, y0, x1, y1), w, h)
    bgr = np.ascontiguousarray(rgb[cy0:cy1, cx0:cx1, ::-1])
    inside = (slice(y0 - cy0, y1 - cy0), slice(x0 - cx0, x1 - cx0))
    if segmentation is None:
        labels = np.zeros(bgr.shape[:2], np.uint8)
        _grabcut(bgr, labels, (x0 - cx0, y0 - cy0, x1 - x0, y1 - y0))
    else:
        # The box says where the object is; the segmentation adds its sure
        # core and the plane and walls around it as probable background.
        seg = segmentation[y0:y1, x0:x1]
        salient = seg == schema.SALIENT
        box_labels = np.full(seg.shape, cv2.GC_PR_FGD, np.uint8)
        box_labels[seg == schema.NOT_SALIENT] = cv2.GC_PR_BGD
        box_labels[cv2.erode(salient.astype(np.uint8), _ERODE).astype(bool)] = cv2.GC_FGD
        labels = np.full(bgr.shape[:2], cv2.GC_BGD, np.uint8)
        labels[inside] = box_labels
        fg = (box_labels == cv2.GC_FGD) | (box_labels == cv2.GC_PR_FGD)
        if not fg.any():  # the segmentation calls the whole box background
            labels[inside] = cv2.GC_PR_FGD
        _grabcut(bgr, labels, None)
    fg = (labels == cv2.GC_FGD) | (labels == cv2.GC_PR_FGD)
    out[y0:y1, x0:x1] = fg[inside]
    return out


def _seeded_around_objects(rgb: np.ndarray, segmentation: np.ndarray) -> np.ndarray:
    """The segmentation's salient pixels, redone by seeded GrabCut around each object group."""
    h, w = segmentation.shape
    out = segmentation == schema.SALIENT
    objects = boxes_from_mask(np.where(out, schema.GT_SALIENT, 0).astype(np.uint8))
    crops = _merge_overlapping([_crop_of(_int_box(b, w, h), w, h) for b in objects])
    for x0, y0, x1, y1 in crops:
        labels = _seeded_labels(segmentation[y0:y1, x0:x1])
        if labels is None:
            continue
        _grabcut(np.ascontiguousarray(rgb[y0:y1, x0:x1, ::-1]), labels, None)
        out[y0:y1, x0:x1] = (labels == cv2.GC_FGD) | (labels == cv2.GC_PR_FGD)
    return out


def bootstrap_mask(
    rgb: np.ndarray,
    mode: str,
    *,
    segmentation: np.ndarray | None = None,
    boxes: Iterable[Box] | None = None,
) -> np.ndarray:
    """The first mask of a frame: HxW uint8, 255 salient, 0 not.

    Args:
        rgb: HxWx3 uint8 RGB image.
        mode: one of :data:`MODES` (``none`` gives an empty mask).
        segmentation: HxW uint8 depth segmentation (0/75/125/255); needed by
            ``seg`` and ``seg+grabcut``.
        boxes: object boxes (px) of the frame, e.g. Washington v1's.

    Raises:
        DatasetError: an unknown mode, or a mode that needs the segmentation without it.
    """
    check_mode(mode)
    h, w = rgb.shape[:2]
    boxes = tuple(boxes or ())
    if mode in ("seg", "seg+grabcut") and segmentation is None:
        msg = f"--bootstrap {mode} needs the depth segmentation of the frame"
        raise DatasetError(msg)
    if segmentation is not None and segmentation.shape != (h, w):
        msg = f"Expected a {w}x{h} segmentation, but got {segmentation.shape[1]}x{segmentation.shape[0]}"
        raise DatasetError(msg)
    salient: np.ndarray
    if mode == "none":
        salient = np.zeros((h, w), bool)
    elif mode == "seg":
        salient = np.asarray(segmentation == schema.SALIENT)
    elif mode == "grabcut":
        salient = np.zeros((h, w), bool)
        for box in boxes:
            salient |= grabcut_box(rgb, box)
    elif boxes:
        salient = np.zeros((h, w), bool)
        for box in boxes:
            salient |= grabcut_box(rgb, box, segmentation=segmentation)
    else:
        assert segmentation is not None
        salient = _seeded_around_objects(rgb, segmentation)
    return np.where(salient, schema.GT_SALIENT, schema.GT_NOT_SALIENT).astype(np.uint8)


# -- frames of a dataset ----------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Bootstrapped:
    """The bootstrap of one frame.

    Attributes:
        mask: HxW uint8, 255 salient, 0 not.
        boxes: the dataset's boxes of the frame, else one per connected component.
        seconds: CPU time spent (s).
    """

    mask: np.ndarray
    boxes: tuple[Box, ...]
    seconds: float


class Bootstrapper:
    """Bootstraps frames of one dataset.

    Args:
        dataset: the open :class:`~rliac_data.mcap.reader.Dataset`; when it
            holds a segmentation layer, its masks are used, else frames are
            segmented here (one plane tracker per sequence, frames in the order
            given).
        mode: one of :data:`MODES`.
        params: segmentation parameters (default: the dataset's profile).
    """

    #: Frame fields a bootstrap reads.
    FIELDS = ("rgb", "depth_mm", "pose_map_camera", "segmentation", "gt_boxes", "area")

    def __init__(
        self, dataset: Any, mode: str = "seg+grabcut", *, params: SegmentationParams | None = None
    ) -> None:
        from rliac_data.segmentation.dataset import choose_profile

        self.mode = check_mode(mode)
        self.dataset = dataset
        if params is None:
            params = SegmentationParams.profile(
                choose_profile(None, dataset.info.segmentation_profile)
            )
        self._segmenter = SequenceSegmenter(dataset.camera, params)

    def segmentation(self, frame: Frame) -> np.ndarray:
        """The depth segmentation of ``frame``: the stored layer's, else computed."""
        if frame.segmentation is not None:
            return frame.segmentation
        return self._segmenter(frame).mask

    def __call__(self, frame: Frame) -> Bootstrapped:
        """Bootstrap ``frame`` (read with :attr:`FIELDS`)."""
        start = time.process_time()
        rgb = frame.need("rgb")
        seg = self.segmentation(frame) if self.mode in ("seg", "seg+grabcut") else None
        mask = bootstrap_mask(rgb, self.mode, segmentation=seg, boxes=frame.gt_boxes)
        boxes = frame.gt_boxes if frame.gt_boxes is not None else boxes_from_mask(mask)
        return Bootstrapped(mask, tuple(boxes), time.process_time() - start)


def bootstrap_file(
    ann: AnnotationFile,
    dataset: Any,
    mode: str,
    *,
    who: str = "bootstrap",
    save: bool = True,
    quiet: bool = True,
) -> int:
    """Bootstrap every ``todo`` frame of ``ann`` (in stamp order), saving after each.

    Args:
        ann: the annotation file (with a path when ``save``).
        dataset: its open dataset (checked with :meth:`AnnotationFile.check_dataset`).
        mode: one of :data:`MODES`; ``none`` leaves the frames ``todo``.
        who: the history entry's author.
        save: save the file after every frame (atomic), so a killed run
            loses at most one frame's work.
        quiet: no progress bar.

    Returns:
        Frames bootstrapped.
    """
    check_mode(mode)
    ann.check_dataset(dataset)
    todo = [n for n in dataset.names if n in ann.frames and ann.frames[n].status == "todo"]
    if mode == "none" or not todo:
        return 0
    boot = Bootstrapper(dataset, mode)
    done = 0
    frames = dataset.iter_frames(fields=Bootstrapper.FIELDS, names=todo)
    for frame in progress(frames, total=len(todo), desc="bootstrap", quiet=quiet):
        result = boot(frame)
        current = ann.frames[frame.name]
        ann.put(
            current.with_mask(
                result.mask,
                status="bootstrapped",
                who=who,
                seconds=result.seconds,
                action=f"bootstrap {mode}",
                boxes=result.boxes,
                area=frame.area if current.area is None else None,
            )
        )
        done += 1
        if save:
            ann.save()
    return done


__all__ = [
    "MODES",
    "Bootstrapped",
    "Bootstrapper",
    "SUPERPIXELS_640x480",
    "bootstrap_file",
    "bootstrap_mask",
    "boxes_from_mask",
    "check_mode",
    "grabcut_box",
    "superpixel_counts",
    "superpixel_scales",
    "superpixels",
]
