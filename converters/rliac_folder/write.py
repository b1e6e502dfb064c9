"""Folder datasets: PNG input/output shared by the folder formats, and ``rliac-data export``.

The folder formats (Washington v1/v2, Ciptadi, the reference ``rliac-folder``)
are written by the synthetic generator and by :func:`export`, and read by the
converters; the helpers here do the parts they share: writing a folder
atomically (a crash leaves the target as it was), lossless PNG writing and
reading with errors that name the file.

:func:`export` writes a unified MCAP dataset back out:

- ``png``: ``OUT/<frame name>.png`` (RGB), sub-folders wherever the frame
  name holds ``/``, for external saliency methods (DSS, SalGAN, CAM);
- ``rliac-folder``: the reference C++ program's input
  (``image_data/imgNNN.png``, ``imgNNN_depth.png``, ``imgNNN_GT.png``,
  ``input_region_map.dat``, ``region_map.dat``) plus ``rliac_frames.txt``,
  which the reference program ignores and the converter reads back, so that an
  export -> convert round trip keeps frame names, stamps and the eval split.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.errors import DatasetError
from rliac_data.regions import (
    RegionNode,
    nodes_from_layout,
    region_ids,
    write_input_region_map,
    write_region_map,
)

#: ``--format`` names of :func:`export`.
EXPORT_FORMATS = ("png", "rliac-folder")

#: Side file of an rliac-folder export: image, stamp (ns), frame name, eval flag.
FRAMES_FILE = "rliac_frames.txt"
IMAGE_DIR = "image_data"

# Reference segmentation encoding (rliac_data.schema) and ground-truth values.
_SALIENT, _NOT_SALIENT, _UNDETERMINED = 255, 0, 125
_GT_IGNORE = 128


# -- folders and PNGs -----------------------------------------------------------------


def check_output(out: Path, *, force: bool) -> None:
    """Refuse an output folder that exists with content unless ``force``.

    Raises:
        DatasetError: ``out`` is a file, or a non-empty folder without ``force``,
            or its parent folder does not exist.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        msg = f"{out}: exists and is not a folder"
        raise DatasetError(msg)
    if out.is_dir() and any(out.iterdir()) and not force:
        msg = f"{out}: exists and is not empty; pass force=True (--force) to replace it"
        raise DatasetError(msg)
    if not out.parent.is_dir():
        msg = f"{out}: the folder {out.parent} does not exist"
        raise DatasetError(msg)


@contextmanager
def atomic_folder(out: Path, *, force: bool = False) -> Iterator[Path]:
    """Yield a temporary folder beside ``out`` that replaces ``out`` on success.

    On an exception (Ctrl-C included) the temporary folder is removed and
    ``out`` keeps its old content or does not exist.
    """
    out = Path(out)
    check_output(out, force=force)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".part", dir=out.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if out.exists():
        old = out.with_name(f".{out.name}.{os.getpid()}.old")
        out.rename(old)
    tmp.rename(out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def write_png(path: Path, image: np.ndarray) -> None:
    """Write a lossless PNG: HxWx3 uint8 RGB, or HxW uint8 / uint16 (e.g. depth in mm)."""
    import cv2

    if image.ndim == 3:
        if image.shape[2] != 3 or image.dtype != np.uint8:
            msg = f"{path}: expected an HxWx3 uint8 RGB image, but got {image.dtype} {image.shape}"
            raise DatasetError(msg)
        data = np.ascontiguousarray(image[:, :, ::-1])  # cv2 writes BGR
    elif image.ndim == 2 and image.dtype in (np.uint8, np.uint16):
        data = np.ascontiguousarray(image)
    else:
        msg = f"{path}: expected an HxW uint8/uint16 image, but got {image.dtype} {image.shape}"
        raise DatasetError(msg)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), data, [cv2.IMWRITE_PNG_COMPRESSION, 1]):
        msg = f"{path}: cannot write the PNG"
        raise DatasetError(msg)


