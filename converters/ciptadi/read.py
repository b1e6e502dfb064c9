"""The Ciptadi / GIT RGB-D saliency set into the unified schema (``convert --from ciptadi``).

Layout: ``RGB/``, ``depth/`` and ``GT/`` folders (names matched without
regard to case) whose files pair by stem; RGB and GT may be PNG, JPEG or BMP,
depth is PNG. Frames are named by their stem, in natural order, 1 s apart
(the set is 80 separate frames, not a sequence). Depth in another file type
(JPEG, BMP) is named in the skip reasons, never silently left out.

- 16-bit depth is metric: counts of ``[depth] scale_m`` metres (default 1 mm).
- 8-bit depth is normalised (not metric): it is stored as is (0..255) in the
  16UC1 depth topic and the metadata says ``depth_metric = false``, so that
  depth segmentation refuses it with a clear message.
- GT is binarised at 128: values >= 128 -> 255 (salient), others 0.
- A frame without GT keeps no mask; a frame without depth is skipped.

All frames must share one depth kind (that of the first readable frame).
The set carries no evaluation split (``--eval-split`` sets one). Intrinsics
and depth scale come from the profile ``ciptadi/profile.toml`` (the Kinect
defaults, scaled to the image size), or from ``--profile``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.converters._common import (
    CAMERA_KEYS,
    CameraProfile,
    ConversionLog,
    ProfileKeys,
    load_frame_images,
    profile_sets,
)
from rliac_data.converters._common import load_profile as _load_profile
from rliac_data.converters.options import ConversionSummary, ConvertOptions, SourceInfo
from rliac_data.errors import ConversionError, DatasetError
from rliac_data.files import read_png
from rliac_data.frame import Frame
from rliac_data.mcap.writer import DatasetWriter
from rliac_data.progress import progress

NAME = "ciptadi"
#: Stamp step between frames (ns): the set is not a sequence.
FRAME_STEP_NS = 1_000_000_000
_IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
#: Depth must be lossless and may be 16-bit: PNG or TIFF (JPEG is lossy, BMP 8-bit only).
_DEPTH_SUFFIXES = (".png", ".tif", ".tiff")


@dataclass(frozen=True)
class CiptadiProfile(CameraProfile):
    """Conventions of the set (``ciptadi/profile.toml``).

    Attributes:
        depth_scale_m: metres per count of 16-bit depth.
    """

    depth_scale_m: float


_PROFILE_KEYS: ProfileKeys = {
    "camera": CAMERA_KEYS,
    "depth": {"scale_m": "depth_scale_m"},
}


def load_profile(path: Path | None = None) -> CiptadiProfile:
    """The Ciptadi profile in TOML file ``path`` over the default one (None = the default)."""
    default = resources.files(__package__) / "profile.toml"
    return _load_profile(CiptadiProfile, _PROFILE_KEYS, default, path)


def _subfolder(root: Path, name: str) -> Path | None:
    for child in sorted(root.iterdir()) if root.is_dir() else ():
        if child.is_dir() and child.name.lower() == name.lower():
            return child
    return None


def _natural_key(stem: str) -> tuple[Any, ...]:
    return tuple(int(p) if p.isdigit() else p for p in re.split(r"(\d+)", stem))


def _by_stem(folder: Path | None, suffixes: tuple[str, ...]) -> dict[str, Path]:
    if folder is None:
        return {}
    files = [p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in suffixes]
    return {p.stem: p for p in sorted(files)}


def detect(source: Path) -> str | None:
    """Describe a Ciptadi folder at ``source``, or None if it is not one."""
    source = Path(source)
    rgb, depth = _subfolder(source, "RGB"), _subfolder(source, "depth")
    if rgb is None or depth is None:
        return None
    gt = _subfolder(source, "GT")
    n_rgb = len(_by_stem(rgb, _IMAGE_SUFFIXES))
    n_gt = len(_by_stem(gt, _IMAGE_SUFFIXES))
    return f"Ciptadi / GIT folder: {n_rgb} RGB frames, {n_gt} GT masks"


def binarise(gt: np.ndarray) -> np.ndarray:
    """0/255 mask of a ground-truth image: >= 128 -> 255."""
    return np.where(gt >= 128, 255, 0).astype(np.uint8)


@dataclass(frozen=True)
class _Layout:
    rgb: dict[str, Path]
    depth: dict[str, Path]
    unsupported_depth: dict[str, Path]
    gt: dict[str, Path]
    stems: list[str]
    size: tuple[int, int]
    depth_bits: int


def _layout(source: Path) -> _Layout:
    source = Path(source)
    rgb_dir, depth_dir = _subfolder(source, "RGB"), _subfolder(source, "depth")
    if rgb_dir is None or depth_dir is None:
        msg = f"{source}: expected RGB/, depth/ and GT/ folders of images with matching stems"
        raise ConversionError(msg)
    rgb_files = _by_stem(rgb_dir, _IMAGE_SUFFIXES)
    depth_files = _by_stem(depth_dir, _DEPTH_SUFFIXES)
    unsupported = _by_stem(depth_dir, tuple(s for s in _IMAGE_SUFFIXES if s not in _DEPTH_SUFFIXES))
    gt_files = _by_stem(_subfolder(source, "GT"), _IMAGE_SUFFIXES)
    stems = sorted(set(rgb_files) | set(depth_files) | set(unsupported), key=_natural_key)
    if not stems:
        msg = f"{source}: RGB/ and depth/ hold no images"
        raise ConversionError(msg)
    first = _first_frame(stems, rgb_files, depth_files)
    if first is None:
        msg = f"{source}: no frame has a readable RGB image and depth"
        if unsupported:
            kinds = ", ".join(sorted({p.suffix.lower() for p in unsupported.values()}))
            msg += (
                f" (depth/ holds {len(unsupported)} {kinds} files: depth must be PNG "
                "or TIFF, 16-bit counts or 8-bit normalised)"
            )
        raise ConversionError(msg)
    return _Layout(rgb_files, depth_files, unsupported, gt_files, stems, first[0], first[1])


def probe(source: Path, options: ConvertOptions) -> SourceInfo:
    """Camera and depth kind of a Ciptadi folder (from its first readable frame)."""
    layout = _layout(source)
    camera = load_profile(options.profile).camera_for(*layout.size)
    metric = layout.depth_bits == 16
    return SourceInfo(
        dataset_name=Path(source).name,
        camera=camera,
        source_format="ciptadi",
        converter="rliac ciptadi",
        poses="none",
        depth_metric=metric,
        segmentation_profile="tabletop" if metric else None,
        intrinsics="calibrated" if profile_sets(options.profile, "camera") else "assumed",
        description=detect(source) or "",
    )


def convert(source: Path, writer: DatasetWriter, options: ConvertOptions) -> ConversionSummary:
    """Convert a Ciptadi / GIT folder (see the module docstring).

    Args:
        source: the folder holding ``RGB/``, ``depth/`` and ``GT/``.
        writer: the open writer, made from :func:`probe`'s :class:`SourceInfo`.
        options: the user's options.
    """
    source = Path(source)
    layout = _layout(source)
    rgb_files, depth_files, gt_files, stems = layout.rgb, layout.depth, layout.gt, layout.stems
    depth_bits = layout.depth_bits
    # 8-bit depth is normalised, not metric: stored as it is
    scale_m = load_profile(options.profile).depth_scale_m
    mm_per_count = scale_m * 1000.0 if depth_bits == 16 else 1.0
    width, height = writer.camera.size
    log = ConversionLog(source, NAME, options)
    without_gt = 0
    for index, stem in enumerate(progress(stems, desc="ciptadi", quiet=options.quiet)):
        stamp = index * FRAME_STEP_NS
        if not log.keep(stamp):
            continue
        if stem not in depth_files and stem in layout.unsupported_depth:
            path = layout.unsupported_depth[stem]
            detail = f"{path.name}: depth must be PNG or TIFF (16-bit counts or 8-bit normalised)"
            log.skip(stem, f"unsupported depth file type {path.suffix.lower()}", detail)
            continue
        images = load_frame_images(
            stem,
            rgb_files.get(stem),
            depth_files.get(stem),
            log,
            size=(width, height),
            depth_bits=(depth_bits,),
            mm_per_count=mm_per_count,
        )
        if images is None:
            continue
        rgb, depth = images
        gt = None
        if stem in gt_files:
            try:
                gt = binarise(read_png(gt_files[stem], kind="mask"))
            except DatasetError as err:
                log.skip(stem, "unreadable image", str(err))
                continue
            if gt.shape != depth.shape:
                detail = f"{gt_files[stem].name} is {gt.shape[1]}x{gt.shape[0]}"
                log.skip(stem, "GT size mismatch", detail)
                continue
        else:
            without_gt += 1
        writer.write_frame(
            Frame(
                name=stem,
                stamp_ns=stamp,
                rgb=rgb,
                depth_mm=depth,
                gt_saliency=gt,
            )
        )
        log.wrote(stem)
    notes = [] if depth_bits == 16 else ["depth is 8-bit normalised: stored as not metric"]
    if without_gt:
        notes.append(f"{without_gt} frames have no GT mask")
    return log.finish(writer, notes=notes)


def _first_frame(
    stems: list[str], rgb_files: dict[str, Path], depth_files: dict[str, Path]
) -> tuple[tuple[int, int], int] | None:
    """((width, height), depth bits) of the first frame whose RGB and depth read."""
    for stem in stems:
        if stem not in rgb_files or stem not in depth_files:
            continue
        try:
            rgb = read_png(rgb_files[stem], kind="rgb")
            depth = read_png(depth_files[stem], kind="depth")
        except DatasetError:
            continue
        return (rgb.shape[1], rgb.shape[0]), 16 if depth.dtype == np.uint16 else 8
    return None


__all__ = [
    "FRAME_STEP_NS",
    "NAME",
    "CiptadiProfile",
    "binarise",
    "convert",
    "detect",
    "load_profile",
    "probe",
]
