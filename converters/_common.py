"""Pieces every converter and native writer shares, each written once.

- :class:`ConversionLog`: frames written, subsampled away and skipped, and the
  conversion epilogue (:meth:`ConversionLog.finish`: "no frame could be
  converted", the eval split, the :class:`ConversionSummary`).
- :func:`load_frame_images`: the rgb + depth images of one frame of a folder
  format, or a logged reason why it is skipped; :func:`first_rgb_size`.
- :func:`scale_depth_mm`: stored depth counts to uint16 millimetres.
- :func:`check_output`, :func:`atomic_folder`: an output folder that replaces
  the target only on success.
- :func:`load_profile`: the one TOML profile loader of every format, and
  :class:`CameraProfile`, the ``[camera]`` section the folder formats share.
"""

from __future__ import annotations

import os
import tomllib
import typing
from collections import Counter
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from rliac_data import schema
from rliac_data.camera import Camera
from rliac_data.converters.options import ConversionSummary, ConvertOptions, Skipped
from rliac_data.errors import ConversionError, DatasetError, RliacError
from rliac_data.files import atomic_path, read_png
from rliac_data.mcap.writer import DatasetWriter

if typing.TYPE_CHECKING:
    from rliac_data.mcap.reader import Dataset

P = TypeVar("P")

# -- the log and epilogue of a conversion -----------------------------------------------


class ConversionLog:
    """What one conversion did so far; :meth:`finish` ends it.

    Args:
        source: the converted file or folder (named in messages and the summary).
        source_format: the ``--from`` name (``ensta``, ``washington``, ...).
        options: the user's options (``strict``, ``--every`` / ``--rate``, ``--eval-split``).
    """

    def __init__(self, source: Path, source_format: str, options: ConvertOptions) -> None:
        self.source = Path(source)
        self.source_format = source_format
        self.options = options
        self.written: list[str] = []
        self.skipped: list[Skipped] = []
        self.subsampled = 0
        self._subsampler = options.subsampler()

    def keep(self, stamp_ns: int) -> bool:
        """Whether the next candidate frame (stamp in ns) survives ``--every`` / ``--rate``."""
        if self._subsampler.keep(stamp_ns):
            return True
        self.subsampled += 1
        return False

    def skip(self, name: str, reason: str, detail: str = "") -> None:
        """Record frame ``name`` as not written for ``reason``.

        Raises:
            ConversionError: with ``--strict``, naming the source, frame and reason.
        """
        if self.options.strict:
            msg = f"{self.source}: frame {name}: {reason}" + (f" ({detail})" if detail else "")
            msg += "; without --strict such frames are skipped"
            raise ConversionError(msg)
        self.skipped.append(Skipped(name, reason, detail))

    def wrote(self, name: str) -> None:
        """Record frame ``name`` as written."""
        self.written.append(name)

    def finish(
        self,
        writer: DatasetWriter,
        *,
        notes: Sequence[str] = (),
        source_split: Sequence[str] = (),
    ) -> ConversionSummary:
        """End the conversion: set the eval split on the written frames and sum up.

        The split is ``--eval-split`` when given, else ``source_split`` (what
        the source itself holds); names that match no written frame are
        counted in a note.

        Args:
            writer: the open writer.
            notes: the converter's own notes for the summary.
            source_split: the eval split the source carries (frame names).

        Raises:
            ConversionError: no frame was written (the reasons are counted), or
                ``--eval-split`` names frames none of which was written.
        """
        if not self.written:
            counts = Counter(s.reason for s in self.skipped).most_common()
            reasons = "; ".join(f"{n} x {r}" for r, n in counts)
            msg = f"{self.source}: no frame could be converted" + (
                f" ({reasons})" if reasons else ""
            )
            raise ConversionError(msg)
        given = self.options.eval_split
        split = tuple(source_split) if given is None else given
        written = set(self.written)
        kept = [n for n in split if n in written]
        unknown = [n for n in split if n not in written]
        if unknown and not kept and given is not None:
            shown = ", ".join(unknown[:5]) + (", ..." if len(unknown) > 5 else "")
            msg = f"--eval-split names {len(unknown)} frames, none of them in the output: {shown}"
            raise ConversionError(msg)
        writer.set_eval_split(kept)
        out = list(notes)
        if kept:
            out.append(f"eval split: {len(kept)} frames")
        if unknown:
            out.append(f"eval split: {len(unknown)} names match no written frame")
        return ConversionSummary(
            source=self.source,
            source_format=self.source_format,
            frames_written=len(self.written),
            skipped=tuple(self.skipped),
            subsampled=self.subsampled,
            notes=tuple(out),
        )


