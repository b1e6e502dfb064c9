"""``manifest.json``: the record of what a native-format writer wrote (the tests' oracle).

A folder output holds ``manifest.json``; a file output has
``<file name>.manifest.json`` beside it (see :func:`manifest_path`).

Every native writer (``rliac_data.converters.<format>.write``, and
:mod:`rliac_data.synth.mcap`) puts a manifest beside its output, so that tests
compare what a converter reads with what was written: it is the oracle of
the converter tests, and no converter ever reads it (a real recording has
none). :func:`write_manifest` returns the same record's summary, a
:class:`NativeOutput`. The manifest holds JSON only: images are identified by :func:`array_digest` (a
SHA-256 over dtype, shape and bytes), so "bit-identical" is a string compare;
poses are 4x4 lists (m, camera optical frame in map); boxes are pixel boxes.

Layout (``version`` 1)::

    {"version": 1, "format": "ensta-rosbag", "output": "office.bag",
     "building": {"name", "style", "profile", "frame_count", "camera", "base_to_camera",
                  "areas", "eval_split", "regions", "grid"},
     "frames": [{"name", "source_name", "sequence", "index", "stamp_ns",
                 "pose_map_camera", "area", "boxes", "rgb_sha256",
                 "depth_sha256", "gt_sha256", ...format extras}],
     "eval_split": [frame names as the converter will name them],
     "files": {...format extras}, ...}
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from rliac_data.camera import Camera
from rliac_data.errors import DatasetError
from rliac_data.files import atomic_write_text
from rliac_data.frame import Frame
from rliac_data.grid import OccupancyGrid

MANIFEST_NAME = "manifest.json"
MANIFEST_VERSION = 1


@dataclass(frozen=True)
class NativeOutput:
    """What a native writer wrote (``rliac_data.converters.write_native``).

    Attributes:
        path: the output: the file or folder a converter reads (for the
            ``ensta-rosbag`` folder layout, the bag inside the folder).
        frame_names: generator frame name -> the name the converter will give
            that frame (``desk_1/desk_1_0`` -> ``scene_01/scene_01_0``).
        eval_split: the building's eval split under the converted names.
    """

    path: Path
    frame_names: Mapping[str, str] = field(default_factory=dict)
    eval_split: tuple[str, ...] = ()


class BuildingLike(Protocol):
    """The parts of a generated building (``rliac_data.synth.generate``) a manifest reads."""

    name: str
    camera: Camera
    grid: OccupancyGrid
    base_to_camera: np.ndarray
    frame_count: int

    @property
    def areas(self) -> Any: ...

    @property
    def eval_split(self) -> Any: ...

    @property
    def regions(self) -> Any: ...

    @property
    def profile(self) -> Any: ...


def manifest_path(out: Path) -> Path:
    """Where the manifest of output ``out`` lives.

    A folder output holds it (``out/manifest.json``); a file output (``.bag``,
    ``.mcap``) has it beside, named after it (``office.bag.manifest.json``), so
    that several file outputs can share a folder.
    """
    out = Path(out)
    if out.is_dir():
        return out / MANIFEST_NAME
    return out.with_name(f"{out.name}.{MANIFEST_NAME}")


def array_digest(array: np.ndarray) -> str:
    """SHA-256 hex digest of an array's dtype, shape and C-order bytes."""
    a = np.ascontiguousarray(array)
    h = hashlib.sha256()
    h.update(f"{a.dtype.str}{a.shape}".encode())
    h.update(a.tobytes())
    return h.hexdigest()


def grid_to_json(grid: OccupancyGrid) -> dict[str, Any]:
    """Geometry and digest of an :class:`OccupancyGrid` (m, map frame)."""
    return {
        "width": grid.width,
        "height": grid.height,
        "resolution_m": grid.resolution_m,
        "origin_x_m": grid.origin_x_m,
        "origin_y_m": grid.origin_y_m,
        "frame_id": grid.frame_id,
        "data_sha256": array_digest(grid.data),
    }


