"""What ``rliac-data info`` reports about a dataset."""

from __future__ import annotations

from typing import Any

from rliac_data import schema
from rliac_data.mcap.reader import Dataset


def dataset_summary(ds: Dataset) -> dict[str, Any]:
    """Frames, duration (s), topics with counts and types, camera, poses, grid, GT coverage.

    ``depth_registration`` is the ``rliac.depth`` record of a converted
    recording (how depth was registered to rgb), None for other datasets.

    ``gt_box_frames`` counts the frames annotated with boxes (a box array,
    empty when the frame has no object), ``gt_frames_with_boxes`` those with
    at least one box.
    """
    counts = ds.message_counts()
    types = ds.topic_types()
    start, end = None, None
    for f in ds.files:
        stats = f.summary.statistics
        if stats is None:
            continue
        if stats.message_count:
            start = (
                stats.message_start_time if start is None else min(start, stats.message_start_time)
            )
            end = stats.message_end_time if end is None else max(end, stats.message_end_time)
    grid = ds.occupancy_grid()
    cam = ds.camera
    n = len(ds)
    gt = counts.get(schema.GT_SALIENCY.name, 0)
    return {
        "files": list(ds.info.files),
        "dataset_name": ds.info.dataset_name,
        "source_format": ds.info.source_format,
        "frames": n,
        "duration_s": 0.0 if start is None or end is None else (end - start) / 1e9,
        "topics": {t: {"type": types[t], "count": counts.get(t, 0)} for t in sorted(types)},
        "image_size": [cam.width, cam.height],
        "intrinsics": {"fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy},
        "intrinsics_source": ds.info.intrinsics,
        "poses": ds.info.poses,
        "depth_metric": ds.info.depth_metric,
        "depth_registration": ds.metadata(schema.DEPTH_METADATA_NAME),
        "grid": None
        if grid is None
        else {
            "cells": [grid.width, grid.height],
            "resolution_m": grid.resolution_m,
            "size_m": [grid.width * grid.resolution_m, grid.height * grid.resolution_m],
        },
        "gt_saliency_frames": gt,
        "gt_coverage": gt / n if n else 0.0,
        "gt_box_frames": counts.get(schema.GT_BOXES.name, 0),
        "gt_frames_with_boxes": _frames_with_boxes(ds, counts),
        "eval_split": len(ds.eval_split),
        "areas": list(ds.info.areas),
        "content_hash": ds.info.content_hash,
    }


def _frames_with_boxes(ds: Dataset, counts: dict[str, int]) -> int:
    """Frames whose ground-truth box array holds a box (an empty array = annotated, no object)."""
    if not counts.get(schema.GT_BOXES.name):
        return 0
    frames = ds.iter_frames(fields=("gt_boxes",))
    return sum(1 for f in frames if f.gt_boxes)


def _registration_words(record: dict[str, str] | None) -> str:
    """How depth came to be registered to rgb (the ``rliac.depth`` record), "" when unknown."""
    if not record:
        return ""
    how = record.get("registration", "")
    if how == "rliac":
        return f", registered to rgb at conversion from {record.get('depth_frame', '?')}"
    if how == "source":
        return f", registered to rgb in the recording ({record.get('depth_topic', '?')})"
    if how == "none":
        return ", kept as recorded (--no-register): not checked to be registered to rgb"
    return ""


def format_summary(s: dict[str, Any]) -> str:
    """Human-readable lines of :func:`dataset_summary`."""
    lines = [
        f"dataset      {s['dataset_name']} ({s['source_format']})",
        f"files        {', '.join(s['files'])}",
        f"frames       {s['frames']} over {s['duration_s']:.1f} s",
        f"image        {s['image_size'][0]}x{s['image_size'][1]} px, fx {s['intrinsics']['fx']:.1f} "
        f"fy {s['intrinsics']['fy']:.1f} cx {s['intrinsics']['cx']:.1f} cy {s['intrinsics']['cy']:.1f}"
        + (
            " (assumed: no calibration in the source; square pixels, Kinect 1 field of view)"
            if s["intrinsics_source"] == "assumed"
            else ""
        ),
        f"depth        {'mm' if s['depth_metric'] else 'not metric'}"
        + _registration_words(s.get("depth_registration")),
        f"poses        {s['poses']}",
    ]
    g = s["grid"]
    lines.append(
        "grid         none"
        if g is None
        else f"grid         {g['cells'][0]}x{g['cells'][1]} cells of {g['resolution_m']} m "
        f"({g['size_m'][0]:.1f} x {g['size_m'][1]:.1f} m)"
    )
    lines += [
        f"ground truth saliency on {s['gt_saliency_frames']} frames ({100 * s['gt_coverage']:.0f}%), "
        f"boxes annotated on {s['gt_box_frames']} ({s['gt_frames_with_boxes']} with at least one box)",
        f"eval split   {s['eval_split']} frames",
        f"areas        {', '.join(s['areas']) or '-'}",
        "topics",
    ]
    width = max((len(t) for t in s["topics"]), default=0)
    for topic, t in s["topics"].items():
        lines.append(f"  {topic:<{width}}  {t['count']:>7}  {t['type']}")
    return "\n".join(lines)


__all__ = ["dataset_summary", "format_summary"]
