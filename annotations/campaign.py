"""An annotation campaign: start or resume ``ANN.json`` for a dataset, and report on it.

``rliac-data annotate`` is :func:`prepare` (select the frames, or resume the
file), :func:`~rliac_data.annotations.bootstrap.bootstrap_file` (the frames
still ``todo``) and the :class:`~rliac_data.annotations.server.AnnotationServer`.
A script that wants the file without the browser (``make demo``) calls the
first two, and compares with the truth a dataset already holds::

    from rliac_data import open_dataset
    from rliac_data.annotations.agree import agree
    from rliac_data.annotations.bootstrap import bootstrap_file
    from rliac_data.annotations.campaign import prepare
    from rliac_data.annotations.truth import dataset_truth

    with open_dataset("office.mcap") as ds:
        ann, note = prepare(ds, "ANN.json", count=100, seed=0)
        bootstrap_file(ann, ds, "seg+grabcut")
        truth = dataset_truth(ds, names=ann.frames)
    print(agree(ann, truth).iou)
"""

from __future__ import annotations

import os
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rliac_data.annotations.file import CHECKED, AnnotationFile
from rliac_data.annotations.select import select_frames
from rliac_data.errors import DatasetError


def prepare(
    dataset: Any,
    out: str | os.PathLike[str],
    *,
    count: int = 100,
    seed: int = 0,
    stratify: str = "auto",
    min_gap_s: float = 0.0,
) -> tuple[AnnotationFile, str]:
    """The annotation file ``out`` of ``dataset``: resumed when it exists, else selected and saved.

    Args:
        dataset: the open :class:`~rliac_data.mcap.reader.Dataset`.
        out: the annotation file.
        count, seed, stratify, min_gap_s: the selection of a new file
            (:func:`~rliac_data.annotations.select.select_frames`); an
            existing file keeps its own.

    Returns:
        The file and one line saying what was done.

    Raises:
        DatasetError: an existing file of another dataset, or a bad selection.
    """
    out = Path(out)
    if out.exists():
        ann = AnnotationFile.load(out)
        ann.check_dataset(dataset)
        counts = ann.counts()
        done = sum(counts[s] for s in CHECKED)
        return ann, f"resuming {out}: {done} of {len(ann)} frames done (its selection is kept)"
    if not out.parent.is_dir():
        msg = f"{out}: the folder {out.parent} does not exist"
        raise DatasetError(msg)
    selection = select_frames(dataset, count, seed=seed, stratify=stratify, min_gap_s=min_gap_s)
    ann = AnnotationFile.new(dataset, selection.names, selection=selection.record)
    ann.save(out)
    return ann, f"{out}: {selection.line()}"


@dataclass(frozen=True)
class Status:
    """Where a campaign stands.

    Attributes:
        path: the file.
        dataset: its dataset's name.
        counts: frames per status.
        by_area: frames per area label ("" = none).
        annotators: history authors (programs included) -> entries.
        seconds: time people spent (s), bootstrap and imports left out.
        with_boxes: frames with a box list.
    """

    path: str
    dataset: str
    counts: dict[str, int]
    by_area: dict[str, int]
    annotators: dict[str, int]
    seconds: float
    with_boxes: int

    def lines(self) -> list[str]:
        """Lines for the CLI."""
        total = sum(self.counts.values())
        done = sum(self.counts[s] for s in CHECKED)
        statuses = ", ".join(f"{n} {s}" for s, n in self.counts.items())
        areas = ", ".join(f"{a or '(none)'} {n}" for a, n in sorted(self.by_area.items()))
        people = ", ".join(f"{w} ({n})" for w, n in sorted(self.annotators.items())) or "none"
        per_frame = self.seconds / done if done else 0.0
        return [
            f"{self.path}: {done} of {total} frames done ({statuses}) of {self.dataset}",
            f"areas        {areas}",
            f"boxes        on {self.with_boxes} frames",
            f"history      {people}",
            f"time spent   {self.seconds / 60:.1f} min ({per_frame:.0f} s a checked frame)",
        ]

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return dict(self.__dict__)


def status(ann: AnnotationFile | str | os.PathLike[str]) -> Status:
    """The :class:`Status` of an annotation file."""
    ann = ann if isinstance(ann, AnnotationFile) else AnnotationFile.load(ann)
    people = Counter(h.who for f in ann.frames.values() for h in f.history)
    seconds = sum(
        h.seconds for f in ann.frames.values() for h in f.history if h.action in ("edit", "review")
    )
    return Status(
        path=str(ann.path or ""),
        dataset=ann.dataset.name,
        counts=ann.counts(),
        by_area=dict(Counter(f.area or "" for f in ann.frames.values())),
        annotators=dict(people),
        seconds=float(seconds),
        with_boxes=sum(f.boxes is not None for f in ann.frames.values()),
    )


__all__ = ["Status", "prepare", "status"]