def frame_record(frame: Frame, *, name: str | None = None, **extra: Any) -> dict[str, Any]:
    """The manifest entry of one frame.

    Args:
        frame: the frame as the generator made it.
        name: the name a converter will give it (default ``frame.name``).
        **extra: format-specific fields (file names, per-topic stamps, ...).
    """
    pose = frame.pose_map_camera
    record: dict[str, Any] = {
        "name": frame.name if name is None else name,
        "source_name": frame.name,
        "stamp_ns": int(frame.stamp_ns),
        "pose_map_camera": None if pose is None else np.asarray(pose, dtype=float).tolist(),
        "area": frame.area,
        "boxes": [b.to_json() for b in frame.gt_boxes or ()],
        "width": frame.width,
        "height": frame.height,
        "rgb_sha256": array_digest(frame.need("rgb")),
        "depth_sha256": array_digest(frame.need("depth_mm")),
        "gt_sha256": None if frame.gt_saliency is None else array_digest(frame.gt_saliency),
    }
    record.update(extra)
    return record


def _jsonable(value: Any) -> Any:
    if hasattr(value, "to_json"):
        encoded = value.to_json()
        return json.loads(encoded) if isinstance(encoded, str) else _jsonable(encoded)
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.integer, np.floating)):
        return value.item()
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    return str(value)


def building_record(building: BuildingLike) -> dict[str, Any]:
    """Building-wide ground truth: camera, mounting, areas, eval split, regions, grid."""
    return {
        "name": building.name,
        "style": str(getattr(building, "style", "plain")),
        "profile": _jsonable(building.profile),
        "frame_count": int(building.frame_count),
        "camera": building.camera.to_dict(),
        "base_to_camera": np.asarray(building.base_to_camera, dtype=float).tolist(),
        "areas": _jsonable(building.areas),
        "eval_split": _jsonable(building.eval_split),
        "regions": None if building.regions is None else _jsonable(building.regions),
        "grid": grid_to_json(building.grid),
    }


def write_manifest(
    out: Path,
    building: BuildingLike,
    *,
    format_name: str,
    frames: Iterable[Mapping[str, Any]],
    force: bool = False,
    **extra: Any,
) -> NativeOutput:
    """Write the manifest of output ``out`` (see :func:`manifest_path`).

    Args:
        out: the native-format output (file or folder), already written.
        building: the generated building.
        format_name: ``--format`` name (``ensta-rosbag``, ``washington-v1``, ...).
        frames: one :func:`frame_record` per frame, in output order.
        force: overwrite an existing manifest.
        **extra: format-specific top-level fields (must be JSON-serialisable).

    The manifest's ``eval_split`` is the building's, under the names a
    converter gives the frames (``name`` by ``source_name`` of ``frames``),
    without the frames the output does not hold.

    Returns:
        The summary of the record: ``out``, the converted name of each
        generator frame and that eval split.
    """
    path = manifest_path(out)
    if path.exists() and not force:
        msg = f"{path} exists already; pass force=True (--force) to overwrite it"
        raise DatasetError(msg)
    records = [dict(f) for f in frames]
    names = {str(r["source_name"]): str(r["name"]) for r in records}
    split = [names[n] for n in building.eval_split or () if n in names]
    doc: dict[str, Any] = {
        "version": MANIFEST_VERSION,
        "format": format_name,
        "output": Path(out).name,
        "building": building_record(building),
        "frames": records,
        "eval_split": split,
    }
    doc.update({k: _jsonable(v) for k, v in extra.items()})
    atomic_write_text(path, json.dumps(doc, indent=1, sort_keys=False) + "\n")
    return NativeOutput(Path(out), names, tuple(split))


def read_manifest(path: Path) -> dict[str, Any]:
    """Load a manifest (a ``manifest.json`` or the output it sits beside)."""
    path = Path(path)
    if not path.name.endswith(MANIFEST_NAME):
        path = manifest_path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as err:
        msg = f"Cannot read the manifest {path}: {err}"
        raise DatasetError(msg) from err
    if not isinstance(doc, dict) or doc.get("version") != MANIFEST_VERSION:
        msg = f"Expected a version {MANIFEST_VERSION} manifest in {path}"
        raise DatasetError(msg)
    return doc


__all__ = [
    "MANIFEST_NAME",
    "MANIFEST_VERSION",
    "BuildingLike",
    "NativeOutput",
    "array_digest",
    "building_record",
    "frame_record",
    "grid_to_json",
    "manifest_path",
    "read_manifest",
    "write_manifest",
]
