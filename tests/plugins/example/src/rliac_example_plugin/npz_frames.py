"""A source format as a converter plug-in: a folder of ``camera.json`` and ``frames/*.npz``.

``camera.json`` holds the pinhole intrinsics (``width``, ``height``, ``fx``,
``fy``, ``cx``, ``cy``; px); each ``frames/<stem>.npz`` holds ``rgb`` (HxWx3
uint8), ``depth_mm`` (HxW uint16, mm), ``stamp_ns`` and, where annotated,
``gt_saliency`` (HxW uint8, 255 / 0 / 128). Frames are named ``<folder>/<stem>``
and written in stamp order; there are no poses.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.camera import Camera
from rliac_data.converters.options import ConversionSummary, ConvertOptions, SourceInfo
from rliac_data.errors import ConversionError
from rliac_data.frame import Frame


def _frames(source: Path) -> list[Path]:
    return sorted((source / "frames").glob("*.npz"))


def detect(source: Path) -> str | None:
    """One line saying what ``source`` is, or None when it is no npz-frames folder."""
    source = Path(source)
    if not (source / "camera.json").is_file() or not (source / "frames").is_dir():
        return None
    return f"npz-frames folder: {len(_frames(source))} frames"


def probe(source: Path, options: ConvertOptions) -> SourceInfo:
    """The camera of ``camera.json``."""
    del options
    path = Path(source) / "camera.json"
    try:
        cam: dict[str, Any] = json.loads(path.read_text())
        camera = Camera(
            width=int(cam["width"]),
            height=int(cam["height"]),
            fx=float(cam["fx"]),
            fy=float(cam["fy"]),
            cx=float(cam["cx"]),
            cy=float(cam["cy"]),
        )
    except (OSError, ValueError, KeyError) as err:
        msg = f"{path}: expected the intrinsics width, height, fx, fy, cx, cy ({err})"
        raise ConversionError(msg) from err
    return SourceInfo(
        dataset_name=Path(source).name,
        camera=camera,
        source_format="npz-frames",
        converter="rliac-example-plugin",
        poses="none",
    )


def convert(source: Path, writer: Any, options: ConvertOptions) -> ConversionSummary:
    """Write every frame of the folder into ``writer``, in stamp order."""
    source = Path(source)
    loaded = []
    for path in _frames(source)[:: max(1, options.every)]:
        with np.load(path) as data:
            gt = data["gt_saliency"] if "gt_saliency" in data.files else None
            loaded.append(
                Frame(
                    name=f"{source.name}/{path.stem}",
                    stamp_ns=int(data["stamp_ns"]),
                    rgb=data["rgb"],
                    depth_mm=data["depth_mm"],
                    gt_saliency=gt,
                )
            )
    if not loaded:
        msg = f"{source}: no frames/*.npz to convert"
        raise ConversionError(msg)
    for frame in sorted(loaded, key=lambda f: f.stamp_ns):
        writer.write_frame(frame)
    writer.set_eval_split([f.name for f in loaded])
    return ConversionSummary(source, "npz-frames", frames_written=len(loaded))
