"""The reference program's folder format into the unified schema (``convert --from rliac-folder``).

Reads ``image_data/imgNNN.png`` (RGB), ``imgNNN_depth.png`` (uint16 mm) and,
where present, ``imgNNN_GT.png``: the reference program's pre-computed
segmentation (0 / 75 / 125 / 255), stored as ``/segmentation/mask`` of the
frame (with an empty SegBoxes list) in the output file itself, not in a
layer, since it comes with the source. ``input_region_map.dat`` (frame ->
region) and ``region_map.dat`` (navigation graph) go into the metadata record
``rliac.regions``: the region layout as JSON (key ``json``: ``frame_region``
by frame name, ``region_area``, ``edges`` [a, b, direction], ``centroids_m``
laid out from the graph, see :func:`rliac_data.regions.layout_from_nodes`)
and the original ``region_map.dat`` text (key ``region_map``).

Frames are named ``image_data/imgNNN`` and stamped ``1 / stamps.frame_rate_hz``
apart (default 0.2 s: 5 Hz, the robot's rate), unless ``rliac_frames.txt``
(written by ``rliac-data export`` and ``synth``) gives their names, stamps and
eval split, and ``rliac_dataset.json`` (also written by ``export``) their
dataset's name, source format, intrinsics and depth kind. The format has no
poses. Otherwise intrinsics and frame rate come from the profile
``rliac_folder/profile.toml`` (the Kinect defaults for the image size,
``intrinsics = assumed``), or from ``--profile``.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from rliac_data.converters._common import (
    CAMERA_KEYS,
    CameraProfile,
    ConversionLog,
    ProfileKeys,
    first_rgb_size,
    load_frame_images,
    profile_sets,
)
from rliac_data.converters._common import load_profile as _load_profile
from rliac_data.converters.options import ConversionSummary, ConvertOptions, SourceInfo
from rliac_data.converters.rliac_folder.files import (
    DATASET_FILE,
    FRAMES_FILE,
    IMAGE_DIR,
    INPUT_REGION_MAP,
    REGION_MAP,
    FolderFrame,
    read_dataset_file,
    read_frames_file,
)
from rliac_data.errors import ConversionError, DatasetError
from rliac_data.files import read_png
from rliac_data.frame import Frame
from rliac_data.mcap.writer import DatasetWriter
from rliac_data.progress import progress
from rliac_data.regions import layout_from_nodes, read_input_region_map, read_region_map
from rliac_data.schema import REGIONS_METADATA_NAME

NAME = "rliac-folder"
_RGB = re.compile(r"^img(\d+)\.png$")
_SEGMENTATION_VALUES = frozenset((0, 75, 125, 255))


@dataclass(frozen=True)
class FolderProfile(CameraProfile):
    """What a reference folder does not hold (``rliac_folder/profile.toml``).

    Attributes:
        frame_rate_hz: frame rate given to frames without a stamp (Hz).
    """

    frame_rate_hz: float

    def stamp_ns(self, number: int) -> int:
        """Stamp (ns) of image ``imgNNN`` number ``number`` when the folder gives none."""
        return round(number * 1e9 / self.frame_rate_hz)


_PROFILE_KEYS: ProfileKeys = {
    "camera": CAMERA_KEYS,
    "stamps": {"frame_rate_hz": "frame_rate_hz"},
}


def load_profile(path: Path | None = None) -> FolderProfile:
    """The reference-folder profile in TOML file ``path`` over the default one (None = the default)."""
    default = resources.files(__package__) / "profile.toml"
    return _load_profile(FolderProfile, _PROFILE_KEYS, default, path)


def _images(source: Path) -> dict[int, Path]:
    folder = Path(source) / IMAGE_DIR
    if not folder.is_dir():
        return {}
    found = {}
    for path in folder.iterdir():
        match = _RGB.match(path.name)
        if match is not None:
            found[int(match.group(1))] = path
    return dict(sorted(found.items()))


def detect(source: Path) -> str | None:
    """Describe a reference folder at ``source``, or None if it is not one."""
    source = Path(source)
    images = _images(source)
    dat = [n for n in (INPUT_REGION_MAP, REGION_MAP) if (source / n).is_file()]
    if not images or not dat:
        return None
    masks = sum(1 for p in images.values() if p.with_name(f"{p.stem}_GT.png").is_file())
    return f"rliac reference folder: {len(images)} frames, {masks} _GT masks, {', '.join(dat)}"


def _check(source: Path) -> dict[int, Path]:
    source = Path(source)
    if not source.is_dir():
        msg = f"{source}: expected a reference folder (image_data/, *.dat), but it is not a folder"
        raise ConversionError(msg)
    images = _images(source)
    if not images:
        msg = f"{source}: expected image_data/imgNNN.png images, but found none"
        raise ConversionError(msg)
    return images


def probe(source: Path, options: ConvertOptions) -> SourceInfo:
    """Camera and depth kind of a reference folder.

    ``rliac_dataset.json`` (written by ``rliac-data export``) gives the
    dataset's name, intrinsics and depth kind; a ``[camera]`` in the user's
    profile overrides its intrinsics. Without either, the profile's Kinect
    defaults (``intrinsics = assumed``).
    """
    images = _check(source)
    size = first_rgb_size(list(images.values()))
    if size is None:
        msg = f"{Path(source) / IMAGE_DIR}: none of the {len(images)} imgNNN.png images can be read"
        raise ConversionError(msg)
    camera = load_profile(options.profile).camera_for(*size)
    given = profile_sets(options.profile, "camera")
    record = Path(source) / DATASET_FILE
    if not record.is_file():
        return SourceInfo(
            dataset_name=Path(source).name,
            camera=camera,
            source_format="rliac-folder",
            converter="rliac rliac-folder",
            poses="none",
            intrinsics="calibrated" if given else "assumed",
            description=detect(source) or "",
        )
    saved = read_dataset_file(record)
    if not given and saved.camera.size != size:
        msg = (
            f"{record}: its camera is {saved.camera.width}x{saved.camera.height} but the images "
            f"are {size[0]}x{size[1]}; give the intrinsics in a profile's [camera]"
        )
        raise ConversionError(msg)
    return SourceInfo(
        dataset_name=saved.name,
        camera=camera if given else saved.camera,
        source_format=saved.source_format,
        converter="rliac rliac-folder",
        poses="none",
        depth_metric=saved.depth_metric,
        segmentation_profile=saved.segmentation_profile or None,
        intrinsics="calibrated" if given else saved.intrinsics,
        description=detect(source) or "",
    )


def convert(source: Path, writer: DatasetWriter, options: ConvertOptions) -> ConversionSummary:
    """Convert a reference folder (see the module docstring).

    Args:
        source: the folder holding ``image_data/`` and the ``.dat`` files.
        writer: the open writer, made from :func:`probe`'s :class:`SourceInfo`.
        options: the user's options.
    """
    source = Path(source)
    images = _check(source)
    profile = load_profile(options.profile)
    side: dict[str, FolderFrame] = {}
    if (source / FRAMES_FILE).is_file():
        side = read_frames_file(source / FRAMES_FILE)
    input_regions = {}
    if (source / INPUT_REGION_MAP).is_file():
        input_regions = read_input_region_map(source / INPUT_REGION_MAP)
    nodes = None
    if (source / REGION_MAP).is_file():
        nodes = read_region_map(source / REGION_MAP)
    log = ConversionLog(source, NAME, options)
    masks = 0
    frame_region: dict[str, int] = {}
    odd_masks: list[str] = []
    last_stamp = -1
    for number, rgb_path in progress(
        list(images.items()), desc="rliac-folder", quiet=options.quiet
    ):
        stem = rgb_path.stem
        line = side.get(stem)
        name = line.name if line is not None else f"{IMAGE_DIR}/{stem}"
        stamp = line.stamp_ns if line is not None else profile.stamp_ns(number)
        if stamp < last_stamp:
            msg = f"{source / FRAMES_FILE}: stamps must not decrease, but {stem} is at {stamp} ns"
            raise ConversionError(msg)
        if not log.keep(stamp):
            continue
        loaded = load_frame_images(
            name,
            rgb_path,
            rgb_path.with_name(f"{stem}_depth.png"),
            log,
            size=writer.camera.size,
        )
        if loaded is None:
            continue
        rgb, depth = loaded
        seg = None
        seg_path = rgb_path.with_name(f"{stem}_GT.png")
        if seg_path.is_file():
            try:
                seg = read_png(seg_path, kind="mask")
            except DatasetError as err:
                log.skip(name, "unreadable image", str(err))
                continue
            if seg.shape != depth.shape:
                log.skip(name, "segmentation size mismatch", f"{seg_path.name} is {seg.shape}")
                continue
            if not set(np.unique(seg).tolist()) <= _SEGMENTATION_VALUES:
                odd_masks.append(name)
            masks += 1
        key = f"{IMAGE_DIR}/{rgb_path.name}"
        if key in input_regions:
            frame_region[name] = input_regions[key]
        writer.write_frame(
            Frame(name=name, stamp_ns=stamp, rgb=rgb, depth_mm=depth, segmentation=seg)
        )
        last_stamp = stamp
        log.wrote(name)
    notes = [f"{masks} _GT segmentation masks -> /segmentation/mask"]
    if odd_masks:
        notes.append(f"{len(odd_masks)} _GT masks hold values other than 0/75/125/255")
    if nodes is not None or frame_region:
        layout = layout_from_nodes((nodes or {}).values(), frame_region)
        record = {"json": json.dumps(layout, sort_keys=True), "source": NAME}
        if nodes is not None:
            record["region_map"] = (source / REGION_MAP).read_text(encoding="utf-8")
        writer.add_metadata(REGIONS_METADATA_NAME, record)
        notes.append(
            f"regions: {len(set(frame_region.values()))} used by frames, "
            f"{len(nodes or {})} graph nodes -> metadata {REGIONS_METADATA_NAME}"
        )
    source_split = [line.name for line in side.values() if line.eval]
    return log.finish(writer, notes=notes, source_split=source_split)


__all__ = ["NAME", "FolderProfile", "convert", "detect", "load_profile", "probe"]
