"""``annotations commit``: an annotation file becomes a ground-truth layer of its dataset.

The layer (an MCAP file of ``kind = layer``, ``layer_name = ground-truth``)
holds, for each committed frame at the dataset's stamp, ``/ground_truth/saliency``
(mono8 255 / 0 / 128), ``/ground_truth/boxes`` and its Foxglove mirror when the
frame has boxes, and ``/frame/area`` when it has an area label; its metadata
holds the eval split (the file's held-out frames), the area names and a
``rliac.ground_truth`` provenance record (the annotation file's SHA-256, the
statuses, the annotators, the time, the selection). Every command that takes a
dataset reads it beside the base file, as it reads the segmentation layer::

    rliac-data annotations commit ANN.json --dataset office.mcap -o office.gt.mcap
    rliac-eval saliency office.mcap office.gt.mcap --builtin bms --out results/

Only frames a person has checked (``done``, ``reviewed``) are committed,
unless ``include_bootstrapped`` is set.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from rliac_data import __version__, schema
from rliac_data.annotations.file import CHECKED, AnnotationFile, now_iso
from rliac_data.errors import DatasetError
from rliac_data.mcap.reader import open_dataset
from rliac_data.mcap.writer import DatasetWriter
from rliac_data.progress import progress


@dataclass(frozen=True)
class CommitSummary:
    """What :func:`commit` wrote.

    Attributes:
        output: the ground-truth layer.
        frames: frames committed.
        with_boxes: of which with a box list.
        skipped: frames of the file not committed, by status.
        eval_split: size of the eval split written.
    """

    output: Path
    frames: int
    with_boxes: int
    skipped: dict[str, int]
    eval_split: int

    def line(self) -> str:
        """One line for the CLI."""
        skipped = ", ".join(f"{n} {s}" for s, n in self.skipped.items() if n) or "none"
        return (
            f"{self.output}: {self.frames} frames of ground truth ({self.with_boxes} with boxes), "
            f"eval split of {self.eval_split} frames; not committed: {skipped}"
        )


def commit(
    annotations: str | os.PathLike[str] | AnnotationFile,
    dataset: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    output: str | os.PathLike[str],
    *,
    include_bootstrapped: bool = False,
    force: bool = False,
    quiet: bool = True,
) -> CommitSummary:
    """Write the ground-truth layer of ``annotations`` for ``dataset``.

    Args:
        annotations: an annotation file or its path.
        dataset: the dataset file(s) it belongs to (base files; layers are ignored).
        output: the layer to write (``.mcap``).
        include_bootstrapped: commit ``bootstrapped`` frames too (not checked by a person).
        force: overwrite ``output``.
        quiet: no progress bar.

    Raises:
        DatasetError: the file belongs to another dataset (size, version or
            frame names), or nothing is ready to commit.
    """
    ann = (
        annotations if isinstance(annotations, AnnotationFile) else AnnotationFile.load(annotations)
    )
    statuses = (*CHECKED, "bootstrapped") if include_bootstrapped else CHECKED
    paths = [dataset] if isinstance(dataset, str | os.PathLike) else list(dataset)
    with open_dataset(paths) as ds:
        ann.check_dataset(ds)
        ready = {n for n, f in ann.frames.items() if f.status in statuses and f.has_mask}
        if not ready:
            counts = ", ".join(f"{n} {s}" for s, n in ann.counts().items() if n)
            msg = (
                f"{ann.path or 'the annotation file'}: no frame is ready to commit "
                f"({counts or 'no frames'}); finish some or pass --include-bootstrapped"
            )
            raise DatasetError(msg)
        split = [n for n in ann.held_out() if n in ds]
        written = with_boxes = 0
        with DatasetWriter.layer(
            output, source=ds, layer_name=schema.GROUND_TRUTH_LAYER, force=force
        ) as writer:
            names = [n for n in ds.names if n in ready]
            for name in progress(names, total=len(names), desc="commit", quiet=quiet):
                frame = ann.frames[name]
                writer.write_layer(
                    name,
                    ds.stamp_ns(name),
                    gt_saliency=frame.mask(),
                    gt_boxes=frame.boxes,
                    area=frame.area,
                )
                written += 1
                with_boxes += frame.boxes is not None
            writer.set_eval_split(split)
            writer.add_metadata(schema.GROUND_TRUTH_METADATA_NAME, _provenance(ann, statuses))
    skipped = {
        s: n
        for s, n in ann.counts().items()
        if s not in statuses or (s == "bootstrapped" and not include_bootstrapped)
    }
    return CommitSummary(Path(output), written, with_boxes, skipped, len(split))


def _provenance(ann: AnnotationFile, statuses: Sequence[str]) -> dict[str, str]:
    digest = hashlib.sha256(json.dumps(ann.to_json(), sort_keys=True).encode()).hexdigest()
    annotators = sorted({h.who for f in ann.frames.values() for h in f.history})
    seconds = sum(h.seconds for f in ann.frames.values() for h in f.history)
    return {
        "annotation_file": ann.path.name if ann.path is not None else "",
        "annotation_sha256": digest,
        "statuses_committed": json.dumps(list(statuses)),
        "status_counts": json.dumps(ann.counts()),
        "annotators": json.dumps(annotators),
        "seconds_spent": f"{seconds:.1f}",
        "selection": json.dumps(dict(ann.selection), sort_keys=True),
        "committed_at": now_iso(),
        "tool_version": __version__,
    }


__all__ = ["CommitSummary", "commit"]
