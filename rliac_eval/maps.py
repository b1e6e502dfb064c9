"""Saliency maps of a method, from wherever they come: one home for every job that reads them.

A map source is a folder of ``<frame name>.png`` (8- or 16-bit, any size with
the frame's aspect ratio), a ``/saliency/<name>`` layer topic, or a
registered method run on the fly. ``rliac-eval saliency`` scores the maps
against pixelwise ground truth; ``rliac-eval boxes`` re-ranks box proposals
with them; both parse, check and read them here.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data import schema
from rliac_data.errors import EvaluationError
from rliac_data.frame import Frame
from rliac_eval.methods import METHODS, SaliencyMethod
from rliac_eval.metrics.counts import to_codes
from rliac_eval.shards import SHOW_MISSING, split_names

#: Relative tolerance on the aspect ratio of a map against its frame.
ASPECT_TOLERANCE = 0.02


@dataclass(frozen=True)
class MapSource:
    """Where the maps of one method come from.

    Attributes:
        name: method name in the results.
        kind: ``folder`` (PNG files), ``layer`` (``/saliency/<name>`` topic)
            or ``builtin`` (a registered method run on each frame).
        path: the folder for ``folder``; the layer file (added to the
            dataset) or None (already in the dataset) for ``layer``.
        params: method parameters for ``builtin``.
    """

    name: str
    kind: str
    path: Path | None = None
    params: Mapping[str, Any] = field(default_factory=dict)

    def describe(self) -> dict[str, Any]:
        """JSON-ready description for provenance."""
        return {
            "kind": self.kind,
            "path": None if self.path is None else str(self.path),
            "params": dict(self.params),
        }


def parse_method_spec(spec: str) -> MapSource:
    """``NAME=PATH`` (folder of PNGs or layer ``.mcap``) or ``NAME`` (a layer already open).

    Raises:
        EvaluationError: empty name or a path that does not exist.
    """
    name, sep, path = spec.partition("=")
    name = name.strip()
    if not name:
        msg = f"Expected --method NAME=PATH or NAME, but got {spec!r}"
        raise EvaluationError(msg)
    if not sep:
        return MapSource(name, "layer")
    p = Path(path)
    if p.is_dir():
        return MapSource(name, "folder", p)
    if p.suffix == ".mcap" and p.is_file():
        return MapSource(name, "layer", p)
    msg = f"--method {spec}: {p} is neither a folder of PNG maps nor an .mcap layer file"
    raise EvaluationError(msg)


def builtin_sources(names: Iterable[str]) -> list[MapSource]:
    """Sources of registered methods, checking each name exists."""
    out = []
    for name in names:
        METHODS.get(name)
        out.append(MapSource(name, "builtin"))
    return out


def layer_files(dataset_paths: Sequence[Any], sources: Sequence[MapSource]) -> list[str]:
    """The dataset's files plus the layer files of ``layer`` sources, each once."""
    paths = [str(p) for p in dataset_paths]
    paths += [str(s.path) for s in sources if s.kind == "layer" and s.path is not None]
    return list(dict.fromkeys(paths))


def check_unique(sources: Sequence[MapSource]) -> None:
    """Refuse two sources of the same name."""
    seen: set[str] = set()
    for source in sources:
        if source.name in seen:
            msg = f"method name {source.name!r} given twice"
            raise EvaluationError(msg)
        seen.add(source.name)


def builtin_methods(dataset: Any, sources: Sequence[MapSource]) -> dict[str, SaliencyMethod]:
    """Instances of the ``builtin`` sources' methods for ``dataset`` (an open Dataset)."""
    return {
        s.name: METHODS.get(s.name).for_dataset(dataset, **s.params)
        for s in sources
        if s.kind == "builtin"
    }


def check_layer_topics(sources: Sequence[MapSource], topics: Iterable[str], files: str) -> None:
    """Every ``layer`` source has its ``/saliency/<name>`` topic among ``topics``."""
    present = set(topics)
    for source in sources:
        if source.kind == "layer":
            topic = schema.SALIENCY_PREFIX + source.name
            if topic not in present:
                msg = f"method {source.name}: no topic {topic} in {files}"
                raise EvaluationError(msg)


def missing_message(name: str, count: int, total: int, first: Sequence[str]) -> str:
    """The error of a method lacking maps for ``count`` of ``total`` frames."""
    shown = ", ".join(first)
    return (
        f"method {name}: no map for {count} of {total} eval frames (first: {shown}); "
        "pass --allow-missing to score the others"
    )


def check_folders(sources: Sequence[MapSource], names: Sequence[str]) -> None:
    """Fail early when a folder lacks maps of some frames."""
    for source in sources:
        if source.kind != "folder" or source.path is None:
            continue
        missing = [n for n in names if not map_path(source.path, n).is_file()]
        if missing:
            raise EvaluationError(
                missing_message(source.name, len(missing), len(names), missing[:SHOW_MISSING])
            )


def fields_of(sources: Sequence[MapSource], methods: Mapping[str, SaliencyMethod]) -> set[str]:
    """Frame fields the sources read (``saliency`` for layers, the methods' own fields)."""
    wanted: set[str] = set()
    for source in sources:
        if source.kind == "layer":
            wanted.add("saliency")
        elif source.kind == "builtin":
            wanted.update(methods[source.name].fields)
    return wanted


