"""The files of the reference folder layout, shared by its reader and its writer.

The reference C++ program reads ``image_data/imgNNN.png`` (RGB),
``imgNNN_depth.png`` (uint16 mm), ``imgNNN_GT.png`` (its pre-computed
segmentation, 0 / 75 / 125 / 255), ``input_region_map.dat`` and
``region_map.dat`` (:mod:`rliac_data.regions`). ``rliac_frames.txt`` and
``rliac_dataset.json`` are ours: the program ignores them, and the converter
reads back from them the frame names, stamps and eval split, and the dataset's
name, intrinsics and depth kind, that the reference files cannot hold.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rliac_data.camera import Camera
from rliac_data.errors import DatasetError

IMAGE_DIR = "image_data"
INPUT_REGION_MAP = "input_region_map.dat"
REGION_MAP = "region_map.dat"
#: Side file: image, stamp (ns), frame name, eval flag.
FRAMES_FILE = "rliac_frames.txt"
#: Side file: dataset name, source format, camera, intrinsics kind, depth kind.
DATASET_FILE = "rliac_dataset.json"


def image_stem(index: int) -> str:
    """Stem of frame ``index`` in ``image_data/``: ``img000``, ``img001``, ..., ``img1000``."""
    return f"img{index:03d}"


@dataclass(frozen=True)
class FolderFrame:
    """One line of ``rliac_frames.txt``.

    Attributes:
        stem: image stem in ``image_data/`` (``img000``).
        stamp_ns: header stamp (ns).
        name: frame name in the unified dataset.
        eval: whether the frame is in the eval split.
    """

    stem: str
    stamp_ns: int
    name: str
    eval: bool = False


def write_frames_file(path: Path, frames: Iterable[FolderFrame]) -> None:
    """Write ``rliac_frames.txt``: a header comment, then tab-separated lines."""
    lines = ["# image\tstamp_ns\tframe name\teval (1 = held out)\n"]
    lines += [f"{f.stem}\t{f.stamp_ns}\t{f.name}\t{int(f.eval)}\n" for f in frames]
    Path(path).write_text("".join(lines), encoding="utf-8")


def read_frames_file(path: Path) -> dict[str, FolderFrame]:
    """``rliac_frames.txt`` as stem -> :class:`FolderFrame`.

    Raises:
        DatasetError: a line is malformed (names the file and line).
    """
    frames: dict[str, FolderFrame] = {}
    for number, line in enumerate(Path(path).read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip() or line.startswith("#"):
            continue
        parts = line.split("\t")
        if len(parts) != 4 or not parts[1].lstrip("-").isdigit() or parts[3] not in ("0", "1"):
            msg = (
                f"{path}, line {number}: expected 'imgNNN<TAB>stamp_ns<TAB>name<TAB>0|1', "
                f"but got {line!r}"
            )
            raise DatasetError(msg)
        frames[parts[0]] = FolderFrame(parts[0], int(parts[1]), parts[2], parts[3] == "1")
    return frames


@dataclass(frozen=True)
class FolderDataset:
    """``rliac_dataset.json``: what a dataset was, beyond its frames.

    Attributes:
        name: dataset name.
        source_format: the ``source_format`` it was converted from.
        camera: intrinsics (px).
        intrinsics: ``calibrated`` or ``assumed``.
        depth_metric: False when the depth PNGs hold normalised values, not mm.
        segmentation_profile: segmentation profile hint ("" = none).
    """

    name: str
    source_format: str
    camera: Camera
    intrinsics: str = "calibrated"
    depth_metric: bool = True
    segmentation_profile: str = ""

    def to_json(self) -> dict[str, Any]:
        """JSON-ready dict (:func:`read_dataset_file` inverts it)."""
        return {
            "version": 1,
            "name": self.name,
            "source_format": self.source_format,
            "camera": self.camera.to_dict(),
            "intrinsics": self.intrinsics,
            "depth_metric": self.depth_metric,
            "segmentation_profile": self.segmentation_profile,
        }


def write_dataset_file(path: Path, dataset: FolderDataset) -> None:
    """Write ``rliac_dataset.json``."""
    Path(path).write_text(json.dumps(dataset.to_json(), indent=2) + "\n", encoding="utf-8")


def read_dataset_file(path: Path) -> FolderDataset:
    """``rliac_dataset.json`` as a :class:`FolderDataset`.

    Raises:
        DatasetError: not JSON, or a key is missing or of the wrong type (names the file).
    """
    try:
        obj = json.loads(Path(path).read_text(encoding="utf-8"))
        camera = Camera.from_dict(obj["camera"])
        out = FolderDataset(
            name=str(obj["name"]),
            source_format=str(obj["source_format"]),
            camera=camera,
            intrinsics=str(obj.get("intrinsics", "calibrated")),
            depth_metric=bool(obj["depth_metric"]),
            segmentation_profile=str(obj.get("segmentation_profile", "")),
        )
    except (OSError, ValueError, KeyError, TypeError) as err:
        msg = f"{path}: expected the dataset record written by rliac-data export ({err})"
        raise DatasetError(msg) from err
    if out.intrinsics not in ("calibrated", "assumed"):
        msg = f"{path}: expected intrinsics calibrated or assumed, but got {out.intrinsics!r}"
        raise DatasetError(msg)
    return out


__all__ = [
    "DATASET_FILE",
    "FRAMES_FILE",
    "IMAGE_DIR",
    "INPUT_REGION_MAP",
    "REGION_MAP",
    "FolderDataset",
    "FolderFrame",
    "image_stem",
    "read_dataset_file",
    "read_frames_file",
    "write_dataset_file",
    "write_frames_file",
]
