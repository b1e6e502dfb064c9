"""``rliac-eval predict``: a registered method's maps written as ``<frame name>.png`` files.

The frames are predicted in shards on the skeleton of :mod:`rliac_eval.shards`
(this process, a process pool with ``jobs > 1`` or a Dask cluster with
``scheduler``); each map is written atomically (:func:`rliac_data.files.write_png`),
so a stopped run leaves whole maps only.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rliac_data.errors import EvaluationError
from rliac_data.files import write_png
from rliac_eval.maps import map_path, to_png_array
from rliac_eval.methods import METHODS, SaliencyMethod
from rliac_eval.shards import Tally, read_frames, run_job, split_names


@dataclass(frozen=True)
class PredictTask:
    """Frames for a worker to predict and write as PNGs (picklable)."""

    dataset_paths: tuple[str, ...]
    names: tuple[str, ...]
    method: SaliencyMethod
    out_dir: Path
    bits: int = 8
    sequential: bool = False


def predict_shard(task: PredictTask, on_frame: Callable[[int], None] | None = None) -> Tally:
    """Predict and write the maps of ``task``; the tally counts the frames written.

    ``on_frame(1)`` is called after each frame but the last (in-process runs only).
    """
    result = Tally()
    fields = tuple(task.method.fields)
    for frame in read_frames(task.dataset_paths, task.names, fields, sequential=task.sequential):
        if on_frame is not None and result.frames:
            on_frame(1)
        smap = task.method.predict(frame)
        where = f"frame {frame.name}, method {task.method.name}"
        try:
            image = to_png_array(smap, task.bits)
        except EvaluationError as err:
            raise EvaluationError(f"{where}: {err}") from err
        write_png(map_path(task.out_dir, frame.name), image)
        result.frames += 1
    return result


def predict_maps(
    dataset_paths: Sequence[str | os.PathLike[str]],
    method: str,
    out_dir: str | os.PathLike[str],
    *,
    split: str = "eval",
    jobs: int = 1,
    scheduler: str | None = None,
    bits: int = 8,
    params: Mapping[str, Any] | None = None,
    quiet: bool = True,
) -> int:
    """Write a registered method's maps as ``out_dir/<frame name>.png``; returns the count.

    Args:
        dataset_paths: the dataset's files (base and layers).
        method: a name of :data:`rliac_eval.methods.METHODS`.
        out_dir: the folder (created); frame names with ``/`` make subfolders.
        split: ``eval`` or ``all``.
        jobs: worker processes (1 = this process).
        scheduler: Dask scheduler address; overrides ``jobs``.
        bits: 8 or 16 bits per PNG.
        params: the method's parameters.
        quiet: no progress bar.

    Raises:
        EvaluationError: unknown method, bad parameters or bits, no eval split.
    """
    from rliac_data.mcap.reader import open_dataset

    if bits not in (8, 16):
        msg = f"Expected 8 or 16 bits per map, but got {bits}"
        raise EvaluationError(msg)
    paths = tuple(str(p) for p in dataset_paths)
    with open_dataset(list(paths)) as ds:
        names = split_names(ds, split)
        instance = METHODS.get(method).for_dataset(ds, **dict(params or {}))
    target = Path(out_dir)
    target.mkdir(parents=True, exist_ok=True)
    total = run_job(
        predict_shard,
        names,
        lambda chunk, sequential: PredictTask(
            paths, chunk, instance, target, bits, sequential=sequential
        ),
        desc=method,
        jobs=jobs,
        scheduler=scheduler,
        quiet=quiet,
    )
    return total.frames


__all__ = ["PredictTask", "predict_maps", "predict_shard"]