@dataclass(frozen=True, eq=False)
class JobInputs:
    """What a job that reads maps learns from its open dataset (see :func:`open_inputs`).

    Attributes:
        dataset: the open Dataset (valid inside the ``with`` only).
        paths: the files read: the dataset's and the ``layer`` sources' layers.
        names: frames of the split, in stamp order.
        methods: instances of the ``builtin`` sources' methods.
        topics: every topic of those files.
    """

    dataset: Any
    paths: tuple[str, ...]
    names: tuple[str, ...]
    methods: dict[str, SaliencyMethod]
    topics: frozenset[str]

    @property
    def files(self) -> str:
        """The files, comma-separated (for messages)."""
        return ", ".join(self.paths)


@contextmanager
def open_inputs(
    dataset_paths: Sequence[Any],
    sources: Sequence[MapSource],
    *,
    split: str,
    allow_missing: bool,
) -> Iterator[JobInputs]:
    """Open the dataset with the sources' layers and check the sources against it.

    Refuses two sources of one name, a ``layer`` source without its topic and
    (unless ``allow_missing``) a folder lacking maps of some frames of ``split``.
    """
    from rliac_data.mcap.reader import open_dataset

    check_unique(sources)
    paths = tuple(layer_files(dataset_paths, sources))
    with open_dataset(list(paths)) as ds:
        names = split_names(ds, split)
        topics = frozenset(ds.topic_types())
        check_layer_topics(sources, topics, ", ".join(paths))
        if not allow_missing:
            check_folders(sources, names)
        yield JobInputs(ds, paths, names, builtin_methods(ds, sources), topics)


# -- reading maps ----------------------------------------------------------------------


def map_path(folder: Path, frame_name: str) -> Path:
    """``folder/<frame name>.png``; names with ``/`` map to subfolders.

    Raises:
        EvaluationError: a name that would leave the folder (absolute, ``..``).
    """
    parts = frame_name.split("/")
    if frame_name.startswith("/") or any(part in ("", ".", "..") for part in parts):
        msg = f"frame name {frame_name!r} cannot be a file name under {folder}"
        raise EvaluationError(msg)
    return folder.joinpath(*parts[:-1], parts[-1] + ".png")


def read_map_png(path: Path) -> np.ndarray:
    """An 8- or 16-bit PNG map as HxW uint8 / uint16 (colour converted to grey)."""
    import cv2

    smap = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if smap is None:
        msg = f"{path}: not a readable image"
        raise EvaluationError(msg)
    if smap.ndim == 3:
        code = cv2.COLOR_BGRA2GRAY if smap.shape[2] == 4 else cv2.COLOR_BGR2GRAY
        smap = cv2.cvtColor(smap, code)
    if smap.dtype not in (np.uint8, np.uint16):
        msg = f"{path}: expected an 8- or 16-bit map, but got {smap.dtype}"
        raise EvaluationError(msg)
    return np.asarray(smap)


def load_map(
    source: MapSource, frame: Frame, methods: Mapping[str, SaliencyMethod]
) -> np.ndarray | None:
    """The map of ``source`` for ``frame`` at its own size, or None when it has none.

    Args:
        source: where the maps come from.
        frame: the frame, decoded with the fields of :func:`fields_of`.
        methods: instances of the ``builtin`` sources (:func:`builtin_methods`).
    """
    if source.kind == "folder":
        assert source.path is not None
        path = map_path(source.path, frame.name)
        return read_map_png(path) if path.is_file() else None
    if source.kind == "layer":
        return frame.saliency.get(source.name)
    return methods[source.name].predict(frame)


def fit_to(smap: np.ndarray, shape: tuple[int, int], *, where: str) -> np.ndarray:
    """``smap`` resized (INTER_LINEAR, dtype kept) to ``shape`` = (H, W) of the frame.

    Raises:
        EvaluationError: NaN values or another aspect ratio (naming ``where`` and both sizes).
    """
    import cv2

    smap = np.asarray(smap)
    if smap.ndim == 3 and smap.shape[2] == 1:
        smap = smap[:, :, 0]
    if smap.ndim != 2 or smap.size == 0:
        msg = f"{where}: expected an HxW map, but got shape {smap.shape}"
        raise EvaluationError(msg)
    if np.issubdtype(smap.dtype, np.floating) and np.isnan(smap).any():
        msg = f"{where}: the map has NaN values"
        raise EvaluationError(msg)
    h, w = smap.shape
    gh, gw = shape
    if (h, w) == (gh, gw):
        return smap
    if abs((w / h) / (gw / gh) - 1.0) > ASPECT_TOLERANCE:
        msg = f"{where}: map of {w}x{h} has another aspect ratio than the ground truth of {gw}x{gh}"
        raise EvaluationError(msg)
    if smap.dtype == np.float64 or smap.dtype not in (np.uint8, np.uint16, np.float32):
        smap = smap.astype(np.float32)
    return np.asarray(cv2.resize(smap, (gw, gh), interpolation=cv2.INTER_LINEAR))


def to_png_array(smap: np.ndarray, bits: int = 8) -> np.ndarray:
    """A map as uint8 (``bits=8``) or uint16 (16) for a PNG file; floats in [0, 1] scaled."""
    smap = np.asarray(smap)
    top = 255 if bits == 8 else 65535
    dtype = np.uint8 if bits == 8 else np.uint16
    codes, n_bins = to_codes(smap)
    if n_bins - 1 == top:
        return codes.astype(dtype)
    return np.rint(codes.astype(np.float64) * (top / (n_bins - 1))).astype(dtype)


__all__ = [
    "ASPECT_TOLERANCE",
    "JobInputs",
    "MapSource",
    "builtin_methods",
    "builtin_sources",
    "check_folders",
    "check_layer_topics",
    "check_unique",
    "fields_of",
    "fit_to",
    "layer_files",
    "load_map",
    "map_path",
    "missing_message",
    "open_inputs",
    "parse_method_spec",
    "read_map_png",
    "to_png_array",
]