def read_png(path: Path, *, kind: str) -> np.ndarray:
    """Read an image file as it is stored.

    Args:
        path: the image file.
        kind: ``rgb`` (-> HxWx3 uint8 RGB), ``depth`` (-> HxW uint8 or uint16, as
            stored) or ``mask`` (-> HxW uint8; a colour mask is reduced to its
            first channel).

    Raises:
        DatasetError: the file is missing, unreadable, truncated or of another kind.
    """
    import cv2

    path = Path(path)
    if not path.is_file():
        msg = f"{path}: no such file"
        raise DatasetError(msg)
    flags = cv2.IMREAD_COLOR if kind == "rgb" else cv2.IMREAD_UNCHANGED
    image = cv2.imread(str(path), flags)
    if image is None:
        msg = f"{path}: cannot decode the image (unreadable or truncated)"
        raise DatasetError(msg)
    if kind == "rgb":
        return np.ascontiguousarray(image[:, :, ::-1])
    if image.ndim == 3:
        if kind == "depth":
            msg = f"{path}: expected a one-channel depth image, but got {image.shape[2]} channels"
            raise DatasetError(msg)
        image = image[:, :, 0]
    if kind == "mask" and image.dtype != np.uint8:
        msg = f"{path}: expected an 8-bit mask, but got {image.dtype}"
        raise DatasetError(msg)
    if kind == "depth" and image.dtype not in (np.uint8, np.uint16):
        msg = f"{path}: expected 8- or 16-bit depth, but got {image.dtype}"
        raise DatasetError(msg)
    return np.ascontiguousarray(image)


def safe_relative(name: str) -> str:
    """``name`` as a relative path inside an output folder (no ``..``, not absolute).

    Raises:
        DatasetError: the name would leave the folder.
    """
    parts = name.split("/")
    if not name or name.startswith("/") or any(p in ("", ".", "..") for p in parts):
        msg = f"frame {name!r}: its name cannot be used as a path inside the output folder"
        raise DatasetError(msg)
    return name


# -- rliac-folder -----------------------------------------------------------------------


def segmentation_from_gt(gt: np.ndarray) -> np.ndarray:
    """Reference segmentation encoding of a ground-truth mask.

    255 (salient) stays 255, 128 (ignore) becomes 125 (undetermined), anything
    else 0 (not salient).
    """
    out = np.full(gt.shape, _NOT_SALIENT, dtype=np.uint8)
    out[gt == _SALIENT] = _SALIENT
    out[gt == _GT_IGNORE] = _UNDETERMINED
    return out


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


def chain_region_map(count: int, *, cost: float = 1.0) -> list[RegionNode]:
    """A navigation graph for ``count`` regions in a row (left/right neighbours)."""
    nodes = []
    for i in range(count):
        left = i - 1 if i > 0 else i
        right = i + 1 if i + 1 < count else i
        costs = (0.0, 0.0, cost if left != i else 0.0, cost if right != i else 0.0, 0.0)
        nodes.append(RegionNode(i, (i, i, left, right, i), costs, 0))
    return nodes


def write_rliac_folder(
    tmp: Path,
    frames: Iterable[Any],
    *,
    layout: Mapping[str, Any] | None = None,
    region_map_text: str | None = None,
    eval_split: Iterable[str] = (),
    segmentation: str = "auto",
) -> list[FolderFrame]:
    """Write frames into the (empty) folder ``tmp`` in the reference layout.

    Args:
        tmp: target folder (use :func:`atomic_folder`).
        frames: :class:`rliac_data.frame.Frame` objects, in stamp order.
        layout: region layout (``frame_region``, ``edges``, ``centroids_m``, ...
            as in the ``rliac.regions`` metadata); its region ids are renumbered
            0..N-1 in sorted order. None = one region per sequence (the part of
            the frame name before ``/``) in order of appearance, in a row.
        region_map_text: ``region_map.dat`` text to write as is (its indices
            must be the renumbered ones); None = derived from ``layout``.
        eval_split: names of the frames held out for evaluation.
        segmentation: ``auto`` writes ``imgNNN_GT.png`` from the frame's
            segmentation, else from its ground truth (:func:`segmentation_from_gt`),
            else none; ``segmentation`` / ``gt`` use only that source; ``none``
            writes no ``_GT`` files.

    Returns:
        The lines of ``rliac_frames.txt`` (also written).
    """
    held_out = set(eval_split)
    image_dir = tmp / IMAGE_DIR
    image_dir.mkdir(parents=True, exist_ok=True)
    lines: list[FolderFrame] = []
    image_regions: dict[str, int] = {}
    sequences: dict[str, int] = {}
    index = {r: k for k, r in enumerate(region_ids(layout))} if layout is not None else {}
    frame_region = {} if layout is None else dict(layout.get("frame_region", {}))
    for number, frame in enumerate(frames):
        stem = image_stem(number)
        write_png(image_dir / f"{stem}.png", frame.rgb)
        write_png(image_dir / f"{stem}_depth.png", frame.depth_mm)
        seg = _segmentation_of(frame, segmentation)
        if seg is not None:
            write_png(image_dir / f"{stem}_GT.png", seg)
        if layout is not None:
            if frame.name not in frame_region:
                msg = f"frame {frame.name}: the region layout gives it no region"
                raise DatasetError(msg)
            region = index[int(frame_region[frame.name])]
        else:
            region = sequences.setdefault(frame.name.split("/", 1)[0], len(sequences))
        image_regions[f"{IMAGE_DIR}/{stem}.png"] = region
        lines.append(FolderFrame(stem, int(frame.stamp_ns), frame.name, frame.name in held_out))
    if region_map_text is not None:
        (tmp / "region_map.dat").write_text(region_map_text, encoding="ascii")
    else:
        nodes = (
            nodes_from_layout(layout)
            if layout is not None
            else chain_region_map(max(len(sequences), 1))
        )
        write_region_map(tmp / "region_map.dat", nodes)
    write_input_region_map(tmp / "input_region_map.dat", image_regions)
    write_frames_file(tmp / FRAMES_FILE, lines)
    return lines


