"""The files of the reference folder layout, shared by its reader and its writer.

The reference C++ program reads ``image_data/imgNNN.png`` (RGB),
``imgNNN_depth.png`` (uint16 mm), ``imgNNN_GT.png`` (its pre-computed
segmentation, 0 / 75 / 125 / 255), ``input_region_map.dat`` and
``region_map.dat`` (:mod:`rliac_data.regions`). ``rliac_frames.txt`` is ours:
the program ignores it, and the converter reads back from it the frame
names, stamps and eval split that the reference files cannot hold.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from rliac_data.errors import DatasetError

IMAGE_DIR = "image_data"
INPUT_REGION_MAP = "input_region_map.dat"
REGION_MAP = "region_map.dat"
#: Side file: image, stamp (ns), frame name, eval flag.
FRAMES_FILE = "rliac_frames.txt"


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


__all__ = [
    "FRAMES_FILE",
    "IMAGE_DIR",
    "INPUT_REGION_MAP",
    "REGION_MAP",
    "FolderFrame",
    "image_stem",
    "read_frames_file",
    "write_frames_file",
]