# -- frames of the folder formats -------------------------------------------------------


def load_frame_images(
    name: str,
    rgb_path: Path | None,
    depth_path: Path | None,
    log: ConversionLog,
    *,
    size: tuple[int, int] | None,
    depth_bits: tuple[int, ...] = (16,),
    mm_per_count: float = 1.0,
) -> tuple[np.ndarray, np.ndarray] | None:
    """(rgb HxWx3 uint8, depth HxW uint16) of one frame, or None after logging why not.

    Args:
        name: frame name, for messages.
        rgb_path, depth_path: the image files (None = missing).
        log: where skipped frames go.
        size: (width, height) (px) every frame must have, None = any.
        depth_bits: accepted depth PNG bit depths.
        mm_per_count: millimetres per stored depth count (:func:`scale_depth_mm`).
    """
    if rgb_path is None:
        log.skip(name, "missing rgb", f"{depth_path} has no RGB image")
        return None
    if depth_path is None or not depth_path.is_file():
        log.skip(name, "missing depth", f"no depth image for {rgb_path}")
        return None
    try:
        rgb = read_png(rgb_path, kind="rgb")
        depth = read_png(depth_path, kind="depth")
    except DatasetError as err:
        log.skip(name, "unreadable image", str(err))
        return None
    bits = 16 if depth.dtype == np.uint16 else 8
    if bits not in depth_bits:
        log.skip(name, "unexpected depth format", f"{depth_path}: {bits}-bit depth")
        return None
    if rgb.shape[:2] != depth.shape:
        detail = (
            f"rgb {rgb.shape[1]}x{rgb.shape[0]} ({rgb_path.name}) but depth "
            f"{depth.shape[1]}x{depth.shape[0]} ({depth_path.name})"
        )
        log.skip(name, "rgb/depth size mismatch", detail)
        return None
    if size is not None and (rgb.shape[1], rgb.shape[0]) != size:
        detail = f"{rgb.shape[1]}x{rgb.shape[0]}, expected {size[0]}x{size[1]} like the first frame"
        log.skip(name, "frame size differs", detail)
        return None
    return rgb, scale_depth_mm(depth.astype(np.uint16, copy=False), mm_per_count)


def first_rgb_size(paths: Sequence[Path]) -> tuple[int, int] | None:
    """(width, height) (px) of the first of ``paths`` that reads as an image, None if none does."""
    for path in paths:
        try:
            rgb = read_png(path, kind="rgb")
        except RliacError:
            continue
        return rgb.shape[1], rgb.shape[0]
    return None


def scale_depth_mm(depth: np.ndarray, mm_per_count: float) -> np.ndarray:
    """uint16 depth (mm) of stored depth counts worth ``mm_per_count`` mm each (0 stays 0).

    Values are rounded to the nearest millimetre and clipped to 0..65535.
    """
    if mm_per_count == 1.0 and depth.dtype == np.uint16:
        return depth
    mm = np.rint(depth.astype(np.float64) * mm_per_count)
    return np.clip(mm, 0, 65535).astype(np.uint16)


# -- exports ----------------------------------------------------------------------------

#: What each topic of the unified schema holds, in the words of an export's summary.
_HOLDS = {
    schema.RGB.name: "rgb",
    schema.DEPTH.name: "depth",
    schema.CAMERA_INFO.name: "intrinsics",
    schema.POSE.name: "poses",
    schema.MAP.name: "occupancy grids",
    schema.AREA.name: "areas",
    schema.GT_SALIENCY.name: "ground-truth masks",
    schema.GT_BOXES.name: "ground-truth boxes",
    schema.SEG_MASK.name: "segmentation masks",
    schema.SEG_BOXES.name: "segmentation boxes",
}


