"""The working file of annotations, ``ANN.json`` (``"format": "rliac-annotations"``).

One file per dataset and annotation campaign. It names the dataset it
belongs to, says how its frames were selected, holds the eval split (the
selected frames, held out from training), and per frame the name, the
stamp (ns), a status (``todo`` -> ``bootstrapped`` -> ``done`` ->
``reviewed``), the salient mask and the ignore mask as COCO RLE
(:mod:`.rle`), the boxes (px, with label and instance; absent = not
annotated), an optional area label and the history of who did what::

    {"format": "rliac-annotations", "version": 1,
     "dataset": {"name": "office", "width": 640, "height": 480,
                 "content_hash": "", "segmentation_hash": ""},
     "selection": {"method": "random", "seed": 0, ...},
     "eval_split": ["office/office_17", ...],
     "frames": [{"name": "office/office_17", "stamp_ns": 1700000000000000000,
                 "status": "done", "salient": {"size": [480, 640], "counts": "..."},
                 "ignore": {...}, "boxes": [{"x_min": 10, ...}], "area": "lab",
                 "history": [{"who": "ana", "when": "2026-12-15T08:00:00Z",
                              "seconds": 41.5, "action": "edit"}]}]}

A mask is rebuilt with the dataset's ground-truth values: 255 salient, 128
ignore (wins over salient), 0 everywhere else. An empty ``content_hash``
means the file is not yet bound to one version of the dataset (the
generator writes such files beside the recordings it makes); otherwise
:meth:`AnnotationFile.check_dataset` refuses another version.
:meth:`AnnotationFile.save` is atomic (temporary file, then rename), so a
killed annotator loses at most the frame being edited.
"""

from __future__ import annotations

import fcntl
import json
import os
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from rliac_data import schema
from rliac_data.annotations import rle
from rliac_data.errors import DatasetError
from rliac_data.files import atomic_write_text
from rliac_data.frame import Box

FORMAT = "rliac-annotations"
VERSION = 1
#: Frame statuses, in the order a frame goes through them.
STATUSES = ("todo", "bootstrapped", "done", "reviewed")
#: Statuses whose masks a person has checked.
CHECKED = ("done", "reviewed")


