"""The reference folder layout, written: one writer for ``synth`` and for ``export``.

:func:`write_folder` lays frames out as the reference C++ program reads them
(PAPER.md section 6)::

    OUT/image_data/imgNNN.png          RGB, 8-bit (NNN = frame number from 000)
    OUT/image_data/imgNNN_depth.png    depth, uint16 mm, 0 = no reading
    OUT/image_data/imgNNN_GT.png       segmentation mask, 0 / 75 / 125 / 255
    OUT/input_region_map.dat           "[image_data/imgNNN.png] = k" a frame
    OUT/region_map.dat                 "n = [up,down,left,right,stay],[costs],[model];"
    OUT/rliac_frames.txt               frame names, stamps, eval flags (ours)
    OUT/rliac_dataset.json             name, intrinsics, depth kind (ours)

Two callers use it:

- :func:`export` (``rliac-data export --format rliac-folder``) writes a
  unified dataset: ``_GT`` masks from the frame's segmentation (a layer
  given beside the dataset, or the base file), else from its ground truth
  (:func:`segmentation_from_gt`); regions from the ``rliac.regions`` record.
- :func:`write` (``rliac-data synth --format rliac-folder``) writes a
  generated building, with ``manifest.json``: the ``_GT`` masks are the
  ground truth in the reference encoding (salient 255 -> 255, not salient 0
  -> 0, ignore 128 -> 125 undetermined), what a perfect segmentation would
  give, byte-identical from run to run; with ``segmentation="depth"`` they are
  what the reference program pre-computes, the depth segmentation of
  :mod:`rliac_data.segmentation` (the building's profile, one plane tracker
  per sequence, the camera's up direction from its pose); open3d's RANSAC
  makes that vary slightly from run to run, so it is not the default.

Regions are a region layout's (renumbered 0..N-1 in sorted id order, move
costs the centroid distance over 0.5 m/s), else one region per sequence
(:func:`rliac_data.segmentation.sequence_of`), in a row.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data import schema
from rliac_data.converters._common import atomic_folder, left_out
from rliac_data.converters.options import ExportSummary
from rliac_data.converters.rliac_folder.files import (
    DATASET_FILE,
    FRAMES_FILE,
    IMAGE_DIR,
    INPUT_REGION_MAP,
    REGION_MAP,
    FolderDataset,
    FolderFrame,
    image_stem,
    write_dataset_file,
    write_frames_file,
)
from rliac_data.errors import DatasetError
from rliac_data.files import write_png
from rliac_data.frame import Frame
from rliac_data.manifest import NativeOutput, array_digest, frame_record, write_manifest
from rliac_data.mcap.reader import Dataset
from rliac_data.progress import progress
from rliac_data.regions import (
    RegionNode,
    nodes_from_layout,
    region_ids,
    write_input_region_map,
    write_region_map,
)
from rliac_data.schema import (
    GT_IGNORE,
    GT_SALIENT,
    NOT_SALIENT,
    REGIONS_METADATA_NAME,
    SALIENT,
    UNDETERMINED,
)
from rliac_data.segmentation.sequence import sequence_of

FORMAT = "rliac-folder"
#: Topics of the unified schema the format holds (the ground truth as ``_GT``
#: only when a frame has no segmentation; an exporter names what it leaves out).
KEEPS = frozenset(
    {
        schema.FRAME.name,
        schema.RGB.name,
        schema.DEPTH.name,
        schema.CAMERA_INFO.name,
        schema.TF_STATIC.name,
        schema.SEG_MASK.name,
        schema.GT_SALIENCY.name,
    }
)


def segmentation_from_gt(gt: np.ndarray) -> np.ndarray:
    """Reference segmentation encoding of a ground-truth mask.

    255 (salient) stays 255, 128 (ignore) becomes 125 (undetermined), anything
    else 0 (not salient).
    """
    out = np.full(gt.shape, NOT_SALIENT, dtype=np.uint8)
    out[gt == GT_SALIENT] = SALIENT
    out[gt == GT_IGNORE] = UNDETERMINED
    return out


def chain_region_map(count: int, *, cost: float = 1.0) -> list[RegionNode]:
    """A navigation graph for ``count`` regions in a row (left/right neighbours)."""
    nodes = []
    for i in range(count):
        left = i - 1 if i > 0 else i
        right = i + 1 if i + 1 < count else i
        costs = (0.0, 0.0, cost if left != i else 0.0, cost if right != i else 0.0, 0.0)
        nodes.append(RegionNode(i, (i, i, left, right, i), costs, 0))
    return nodes


@dataclass(frozen=True)
class FolderContents:
    """What :func:`write_folder` wrote.

    Attributes:
        frames: the lines of ``rliac_frames.txt``, in image order.
        regions: image stem -> region index in ``input_region_map.dat``.
        masks: ``imgNNN_GT.png`` files written.
    """

    frames: tuple[FolderFrame, ...]
    regions: Mapping[str, int]
    masks: int


def write_folder(
    out: Path,
    frames: Iterable[Frame],
    *,
    layout: Mapping[str, Any] | None = None,
    region_map_text: str | None = None,
    eval_split: Iterable[str] = (),
    segmentation: str = "auto",
    dataset: FolderDataset | None = None,
    force: bool = False,
) -> FolderContents:
    """Write frames into folder ``out`` in the reference layout, atomically.

    Args:
        out: the folder; replaced only on success (an error or Ctrl-C leaves
            it as it was).
        frames: frames with rgb and depth, in stamp order.
        layout: region layout (``frame_region``, ``edges``, ``centroids_m``, ...
            as in the ``rliac.regions`` metadata); its region ids are renumbered
            0..N-1 in sorted order. None = one region per sequence in order of
            appearance, in a row.
        region_map_text: ``region_map.dat`` text to write as is (its indices
            must be the renumbered ones); None = derived from ``layout``.
        eval_split: names of the frames held out for evaluation.
        segmentation: ``auto`` writes ``imgNNN_GT.png`` from the frame's
            segmentation, else from its ground truth (:func:`segmentation_from_gt`),
            else none; ``segmentation`` / ``gt`` use only that source; ``none``
            writes no ``_GT`` files.
        dataset: name, camera and depth kind for ``rliac_dataset.json`` (None = no file).
        force: replace an existing non-empty folder.

    Raises:
        DatasetError: a frame has no region in ``layout``, or lacks the
            segmentation source asked for; ``out`` is not empty without ``force``.
    """
    held_out = set(eval_split)
    index = {r: k for k, r in enumerate(region_ids(layout))} if layout is not None else {}
    frame_region = {} if layout is None else dict(layout.get("frame_region", {}))
    lines: list[FolderFrame] = []
    regions: dict[str, int] = {}
    sequences: dict[str, int] = {}
    masks = 0
    with atomic_folder(Path(out), force=force) as tmp:
        image_dir = tmp / IMAGE_DIR
        image_dir.mkdir()
        for number, frame in enumerate(frames):
            stem = image_stem(number)
            write_png(image_dir / f"{stem}.png", frame.need("rgb"))
            write_png(image_dir / f"{stem}_depth.png", frame.need("depth_mm"))
            seg = _segmentation_of(frame, segmentation)
            if seg is not None:
                write_png(image_dir / f"{stem}_GT.png", seg)
                masks += 1
            if layout is not None:
                if frame.name not in frame_region:
                    msg = f"frame {frame.name}: the region layout gives it no region"
                    raise DatasetError(msg)
                regions[stem] = index[int(frame_region[frame.name])]
            else:
                regions[stem] = sequences.setdefault(sequence_of(frame.name), len(sequences))
            lines.append(FolderFrame(stem, int(frame.stamp_ns), frame.name, frame.name in held_out))
        if region_map_text is not None:
            (tmp / REGION_MAP).write_text(region_map_text, encoding="ascii")
        else:
            nodes = (
                nodes_from_layout(layout)
                if layout is not None
                else chain_region_map(max(len(sequences), 1))
            )
            write_region_map(tmp / REGION_MAP, nodes)
        image_regions = {f"{IMAGE_DIR}/{stem}.png": region for stem, region in regions.items()}
        write_input_region_map(tmp / INPUT_REGION_MAP, image_regions)
        write_frames_file(tmp / FRAMES_FILE, lines)
        if dataset is not None:
            write_dataset_file(tmp / DATASET_FILE, dataset)
    return FolderContents(tuple(lines), regions, masks)


def _segmentation_of(frame: Frame, source: str) -> np.ndarray | None:
    if source in ("auto", "segmentation") and frame.segmentation is not None:
        return np.asarray(frame.segmentation, dtype=np.uint8)
    if source in ("auto", "gt") and frame.gt_saliency is not None:
        return segmentation_from_gt(frame.gt_saliency)
    if source in ("segmentation", "gt"):
        msg = f"frame {frame.name}: it has no {source} to write as imgNNN_GT.png"
        raise DatasetError(msg)
    return None


def layout_from_metadata(record: Mapping[str, str]) -> tuple[dict[str, Any], str | None]:
    """(region layout, ``region_map.dat`` text or None) of an ``rliac.regions`` record.

    The record holds the layout as JSON in ``json`` and, when the dataset came
    from a reference folder, the original ``region_map.dat`` text in ``region_map``.
    """
    try:
        layout = json.loads(record["json"])
        if not isinstance(layout, dict):
            raise TypeError("not a JSON object")
    except (KeyError, ValueError, TypeError) as err:
        msg = f"metadata record rliac.regions: expected a region layout in key 'json' ({err})"
        raise DatasetError(msg) from err
    return layout, record.get("region_map")


def export(
    dataset: Dataset, out: Path, *, force: bool = False, quiet: bool = False
) -> ExportSummary:
    """Write an open unified dataset (or base + layers) as a reference folder ``out``.

    ``rliac_frames.txt`` keeps frame names, stamps and the eval split and
    ``rliac_dataset.json`` the name, intrinsics and depth kind, so that export
    -> convert gives them back. Poses, boxes and areas are not part of the
    format (:data:`KEEPS`; ``export`` names what was left out).
    """
    fields = ("rgb", "depth_mm", "gt_saliency", "segmentation")
    frames = progress(
        dataset.iter_frames(fields), total=len(dataset), desc=f"export {FORMAT}", quiet=quiet
    )
    record = dataset.metadata(REGIONS_METADATA_NAME)
    layout, text = layout_from_metadata(record) if record else (None, None)
    written = write_folder(
        out,
        frames,
        layout=layout,
        region_map_text=text,
        eval_split=dataset.eval_split,
        dataset=FolderDataset(
            name=dataset.info.dataset_name,
            source_format=dataset.info.source_format,
            camera=dataset.camera,
            intrinsics=dataset.info.intrinsics,
            depth_metric=dataset.info.depth_metric,
            segmentation_profile=dataset.info.segmentation_profile,
        ),
        force=force,
    )
    regions = len(set(written.regions.values()))
    lost = left_out(dataset, KEEPS)
    if {schema.SEG_MASK.name, schema.GT_SALIENCY.name} <= set(dataset.message_counts()):
        lost = (*lost, "ground-truth masks (the _GT files hold the segmentation)")
    return ExportSummary(Path(out), FORMAT, len(written.frames), written.masks, regions, lost)


def write(
    building: Any,
    out: Path,
    *,
    force: bool = False,
    quiet: bool = False,
    segmentation: str = "gt",
    **_: Any,
) -> NativeOutput:
    """Write generated ``building`` in the reference folder layout into ``out``, with its manifest.

    Args:
        building: the generated building.
        out: output folder.
        force: replace an existing non-empty folder.
        quiet: no progress bar.
        segmentation: ``gt`` (the ground truth re-encoded, deterministic) or
            ``depth`` (depth segmentation, as the reference program computes
            it) for the ``imgNNN_GT.png`` masks.

    Returns:
        ``out``; frame names and the eval split are the generator's own.
    """
    if segmentation not in ("depth", "gt"):
        msg = f"Expected segmentation to be 'depth' or 'gt', but got {segmentation!r}"
        raise DatasetError(msg)
    out = Path(out)
    segmenter = _depth_segmenter(building) if segmentation == "depth" else None
    layout = None if building.regions is None else json.loads(building.regions.to_json())
    records: list[dict[str, Any]] = []

    def frames() -> Iterable[Frame]:
        views = progress(building.views(), total=building.frame_count, desc=FORMAT, quiet=quiet)
        for number, view in enumerate(views):
            frame = view.frame
            if segmenter is not None:
                seg = np.asarray(segmenter(frame).mask)
            elif frame.gt_saliency is not None:
                seg = segmentation_from_gt(frame.gt_saliency)
            else:
                seg = None
            stem = image_stem(number)
            records.append(
                frame_record(
                    frame,
                    sequence=view.sequence,
                    index=view.index,
                    segmentation_sha256=None if seg is None else array_digest(seg),
                    files={
                        "rgb": f"{IMAGE_DIR}/{stem}.png",
                        "depth": f"{IMAGE_DIR}/{stem}_depth.png",
                        "segmentation": None if seg is None else f"{IMAGE_DIR}/{stem}_GT.png",
                    },
                )
            )
            yield replace(frame, segmentation=seg)

    written = write_folder(
        out,
        frames(),
        layout=layout,
        eval_split=building.eval_split,
        segmentation="segmentation" if segmentation == "depth" else "auto",
        force=force,
    )
    for record, line in zip(records, written.frames, strict=True):
        record["region"] = written.regions[line.stem]
    index = {str(r): k for k, r in enumerate(region_ids(layout))} if layout is not None else {}
    return write_manifest(
        out,
        building,
        format_name=FORMAT,
        frames=records,
        force=True,
        region_index=index,
        segmentation=segmentation,
    )


def _depth_segmenter(building: Any) -> Any:
    """The depth segmentation of the building's frames: one plane tracker per sequence."""
    from rliac_data.segmentation import SegmentationParams, SequenceSegmenter

    return SequenceSegmenter(building.camera, SegmentationParams.profile(building.profile))


__all__ = [
    "FORMAT",
    "KEEPS",
    "FolderContents",
    "chain_region_map",
    "export",
    "layout_from_metadata",
    "segmentation_from_gt",
    "write",
    "write_folder",
]