def left_out(dataset: Dataset, keeps: frozenset[str]) -> tuple[str, ...]:
    """What ``dataset`` holds on topics outside ``keeps`` (a format's topics), in words.

    Display mirrors (``.../annotations``), /tf and /tf_static follow the boxes
    and poses they mirror; saliency and proposal topics are summed up.
    """
    counts = dataset.message_counts()
    order = list(_HOLDS)
    out: list[str] = []
    present = [t for t, n in counts.items() if n and t not in keeps]
    for topic in sorted(present, key=lambda t: (order.index(t) if t in order else len(order), t)):
        if topic in _HOLDS:
            what = _HOLDS[topic]
        elif topic.startswith(schema.SALIENCY_PREFIX):
            what = "saliency maps"
        elif topic.endswith("/annotations") or topic in (
            schema.TF.name,
            schema.TF_STATIC.name,
        ):
            continue
        else:
            what = topic
        if what not in out:
            out.append(what)
    return tuple(out)


# -- output folders ---------------------------------------------------------------------


def check_output(out: Path, *, force: bool) -> None:
    """Refuse an output folder that exists with content unless ``force``.

    A missing parent folder is created (as every output of the toolkit does,
    ``predict -o`` included).

    Raises:
        DatasetError: ``out`` is a file, or a non-empty folder without ``force``,
            or its parent cannot be created.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        msg = f"{out}: exists and is not a folder"
        raise DatasetError(msg)
    if out.is_dir() and any(out.iterdir()) and not force:
        msg = f"{out}: exists and is not empty; pass force=True (--force) to replace it"
        raise DatasetError(msg)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        msg = f"{out}: cannot create the folder {out.parent} ({err.strerror or err})"
        raise DatasetError(msg) from err


@contextmanager
def atomic_folder(out: Path, *, force: bool = False) -> Iterator[Path]:
    """Yield a new temporary folder beside ``out`` that replaces ``out`` on success.

    :func:`check_output` first; then :func:`rliac_data.files.atomic_path`: on
    an exception (Ctrl-C included) the temporary folder is removed and ``out``
    keeps its old content or does not exist.
    """
    out = Path(out)
    check_output(out, force=force)
    with atomic_path(out, clean=True) as tmp:
        tmp.mkdir()
        yield tmp


# -- profiles ---------------------------------------------------------------------------

#: How a profile's TOML maps onto its dataclass: section -> key -> attribute.
ProfileKeys = Mapping[str, Mapping[str, str]]


@dataclass(frozen=True)
class CameraProfile:
    """The ``[camera]`` section of a format's profile (keys :data:`CAMERA_KEYS`).

    Attributes:
        width, height: image size (px) the intrinsics are given at.
        fx, fy, cx, cy: intrinsics (px).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @property
    def camera(self) -> Camera:
        """The profile's camera at its own image size."""
        return Camera(
            width=self.width, height=self.height, fx=self.fx, fy=self.fy, cx=self.cx, cy=self.cy
        )

    def camera_for(self, width: int, height: int) -> Camera:
        """The profile's camera for images of ``width`` x ``height`` pixels.

        Scaled for another size of the same aspect ratio; for another aspect
        ratio the horizontal field of view and square pixels are kept
        (:meth:`rliac_data.camera.Camera.for_image`).
        """
        return self.camera.for_image(width, height)


#: Keys of the ``[camera]`` section, by attribute of :class:`CameraProfile`.
CAMERA_KEYS: Mapping[str, str] = {k: k for k in ("width", "height", "fx", "fy", "cx", "cy")}

_KINDS: dict[Any, str] = {
    str: "a string",
    int: "an integer",
    float: "a number",
    bool: "true or false",
    tuple[str, ...]: "a string or a list of strings",
    tuple[float, ...]: "a list of numbers",
}