def _segmentation_of(frame: Any, source: str) -> np.ndarray | None:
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


# -- export -----------------------------------------------------------------------------


@dataclass(frozen=True)
class ExportSummary:
    """What :func:`export` wrote.

    Attributes:
        out: the output folder.
        format: ``png`` or ``rliac-folder``.
        frames: frames written.
        segmentation_masks: ``_GT`` masks written (rliac-folder).
        regions: regions of ``input_region_map.dat`` (rliac-folder).
    """

    out: Path
    format: str
    frames: int
    segmentation_masks: int = 0
    regions: int = 0


def export(
    dataset: Path | Sequence[Path],
    out: Path,
    *,
    format: str = "png",
    force: bool = False,
    quiet: bool = False,
) -> ExportSummary:
    """Write the frames of a unified MCAP dataset (or base + layers) into a folder.

    Args:
        dataset: the ``.mcap`` file, or several opened as one (base + layers).
        out: output folder; replaced atomically.
        format: ``png`` (``<frame name>.png`` RGB frames) or ``rliac-folder``.
        force: replace an existing non-empty folder.
        quiet: no progress bar.
    """
    from rliac_data.mcap.reader import open_dataset
    from rliac_data.progress import progress
    from rliac_data.schema import REGIONS_METADATA_NAME

    if format not in EXPORT_FORMATS:
        msg = f"Unknown export format {format!r}; expected one of: {', '.join(EXPORT_FORMATS)}"
        raise DatasetError(msg)
    check_output(Path(out), force=force)
    ds = open_dataset(dataset)
    fields = ("rgb",) if format == "png" else ("rgb", "depth_mm", "gt_saliency", "segmentation")
    frames = progress(ds.iter_frames(fields), total=len(ds), desc=f"export {format}", quiet=quiet)
    with atomic_folder(Path(out), force=force) as tmp:
        if format == "png":
            count = 0
            for frame in frames:
                write_png(tmp / f"{safe_relative(frame.name)}.png", frame.need("rgb"))
                count += 1
            return ExportSummary(Path(out), format, count)
        record = ds.metadata(REGIONS_METADATA_NAME)
        layout, text = layout_from_metadata(record) if record else (None, None)
        lines = write_rliac_folder(
            tmp, frames, layout=layout, region_map_text=text, eval_split=ds.eval_split
        )
        masks = sum(1 for _ in (tmp / IMAGE_DIR).glob("*_GT.png"))
        regions = len(read_input_region_map_values(tmp))
    return ExportSummary(Path(out), format, len(lines), masks, regions)


def read_input_region_map_values(folder: Path) -> set[int]:
    """Region indices used in ``folder/input_region_map.dat``."""
    from rliac_data.regions import read_input_region_map

    return set(read_input_region_map(folder / "input_region_map.dat").values())


__all__ = [
    "EXPORT_FORMATS",
    "FRAMES_FILE",
    "IMAGE_DIR",
    "ExportSummary",
    "FolderFrame",
    "atomic_folder",
    "chain_region_map",
    "check_output",
    "export",
    "image_stem",
    "layout_from_metadata",
    "read_frames_file",
    "read_png",
    "safe_relative",
    "segmentation_from_gt",
    "write_frames_file",
    "write_png",
    "write_rliac_folder",
]
