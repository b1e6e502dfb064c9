"""Exact ground truth of a recording as an annotation file: how the generator's truth
reaches a dataset through the same door as a person's.

A synthetic building knows its ground truth exactly. It does not hide it in
a side file that converters would have to read: beside every native format
it writes (a ROS bag, a Washington folder, ...), it writes an annotation file
(:func:`truth_file`, saved at :func:`sidecar_path`) whose frames are
``done`` by ``generator``, under the names the converter will give them. A
user then commits it as a ground-truth layer, exactly as they would commit
their own annotations::

    rliac-data convert bag/office.bag office.mcap
    rliac-data annotations commit bag/office.bag.annotations.json \\
        --dataset office.mcap -o office.gt.mcap
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from rliac_data.annotations.file import (
    AnnotationFile,
    DatasetRef,
    FrameAnnotation,
    HistoryEntry,
    split_mask,
)
from rliac_data.errors import DatasetError
from rliac_data.frame import Frame

#: File name suffix of the annotation file beside a recording.
SIDECAR_SUFFIX = ".annotations.json"


def sidecar_path(output: Path) -> Path:
    """The annotation file beside recording ``output`` (``ensta.bag`` -> ``ensta.bag.annotations.json``;
    a folder holds ``annotations.json``)."""
    output = Path(output)
    if output.is_dir():
        return output / SIDECAR_SUFFIX.lstrip(".")
    return output.with_name(output.name + SIDECAR_SUFFIX)


def truth_frame(
    frame: Frame, *, name: str | None = None, who: str = "generator"
) -> FrameAnnotation:
    """The ``done`` annotation of a frame that carries its exact ground truth.

    Args:
        frame: a frame with ``gt_saliency`` (and ``gt_boxes``, ``area`` where known).
        name: the frame's name in the converted dataset (default ``frame.name``).
        who: the author recorded in the history.

    The history's time is the frame's own stamp (the truth is known when the
    frame is made), so the same recording gives a byte-identical file.

    Raises:
        DatasetError: the frame has no ground-truth mask.
    """
    mask = frame.need("gt_saliency")
    salient, ignore = split_mask(mask, where=f"frame {frame.name}")
    return FrameAnnotation(
        name=name or frame.name,
        stamp_ns=int(frame.stamp_ns),
        status="done",
        salient=salient,
        ignore=ignore,
        boxes=frame.gt_boxes,
        area=frame.area,
        history=(HistoryEntry(who, _stamp_iso(frame.stamp_ns), 0.0, "exact ground truth"),),
    )


def _stamp_iso(stamp_ns: int) -> str:
    when = datetime.fromtimestamp(stamp_ns // 1_000_000_000, UTC)
    return when.isoformat().replace("+00:00", "Z")


def truth_file(
    dataset_name: str,
    size: tuple[int, int],
    frames: Iterable[FrameAnnotation],
    *,
    eval_split: Iterable[str] = (),
    selection: Mapping[str, object] | None = None,
) -> AnnotationFile:
    """An annotation file of exact ground truth, not yet bound to one dataset version.

    Args:
        dataset_name: name of the dataset the frames belong to.
        size: (width, height) of the images (px).
        frames: the frames' annotations (:func:`truth_frame`).
        eval_split: frames held out for evaluation (names as in ``frames``).
        selection: how the frames and the split were chosen.
    """
    width, height = size
    out = AnnotationFile(
        DatasetRef(dataset_name, int(width), int(height)),
        eval_split=tuple(eval_split),
        selection=dict(selection or {"method": "generator", "frames": "all"}),
    )
    for frame in frames:
        out.put(frame)
    unknown = [n for n in out.eval_split if n not in out]
    if unknown:
        msg = f"eval-split frame {unknown[0]} has no ground truth in the annotation file"
        raise DatasetError(msg)
    return out


def dataset_truth(
    dataset: Any, *, names: Iterable[str] | None = None, who: str = "dataset"
) -> AnnotationFile:
    """The ground truth an open dataset already holds, as an annotation file bound to it.

    For measuring a bootstrap or a person against it (``annotations agree``),
    or for correcting it in another tool (``annotations export``). Frames
    without a ground-truth mask are left out; the eval split is the
    dataset's, restricted to them.

    Args:
        dataset: the open :class:`~rliac_data.mcap.reader.Dataset` (truth
            from its base file or a ground-truth layer).
        names: only these frames (e.g. those of another annotation file).
        who: the author recorded in the history.

    Raises:
        DatasetError: no frame (of ``names``) has a ground-truth mask.
    """
    wanted = None if names is None else set(names)
    fields = ("gt_saliency", "gt_boxes", "area")
    frames = [
        truth_frame(f, who=who)
        for f in dataset.iter_frames(fields=fields, names=wanted)
        if f.gt_saliency is not None
    ]
    if not frames:
        msg = f"{dataset.info.files[0]}: no frame has a ground-truth mask (/ground_truth/saliency)"
        raise DatasetError(msg)
    have = {f.name for f in frames}
    size = (dataset.camera.width, dataset.camera.height)
    split = [n for n in dataset.eval_split if n in have]
    out = truth_file(
        dataset.info.dataset_name,
        size,
        frames,
        eval_split=split,
        selection={"method": "dataset truth"},
    )
    out.dataset = DatasetRef.of(dataset)
    return out


class TruthRecorder:
    """A building whose views leave their exact ground truth behind as a native writer renders them.

    Native writers render each view once; the recorder keeps the view's
    ground truth (as RLE, a few hundred bytes a frame) on the way, so the
    annotation file costs no second rendering. ``save`` writes it beside the
    writer's output (:func:`sidecar_path`) under the converted frame names.

    Args:
        building: a generated building (``views()``, ``camera``, ``name``).
    """

    def __init__(self, building: Any) -> None:
        self._building = building
        self._frames: dict[str, FrameAnnotation] = {}

    def __getattr__(self, name: str) -> Any:
        return getattr(self._building, name)

    def views(self) -> Iterator[Any]:
        """The building's views, each one's truth recorded as it passes."""
        for view in self._building.views():
            self._frames[view.frame.name] = truth_frame(view.frame)
            yield view

    def save(self, output: Any) -> Path:
        """Write the truth file beside ``output`` (a ``NativeOutput``); returns its path."""
        names = output.frame_names
        frames = [replace(f, name=names.get(f.name, f.name)) for f in self._frames.values()]
        eval_split = [n for n in output.eval_split if n in {f.name for f in frames}]
        camera = self._building.camera
        ann = truth_file(
            self._building.name,
            (camera.width, camera.height),
            frames,
            eval_split=eval_split,
            selection={"method": "generator", "frames": "all", "eval_split": "building"},
        )
        path = sidecar_path(output.path)
        ann.save(path)
        return path


__all__ = [
    "SIDECAR_SUFFIX",
    "TruthRecorder",
    "dataset_truth",
    "sidecar_path",
    "truth_file",
    "truth_frame",
]
