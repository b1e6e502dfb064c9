"""``annotations import`` and ``annotations export``: an annotation file and the tools' formats.

Import reads a tool's file (:mod:`.formats`), matches each image to a frame
of the dataset (by frame name, else by image file name), checks the sizes,
and adds the frames to ``ANN.json`` (created when missing) as ``done``.
Nothing already in the file is replaced without ``force``: the refusal says
which frames would change and how. Export writes the frames that hold a
mask, atomically (a temporary file or folder renamed at the end).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from rliac_data.annotations.file import (
    AnnotationFile,
    DatasetRef,
    FrameAnnotation,
    describe_change,
    editing,
)
from rliac_data.annotations.formats import FORMATS, Codec, Exported, Imported, detect, image_name
from rliac_data.errors import DatasetError
from rliac_data.files import atomic_path
from rliac_data.mcap.reader import open_dataset


@dataclass(frozen=True)
class ImportSummary:
    """What :func:`import_annotations` did.

    Attributes:
        into: the annotation file written.
        format: the format read.
        added: frames new to the file, or that were ``todo``.
        replaced: frames whose annotation changed (only with ``force``), with what changed.
        unchanged: frames already holding the same annotation.
    """

    into: Path
    format: str
    added: int
    replaced: dict[str, str] = field(default_factory=dict)
    unchanged: int = 0

    def line(self) -> str:
        """One line for the CLI."""
        replaced = ""
        if self.replaced:
            first = next(iter(self.replaced.items()))
            replaced = f", {len(self.replaced)} replaced (first {first[0]}: {first[1]})"
        return (
            f"{self.into}: imported {self.format}: {self.added} frames added{replaced}, "
            f"{self.unchanged} unchanged"
        )


def _matcher(names: Sequence[str]) -> Any:
    by_name = set(names)
    by_file: dict[str, list[str]] = {}
    for n in names:
        by_file.setdefault(n.rsplit("/", 1)[-1], []).append(n)

    def match(key: str) -> str | None:
        for candidate in (key, key.removesuffix(Path(key).suffix) if Path(key).suffix else key):
            if candidate in by_name:
                return candidate
        stem = Path(key).stem
        found = by_file.get(stem, [])
        return found[0] if len(found) == 1 else None

    return match


def _codec(source: Path, format: str) -> Codec:
    if format == "auto":
        return detect(source)
    codec = FORMATS.get(format)
    if not source.exists():
        msg = f"{source}: no such file or folder"
        raise DatasetError(msg)
    return codec


def import_annotations(
    source: str | os.PathLike[str],
    dataset: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    into: str | os.PathLike[str],
    *,
    format: str = "auto",
    force: bool = False,
    who: str = "import",
) -> ImportSummary:
    """Add the annotations of a tool's file to the annotation file ``into``.

    Args:
        source: the tool's file or folder.
        dataset: the dataset file(s) the annotations belong to.
        into: the annotation file (created when missing).
        format: a name of :data:`~rliac_data.annotations.formats.FORMATS`, or ``auto``.
        force: replace frames that already hold another annotation.
        who: the history entry's author.

    Raises:
        DatasetError: an unknown or malformed file, images of another dataset
            (the first that matches no frame, or whose size differs), or
            frames that would change without ``force`` (nothing is written).
    """
    source, into = Path(source), Path(into)
    codec = _codec(source, format)
    items: list[Imported] = codec.read(source)
    if not items:
        msg = f"{source}: no annotated image in this {codec.name} file"
        raise DatasetError(msg)
    paths = [dataset] if isinstance(dataset, str | os.PathLike) else list(dataset)
    with open_dataset(paths) as ds, editing(into):
        ann = AnnotationFile.load(into) if into.exists() else None
        if ann is None:
            ann = AnnotationFile(DatasetRef.of(ds), selection={"method": f"import {codec.name}"})
        else:
            ann.check_dataset(ds)
        match = _matcher(ds.names)
        size = (ds.camera.width, ds.camera.height)
        resolved: list[tuple[str, Imported]] = []
        for item in items:
            name = match(item.key)
            if name is None:
                msg = (
                    f"{source}: image {item.key!r} matches no frame of {paths[0]} "
                    "(by frame name or image file name); is it the file of another dataset?"
                )
                raise DatasetError(msg)
            if (item.width, item.height) != size:
                msg = (
                    f"{source}: image {item.key!r} is {item.width}x{item.height}, "
                    f"but {paths[0]} has {size[0]}x{size[1]} images"
                )
                raise DatasetError(msg)
            resolved.append((name, item))
        action = f"import {codec.name}"
        changes: dict[str, str] = {}
        updates: list[FrameAnnotation] = []
        unchanged = added = 0
        for name, item in resolved:
            old = ann.frames.get(name) or FrameAnnotation(name, ds.stamp_ns(name))
            if item.mask is None:
                new = replace(old, boxes=item.boxes if item.boxes is not None else old.boxes)
            else:
                # boxes or area the tool does not state (None) keep the file's
                new = old.with_mask(
                    item.mask,
                    status="done",
                    who=who,
                    action=action,
                    boxes=item.boxes,
                    area=item.area,
                )
            if old.status == "todo" and not old.has_mask:
                added += 1
                updates.append(new)
                continue
            change = describe_change(old, new)
            if change is None:
                unchanged += 1
                continue
            changes[name] = change
            updates.append(new)
        if changes and not force:
            listed = "; ".join(f"{n} ({c})" for n, c in list(changes.items())[:3])
            more = f" and {len(changes) - 3} more" if len(changes) > 3 else ""
            msg = (
                f"{into}: importing {source.name} would change {len(changes)} annotated "
                f"frames: {listed}{more}; nothing written (pass --force to replace them)"
            )
            raise DatasetError(msg)
        for frame in updates:
            ann.put(frame)
        if not ann.eval_split or added:
            ann.eval_split = tuple(n for n in ds.names if n in ann.frames)
        ann.save(into)
    return ImportSummary(into, codec.name, added, changes, unchanged)


def export_annotations(
    ann: AnnotationFile | str | os.PathLike[str],
    format: str,
    out: str | os.PathLike[str],
    *,
    force: bool = False,
) -> int:
    """Write the frames of ``ann`` that hold a mask in ``format`` to ``out``.

    Returns:
        Frames written.

    Raises:
        DatasetError: an unknown format, no frame with a mask, or ``out``
            exists without ``force``.
    """
    ann = ann if isinstance(ann, AnnotationFile) else AnnotationFile.load(ann)
    codec = FORMATS.get(format)
    out = Path(out)
    if out.exists() and not force:
        msg = f"{out}: exists; pass --force to replace it"
        raise DatasetError(msg)
    if not out.parent.is_dir():
        msg = f"{out}: the folder {out.parent} does not exist"
        raise DatasetError(msg)
    frames = []
    for f in ann.frames.values():
        mask = f.mask()
        if mask is not None:
            frames.append(Exported(f.name, image_name(f.name), mask, f.boxes, f.area))
    if not frames:
        msg = f"{ann.path or 'the annotation file'}: no frame holds a mask yet; nothing to export"
        raise DatasetError(msg)
    with atomic_path(out, clean=True) as tmp:  # a file or a folder, as the codec writes
        codec.write(frames, ann.dataset.name, tmp)
    return len(frames)


__all__ = ["ImportSummary", "export_annotations", "import_annotations"]