def load_profile(
    cls: type[P], keys: ProfileKeys, default: Traversable, path: Path | None = None
) -> P:
    """A format's profile: the TOML file ``path`` over the format's default profile.

    The default profile (the ``profile.toml`` beside the format's reader) sets
    every attribute; a user's profile sets any of them, the others keep the
    default's values. Unknown sections and keys are errors, so every key a
    file holds is honoured. A value must have its attribute's type: ``str``,
    ``int``, ``float`` (an integer is accepted), ``bool``, ``tuple[str,
    ...]`` (one string or a list of strings) or ``tuple[float, ...]`` (a
    list of numbers).

    Args:
        cls: the profile dataclass, built with one keyword argument per attribute.
        keys: section -> key -> attribute of ``cls``.
        default: the format's default profile file.
        path: the user's profile; None = the default alone.

    Raises:
        ConversionError: a file is unreadable or not TOML, holds an unknown
            section or key, or a value of the wrong type (names the file).
    """
    hints = typing.get_type_hints(cls)
    values = _profile_values(default.read_text(encoding="utf-8"), str(default), keys, hints)
    missing = sorted({a for table in keys.values() for a in table.values()} - set(values))
    if missing:  # a packaging error, not the user's
        msg = f"Profile {default}: the default profile lacks {', '.join(missing)}"
        raise ConversionError(msg)
    if path is not None:
        try:
            text = Path(path).read_text(encoding="utf-8")
        except OSError as err:
            msg = f"Cannot read the profile {path}: {err.strerror or err}"
            value = str(path)
            if "/" not in value and os.sep not in value and not value.endswith(".toml"):
                msg += (
                    " (a name is a built-in profile of ROS bags, `rliac-data profiles`; "
                    "this format takes a TOML file: ./name.toml)"
                )
            raise ConversionError(msg) from err
        values.update(_profile_values(text, str(path), keys, hints))
    return cls(**values)


def profile_sets(path: Path | None, section: str) -> bool:
    """Whether the user's profile ``path`` holds a ``[section]`` (None: no profile, False).

    The folder formats call intrinsics ``assumed`` unless the user's profile
    gives a ``[camera]``. Read errors surface in :func:`load_profile`.
    """
    if path is None:
        return False
    try:
        return section in tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError):
        return False


def _profile_values(
    text: str, where: str, keys: ProfileKeys, hints: Mapping[str, Any]
) -> dict[str, Any]:
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        msg = f"Cannot read the profile {where}: {err}"
        raise ConversionError(msg) from err
    values: dict[str, Any] = {}
    for section, table in doc.items():
        known = keys.get(section)
        if known is None or not isinstance(table, dict):
            msg = f"Profile {where}: unknown section [{section}]; expected one of {', '.join(keys)}"
            raise ConversionError(msg)
        for key, value in table.items():
            if key not in known:
                msg = (
                    f"Profile {where}: unknown key {key!r} in [{section}]; "
                    f"expected {', '.join(known)}"
                )
                raise ConversionError(msg)
            attr = known[key]
            values[attr] = _typed(value, hints[attr], f"[{section}] {key}", where)
    return values


def _typed(value: Any, kind: Any, what: str, where: str) -> Any:
    if kind is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if kind is int and isinstance(value, int) and not isinstance(value, bool):
        return value
    if kind in (str, bool) and isinstance(value, kind):
        return value
    if kind == tuple[str, ...]:
        if isinstance(value, str):
            return (value,)
        if isinstance(value, list) and all(isinstance(v, str) for v in value):
            return tuple(value)
    numbers = isinstance(value, list) and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in value
    )
    if kind == tuple[float, ...] and numbers:
        return tuple(float(v) for v in value)
    msg = f"Profile {where}: expected {what} to be {_KINDS[kind]}, but got {value!r}"
    raise ConversionError(msg)


__all__ = [
    "CAMERA_KEYS",
    "CameraProfile",
    "ConversionLog",
    "ProfileKeys",
    "atomic_folder",
    "check_output",
    "first_rgb_size",
    "left_out",
    "load_frame_images",
    "load_profile",
    "profile_sets",
    "scale_depth_mm",
]