def now_iso() -> str:
    """The current UTC time as ISO 8601 with a ``Z`` (second precision)."""
    return datetime.now(UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")


@dataclass(frozen=True)
class HistoryEntry:
    """One step in the life of a frame's annotation.

    Attributes:
        who: annotator (or program, e.g. ``generator``, ``bootstrap``).
        when: ISO 8601 UTC time.
        seconds: time spent (s).
        action: what was done (``bootstrap seg+grabcut``, ``edit``, ``import coco``, ...).
    """

    who: str
    when: str
    seconds: float = 0.0
    action: str = "edit"

    def to_json(self) -> dict[str, Any]:
        """JSON object of the entry."""
        return {"who": self.who, "when": self.when, "seconds": self.seconds, "action": self.action}


@dataclass(frozen=True)
class FrameAnnotation:
    """The annotation of one frame.

    Attributes:
        name: frame name in the dataset.
        stamp_ns: its stamp (ns).
        status: one of :data:`STATUSES`.
        salient: COCO RLE of the salient pixels, None while ``todo``.
        ignore: COCO RLE of the pixels to ignore, or None (none ignored).
        boxes: object boxes (px), None = not annotated, ``()`` = no object.
        area: area label (corridor, office, ...) or None.
        history: who did what, oldest first.
    """

    name: str
    stamp_ns: int = 0
    status: str = "todo"
    salient: Mapping[str, Any] | None = None
    ignore: Mapping[str, Any] | None = None
    boxes: tuple[Box, ...] | None = None
    area: str | None = None
    history: tuple[HistoryEntry, ...] = ()

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            msg = f"frame {self.name}: expected a status in {STATUSES}, but got {self.status!r}"
            raise DatasetError(msg)

    @property
    def has_mask(self) -> bool:
        """Whether the frame holds a salient mask."""
        return self.salient is not None

    @property
    def size(self) -> tuple[int, int] | None:
        """(width, height) of the masks (px), None without a mask."""
        if self.salient is None:
            return None
        h, w = (int(v) for v in self.salient["size"])
        return w, h

    def mask(self) -> np.ndarray | None:
        """HxW uint8 ground truth: 255 salient, 128 ignore, 0 not salient; None while ``todo``."""
        if self.salient is None:
            return None
        out = np.where(rle.decode(self.salient), schema.GT_SALIENT, schema.GT_NOT_SALIENT)
        out = out.astype(np.uint8)
        if self.ignore is not None:
            ignore = rle.decode(self.ignore)
            if ignore.shape != out.shape:
                msg = f"frame {self.name}: ignore mask {ignore.shape} but salient mask {out.shape}"
                raise DatasetError(msg)
            out[ignore] = schema.GT_IGNORE
        return out

    def with_mask(
        self,
        mask: np.ndarray,
        *,
        status: str,
        who: str,
        seconds: float = 0.0,
        action: str = "edit",
        boxes: Iterable[Box] | None = None,
        area: str | None = None,
    ) -> FrameAnnotation:
        """A copy holding ``mask`` (HxW uint8 of 255 / 0 / 128) and one more history entry.

        Args:
            mask: the ground truth; any other value than 255, 0, 128 is an error.
            status: the new status.
            who, seconds, action: the history entry.
            boxes: new boxes (None keeps the current ones).
            area: new area label (None keeps the current one).
        """
        salient, ignore = split_mask(mask, where=f"frame {self.name}")
        entry = HistoryEntry(who, now_iso(), float(seconds), action)
        return replace(
            self,
            status=status,
            salient=salient,
            ignore=ignore,
            boxes=self.boxes if boxes is None else tuple(boxes),
            area=self.area if area is None else area,
            history=(*self.history, entry),
        )

    def to_json(self) -> dict[str, Any]:
        """JSON object of the frame."""
        return {
            "name": self.name,
            "stamp_ns": int(self.stamp_ns),
            "status": self.status,
            "salient": None if self.salient is None else dict(self.salient),
            "ignore": None if self.ignore is None else dict(self.ignore),
            "boxes": None if self.boxes is None else [b.to_json() for b in self.boxes],
            "area": self.area,
            "history": [h.to_json() for h in self.history],
        }

    @classmethod
    def from_json(cls, obj: Mapping[str, Any]) -> FrameAnnotation:
        """The frame of :meth:`to_json`."""
        boxes = obj.get("boxes")
        return cls(
            name=str(obj["name"]),
            stamp_ns=int(obj.get("stamp_ns", 0)),
            status=str(obj.get("status", "todo")),
            salient=_rle_or_none(obj.get("salient")),
            ignore=_rle_or_none(obj.get("ignore")),
            boxes=None if boxes is None else tuple(Box.from_json(b) for b in boxes),
            area=obj.get("area"),
            history=tuple(
                HistoryEntry(
                    str(h["who"]),
                    str(h["when"]),
                    float(h.get("seconds", 0.0)),
                    str(h.get("action", "edit")),
                )
                for h in obj.get("history", ())
            ),
        )


def _rle_or_none(value: Any) -> Mapping[str, Any] | None:
    if value is None:
        return None
    if not isinstance(value, Mapping) or "size" not in value or "counts" not in value:
        msg = f"Expected a COCO RLE object with size and counts, but got {str(value)[:60]}"
        raise DatasetError(msg)
    return MappingProxyType(dict(value))


def split_mask(
    mask: np.ndarray, *, where: str = "mask"
) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """(salient RLE, ignore RLE or None) of a 255 / 0 / 128 mask.

    Raises:
        DatasetError: the mask is not HxW uint8-valued 255 / 0 / 128.
    """
    mask = np.asarray(mask)
    if mask.ndim != 2:
        msg = f"{where}: expected an HxW mask, but got shape {mask.shape}"
        raise DatasetError(msg)
    allowed = (schema.GT_SALIENT, schema.GT_NOT_SALIENT, schema.GT_IGNORE)
    bad = ~np.isin(mask, allowed)
    if bad.any():
        values = sorted({int(v) for v in np.unique(mask[bad])[:5]})
        msg = f"{where}: expected mask values 255 (salient), 0 and 128 (ignore), but found {values}"
        raise DatasetError(msg)
    ignore = mask == schema.GT_IGNORE
    return rle.encode(mask == schema.GT_SALIENT), (rle.encode(ignore) if ignore.any() else None)


def describe_change(old: FrameAnnotation, new: FrameAnnotation) -> str | None:
    """What replacing ``old`` by ``new`` would change, in words; None when nothing would."""
    parts: list[str] = []
    before, after = old.mask(), new.mask()
    if before is None and after is not None:
        parts.append("a mask where there was none")
    elif before is not None and after is None:
        parts.append("its mask removed")
    elif before is not None and after is not None and not np.array_equal(before, after):
        parts.append(f"{int(np.count_nonzero(before != after))} mask pixels")
    if old.boxes != new.boxes:
        count = "none" if old.boxes is None else len(old.boxes)
        parts.append(f"boxes {count} -> {'none' if new.boxes is None else len(new.boxes)}")
    if new.area is not None and old.area != new.area:
        parts.append(f"area {old.area!r} -> {new.area!r}")
    return ", ".join(parts) or None


@contextmanager
def editing(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Hold the edit lock of the annotation file ``path`` while the block runs.

    The lock is ``.<name>.lock`` beside the file, held with ``flock`` (the
    kernel drops it when the holder dies, so a killed annotator leaves no
    stale lock). One browser annotator, or one import, edits a file at a time.

    Raises:
        DatasetError: another process holds the lock.
    """
    target = Path(path)
    lock = target.with_name(f".{target.name}.lock")
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as err:
        msg = f"{target}: cannot create the lock file {lock} ({err.strerror or err})"
        raise DatasetError(msg) from err
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
        os.close(fd)
        msg = (
            f"{target}: already open in another annotator or import (pid {holder}); "
            "close it first (one editor per file)"
        )
        raise DatasetError(msg) from None
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield target
    finally:
        os.close(fd)  # releases the flock


@dataclass(frozen=True)
class DatasetRef:
    """The dataset an annotation file belongs to.

    Attributes:
        name: dataset name (the ``rliac`` metadata's ``dataset_name``).
        width, height: image size (px).
        content_hash: content hash of the dataset version, "" = not bound to a version.
        segmentation_hash: content hash of the segmentation layer used to bootstrap, or "".
    """

    name: str
    width: int
    height: int
    content_hash: str = ""
    segmentation_hash: str = ""

    @classmethod
    def of(cls, dataset: Any) -> DatasetRef:
        """The reference of an open :class:`~rliac_data.mcap.reader.Dataset`.

        It binds the file to the dataset's content hash and records the
        content hash of its segmentation layer when one was opened with it.
        """
        segmentation = [
            f.content_hash
            for f in dataset.file_records
            if f.is_layer and f.layer_name == "segmentation"
        ]
        return cls(
            name=dataset.info.dataset_name,
            width=int(dataset.camera.width),
            height=int(dataset.camera.height),
            content_hash=dataset.info.content_hash,
            segmentation_hash="+".join(segmentation),
        )

    def to_json(self) -> dict[str, Any]:
        """JSON object of the reference."""
        return {
            "name": self.name,
            "width": self.width,
            "height": self.height,
            "content_hash": self.content_hash,
            "segmentation_hash": self.segmentation_hash,
        }


@dataclass
class AnnotationFile:
    """An ``ANN.json``: the dataset it belongs to, its frames, their annotations.

    Attributes:
        dataset: the dataset reference.
        frames: frame name -> annotation, in selection order.
        eval_split: frames held out for evaluation (default: every frame of the file).
        selection: how the frames were selected (method, seed, counts, ...).
        path: where it was loaded from or last saved, None for a new file.
    """

    dataset: DatasetRef
    frames: dict[str, FrameAnnotation] = field(default_factory=dict)
    eval_split: tuple[str, ...] = ()
    selection: Mapping[str, Any] = field(default_factory=dict)
    path: Path | None = None

    # -- frames ---------------------------------------------------------------------

    def __len__(self) -> int:
        return len(self.frames)

    def __contains__(self, name: object) -> bool:
        return name in self.frames

    def __getitem__(self, name: str) -> FrameAnnotation:
        try:
            return self.frames[name]
        except KeyError:
            msg = f"{self.path or 'the annotation file'}: no frame named {name!r}"
            raise DatasetError(msg) from None

    def put(self, frame: FrameAnnotation) -> None:
        """Add or replace the annotation of ``frame.name`` (its masks must fit the dataset)."""
        size = frame.size
        expected = (self.dataset.width, self.dataset.height)
        if size is not None and size != expected:
            msg = (
                f"frame {frame.name}: mask of {size[0]}x{size[1]}, but the dataset "
                f"{self.dataset.name} has {expected[0]}x{expected[1]} images"
            )
            raise DatasetError(msg)
        self.frames[frame.name] = frame

    def counts(self) -> dict[str, int]:
        """Frames per status (every status listed)."""
        out = dict.fromkeys(STATUSES, 0)
        for f in self.frames.values():
            out[f.status] += 1
        return out

    def held_out(self) -> tuple[str, ...]:
        """The eval split: its explicit list, else every frame of the file."""
        return self.eval_split or tuple(self.frames)

    @classmethod
    def new(
        cls,
        dataset: Any,
        names: Iterable[str],
        *,
        selection: Mapping[str, Any] | None = None,
    ) -> AnnotationFile:
        """A file of ``todo`` frames ``names`` of the open ``dataset``, all held out.

        Args:
            dataset: the :class:`~rliac_data.mcap.reader.Dataset` (with its
                segmentation layer, if one is used to bootstrap).
            names: the selected frames (they become the eval split).
            selection: how they were selected (see :mod:`.select`).
        """
        names = tuple(names)
        out = cls(DatasetRef.of(dataset), eval_split=names, selection=dict(selection or {}))
        for name in names:
            out.put(FrameAnnotation(name, dataset.stamp_ns(name)))
        return out

    # -- the dataset ----------------------------------------------------------------

    def check_dataset(self, dataset: Any) -> None:
        """Refuse a dataset this file does not belong to.

        Checks the image size, the content hash (when the file is bound to
        one) and that every frame of the file exists in ``dataset`` (a reader
        :class:`~rliac_data.mcap.reader.Dataset`), naming the first mismatch.

        Raises:
            DatasetError: another dataset, or another version of it.
        """
        where = self.path or "the annotation file"
        size = (dataset.camera.width, dataset.camera.height)
        if size != (self.dataset.width, self.dataset.height):
            msg = (
                f"{where}: annotations of {self.dataset.width}x{self.dataset.height} images, "
                f"but {dataset.info.files[0]} has {size[0]}x{size[1]}"
            )
            raise DatasetError(msg)
        bound = self.dataset.content_hash
        if bound and bound not in dataset.info.content_hash.split("+"):
            msg = (
                f"{where}: made for another version of {self.dataset.name} (content hash "
                f"{bound[:12]}..., {dataset.info.files[0]} has {dataset.info.content_hash[:12]}...)"
            )
            raise DatasetError(msg)
        missing = [n for n in self.frames if n not in dataset]
        if missing:
            msg = (
                f"{where}: {len(missing)} of its {len(self.frames)} frames are not in "
                f"{dataset.info.files[0]} (first: {missing[0]}); is it the file of another dataset?"
            )
            raise DatasetError(msg)

    # -- JSON -----------------------------------------------------------------------

    def to_json(self) -> dict[str, Any]:
        """The JSON document."""
        return {
            "format": FORMAT,
            "version": VERSION,
            "dataset": self.dataset.to_json(),
            "selection": dict(self.selection),
            "eval_split": list(self.eval_split),
            "frames": [f.to_json() for f in self.frames.values()],
        }

    def save(self, path: str | os.PathLike[str] | None = None) -> Path:
        """Write the file atomically (to ``path``, default where it came from); returns the path."""
        target = Path(path) if path is not None else self.path
        if target is None:
            msg = "Expected a path to save the annotation file to"
            raise DatasetError(msg)
        if not target.parent.is_dir():
            msg = f"{target}: the folder {target.parent} does not exist"
            raise DatasetError(msg)
        # fsync: the file holds hand work that a power cut must not lose.
        atomic_write_text(target, json.dumps(self.to_json(), separators=(",", ":")), fsync=True)
        self.path = target
        return target

    @classmethod
    def from_json(cls, doc: Any, *, where: str = "annotation file") -> AnnotationFile:
        """The file of JSON document ``doc``.

        Raises:
            DatasetError: not an rliac annotation file, another version, or malformed.
        """
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            found = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
            msg = f"{where}: not an rliac annotation file (format {found!r}, expected {FORMAT!r})"
            raise DatasetError(msg)
        if doc.get("version") != VERSION:
            msg = f"{where}: annotation file version {doc.get('version')!r}, expected {VERSION}"
            raise DatasetError(msg)
        try:
            ref = doc["dataset"]
            dataset = DatasetRef(
                name=str(ref["name"]),
                width=int(ref["width"]),
                height=int(ref["height"]),
                content_hash=str(ref.get("content_hash", "")),
                segmentation_hash=str(ref.get("segmentation_hash", "")),
            )
            out = cls(
                dataset,
                eval_split=tuple(str(n) for n in doc.get("eval_split", ())),
                selection=dict(doc.get("selection", {})),
            )
            for entry in doc.get("frames", ()):
                out.put(FrameAnnotation.from_json(entry))
        except (KeyError, TypeError, ValueError) as err:
            msg = f"{where}: malformed annotation file ({type(err).__name__}: {err})"
            raise DatasetError(msg) from err
        except DatasetError as err:
            msg = f"{where}: {err}"
            raise DatasetError(msg) from err
        return out

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> AnnotationFile:
        """Read ``path``.

        Raises:
            DatasetError: missing, truncated or foreign JSON, or malformed content.
        """
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as err:
            msg = f"{path}: cannot read the annotation file ({err.strerror or err})"
            raise DatasetError(msg) from err
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as err:
            msg = f"{path}: not valid JSON ({err.msg} at line {err.lineno}); truncated?"
            raise DatasetError(msg) from err
        out = cls.from_json(doc, where=str(path))
        out.path = path
        return out


__all__ = [
    "CHECKED",
    "FORMAT",
    "STATUSES",
    "VERSION",
    "AnnotationFile",
    "DatasetRef",
    "FrameAnnotation",
    "HistoryEntry",
    "describe_change",
    "editing",
    "now_iso",
    "split_mask",
]
