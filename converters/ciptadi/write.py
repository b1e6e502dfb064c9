"""Writer of a synthetic building in the Ciptadi / GIT layout (``synth --format ciptadi``).

Layout (three folders, one file per frame, matching stems)::

    OUT/RGB/<stem>.png     RGB, 8-bit
    OUT/depth/<stem>.png   depth: uint16 mm (default), or 8-bit normalised
    OUT/GT/<stem>.png      saliency ground truth, 0 / 255
    OUT/manifest.json

Stems are the frame numbers from 1, four digits (``0001``). The real set's
ground truth is binary, so the generator's "ignore" pixels (128) are written
as 0; with ``normalised_depth=True`` each depth image is scaled so that its
farthest reading is 255 (1..255, 0 = no reading), which is not metric. The
manifest records exactly what the files hold (``depth_sha256`` of the 8-bit
values as uint16, as the converter stores them; ``gt_sha256`` of the 0/255 mask).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.converters._common import atomic_folder
from rliac_data.files import write_png
from rliac_data.manifest import NativeOutput, array_digest, frame_record, write_manifest
from rliac_data.progress import progress

FORMAT = "ciptadi"
FOLDERS = ("RGB", "depth", "GT")


def stem(index: int) -> str:
    """File stem of 0-based frame ``index``: ``0001``, ``0002``, ..."""
    return f"{index + 1:04d}"


def normalise_depth(depth_mm: np.ndarray) -> np.ndarray:
    """8-bit normalised depth: the farthest reading -> 255, others 1..255, none -> 0."""
    out = np.zeros(depth_mm.shape, dtype=np.uint8)
    valid = depth_mm > 0
    if valid.any():
        top = float(depth_mm[valid].max())
        out[valid] = np.clip(np.rint(depth_mm[valid] * (255.0 / top)), 1, 255).astype(np.uint8)
    return out


def binary_gt(gt: np.ndarray) -> np.ndarray:
    """0/255 mask: salient (255) stays, everything else (ignore included) becomes 0."""
    return np.where(gt == 255, 255, 0).astype(np.uint8)


def write(
    building: Any,
    out: Path,
    *,
    force: bool = False,
    quiet: bool = False,
    normalised_depth: bool = False,
    **_: Any,
) -> NativeOutput:
    """Write ``building`` in the Ciptadi layout into folder ``out``.

    Args:
        building: the generated building.
        out: output folder.
        force: replace an existing non-empty folder.
        quiet: no progress bar.
        normalised_depth: write 8-bit normalised depth instead of uint16 mm.

    Returns:
        ``out``, the file stem of each frame (``0001``, ...) and the eval split.
    """
    out = Path(out)
    records = []
    with atomic_folder(out, force=force) as tmp:
        views = progress(building.views(), total=building.frame_count, desc=FORMAT, quiet=quiet)
        for index, view in enumerate(views):
            frame = view.frame
            s = stem(index)
            depth = normalise_depth(frame.depth_mm) if normalised_depth else frame.depth_mm
            gt = None if frame.gt_saliency is None else binary_gt(frame.gt_saliency)
            write_png(tmp / "RGB" / f"{s}.png", frame.rgb)
            write_png(tmp / "depth" / f"{s}.png", depth)
            if gt is not None:
                write_png(tmp / "GT" / f"{s}.png", gt)
            stored = replace(frame, depth_mm=depth.astype(np.uint16), gt_saliency=gt)
            records.append(
                frame_record(
                    stored,
                    name=s,
                    sequence=view.sequence,
                    index=index,
                    depth_bits=8 if normalised_depth else 16,
                    source_depth_sha256=array_digest(frame.depth_mm),
                    files={f: f"{f}/{s}.png" for f in FOLDERS if f != "GT" or gt is not None},
                )
            )
        for folder in FOLDERS:
            (tmp / folder).mkdir(exist_ok=True)
    return write_manifest(
        out,
        building,
        format_name=FORMAT,
        frames=records,
        force=True,
        depth_metric=not normalised_depth,
    )


__all__ = ["FOLDERS", "FORMAT", "binary_gt", "normalise_depth", "stem", "write"]
