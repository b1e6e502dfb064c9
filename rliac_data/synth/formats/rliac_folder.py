"""Writer of a synthetic building in the reference program's folder layout (``--format rliac-folder``).

Layout, as the reference C++ program reads it (PAPER.md section 6)::

    OUT/image_data/imgNNN.png          RGB, 8-bit (NNN = frame number from 000)
    OUT/image_data/imgNNN_depth.png    depth, uint16 mm, 0 = no reading
    OUT/image_data/imgNNN_GT.png       segmentation mask, 0 / 75 / 125 / 255
    OUT/input_region_map.dat           "[image_data/imgNNN.png] = k" a frame
    OUT/region_map.dat                 "n = [up,down,left,right,stay],[costs],[model];"
    OUT/rliac_frames.txt               frame names, stamps, eval flags (ours)
    OUT/manifest.json

The ``_GT`` masks are the generator's ground truth in the reference
encoding (salient 255 -> 255, not salient 0 -> 0, ignore 128 -> 125
undetermined): what a perfect segmentation would give, byte-identical from
run to run. With ``segmentation="depth"`` they are what the reference
program pre-computes, the depth segmentation of :mod:`rliac_data.segmentation`
(the building's profile, ``floor`` or ``tabletop``; the plane tracked along
each sequence, the camera's up direction from its pose), in the same 0 / 75
/ 125 / 255 encoding; open3d's RANSAC makes that output vary slightly from
run to run, so it is not the default. Regions are the building's region
layout (renumbered 0..N-1 in sorted id order), move costs the centroid
distance over 0.5 m/s; a building without a layout gets one region per
sequence, in a row. ``rliac_frames.txt`` is ignored by the reference program
and lets the converter restore frame names, stamps and the eval split.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

from rliac_data.errors import DatasetError
from rliac_data.export import (
    IMAGE_DIR,
    atomic_folder,
    image_stem,
    segmentation_from_gt,
    write_rliac_folder,
)
from rliac_data.progress import progress
from rliac_data.regions import region_ids
from rliac_data.synth.formats._manifest import array_digest, frame_record, write_manifest

FORMAT = "rliac-folder"


def write(
    building: Any,
    out: Path,
    *,
    force: bool = False,
    quiet: bool = False,
    segmentation: str = "gt",
    **_: Any,
) -> Path:
    """Write ``building`` in the reference folder layout into folder ``out``.

    Args:
        building: the generated building.
        out: output folder.
        force: replace an existing non-empty folder.
        quiet: no progress bar.
        segmentation: ``gt`` (the ground truth re-encoded, deterministic) or
            ``depth`` (depth segmentation, as the reference program computes
            it) for the ``imgNNN_GT.png`` masks.

    Returns:
        ``out``.
    """
    if segmentation not in ("depth", "gt"):
        msg = f"Expected segmentation to be 'depth' or 'gt', but got {segmentation!r}"
        raise DatasetError(msg)
    out = Path(out)
    segment = _depth_segmenter(building) if segmentation == "depth" else None
    layout = None if building.regions is None else json.loads(building.regions.to_json())
    index = {r: k for k, r in enumerate(region_ids(layout))} if layout is not None else {}
    records = []
    sequences: dict[str, int] = {}

    def frames() -> Any:
        views = progress(building.views(), total=building.frame_count, desc=FORMAT, quiet=quiet)
        for number, view in enumerate(views):
            frame = view.frame
            if segment is not None:
                seg = segment(view)
            elif frame.gt_saliency is not None:
                seg = segmentation_from_gt(frame.gt_saliency)
            else:
                seg = None
            stem = image_stem(number)
            if layout is not None:
                region = index[int(layout["frame_region"][frame.name])]
            else:
                region = sequences.setdefault(view.sequence, len(sequences))
            records.append(
                frame_record(
                    frame,
                    sequence=view.sequence,
                    index=view.index,
                    region=region,
                    segmentation_sha256=None if seg is None else array_digest(seg),
                    files={
                        "rgb": f"{IMAGE_DIR}/{stem}.png",
                        "depth": f"{IMAGE_DIR}/{stem}_depth.png",
                        "segmentation": None if seg is None else f"{IMAGE_DIR}/{stem}_GT.png",
                    },
                )
            )
            yield replace(frame, segmentation=seg)

    with atomic_folder(out, force=force) as tmp:
        write_rliac_folder(tmp, frames(), layout=layout, eval_split=building.eval_split)
    write_manifest(
        out,
        building,
        format_name=FORMAT,
        frames=records,
        force=True,
        region_index={str(k): v for k, v in index.items()},
        segmentation=segmentation,
    )
    return out


def _depth_segmenter(building: Any) -> Any:
    """A function view -> segmentation mask, tracking the plane along each sequence."""
    from rliac_data.segmentation import SegmentationParams, Segmenter, up_from_pose

    segmenter = Segmenter(building.camera, SegmentationParams.profile(building.profile))
    current: list[str] = []

    def segment(view: Any) -> Any:
        if current != [view.sequence]:
            segmenter.reset()
            current[:] = [view.sequence]
        up = up_from_pose(view.frame.pose_map_camera)
        return segmenter(view.frame.depth_mm, up_camera=up).mask

    return segment


__all__ = ["FORMAT", "write"]
