"""The skeleton of every per-frame job: frames cut into shards for :func:`rliac_data.parallel.run_tasks`.

The saliency, box and predict jobs handle the frames of a split in shards,
in this process, in a process pool or on a Dask cluster; each worker opens
the dataset once (:func:`worker_dataset`) and reads its frames with
:func:`read_frames`; its result is a summable :class:`Tally` subclass
(frames seen, frames without ground truth, per-source :class:`Misses`) that
:func:`run_job` plans, runs and merges. A new job writes its shard function
and its tally, nothing else.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, Self, TypeVar

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_data.parallel import run_tasks
from rliac_data.progress import progress_bar

T = TypeVar("T")
R = TypeVar("R")

_OPEN: dict[tuple[int, tuple[str, ...]], Any] = {}

#: Frame names a message shows of a count (the first ones).
SHOW_MISSING = 5


@dataclass
class Misses:
    """Frames that lacked something (a map, the ground truth), with the first names (summable)."""

    count: int = 0
    names: list[str] = field(default_factory=list)

    def add(self, name: str) -> None:
        """Count frame ``name``."""
        self.count += 1
        if len(self.names) < SHOW_MISSING:
            self.names.append(name)

    def merge(self, other: Misses) -> None:
        """Add ``other``."""
        self.count += other.count
        self.names = (self.names + other.names)[:SHOW_MISSING]

    def __bool__(self) -> bool:
        return self.count > 0

    def first(self) -> str:
        """The first names, comma-separated (for messages)."""
        return ", ".join(self.names)


@dataclass
class Tally:
    """What a shard returns, at least: frames seen and frames without ground truth (summable).

    A job's shard result subclasses it and extends :meth:`merge` for its own
    fields (calling ``super().merge``).
    """

    frames: int = 0
    no_gt: Misses = field(default_factory=Misses)

    def merge(self, other: Self) -> Self:
        """Add ``other`` into this tally; returns it."""
        self.frames += other.frames
        self.no_gt.merge(other.no_gt)
        return self


def split_names(dataset: Any, split: str) -> tuple[str, ...]:
    """Frame names of ``split`` (``eval``: the dataset's eval split; ``all``: every frame)."""
    if split == "all":
        return tuple(dataset.names)
    if split != "eval":
        msg = f"Expected split 'eval' or 'all', but got {split!r}"
        raise EvaluationError(msg)
    names = tuple(n for n in dataset.names if n in set(dataset.eval_split))
    if not names:
        msg = f"{dataset.info.files[0]}: the dataset has no eval split; use --split all"
        raise EvaluationError(msg)
    return names


def shard_names(names: Sequence[str], shards: int) -> list[tuple[str, ...]]:
    """``names`` cut into at most ``shards`` contiguous, near-equal parts."""
    shards = max(1, min(shards, len(names)))
    bounds = np.linspace(0, len(names), shards + 1).round().astype(int)
    return [tuple(names[a:b]) for a, b in itertools.pairwise(bounds) if b > a]


def plan_shards(
    names: Sequence[str], *, jobs: int, scheduler: str | None
) -> tuple[bool, list[tuple[str, ...]]]:
    """(parallel, shards): one shard read in order in this process, or 4 a worker."""
    parallel = jobs > 1 or bool(scheduler)
    workers = jobs if jobs > 1 else 2
    return parallel, shard_names(names, workers * 4) if parallel else [tuple(names)]


def run_shards(
    func: Callable[..., R],
    tasks: Sequence[T],
    *,
    parallel: bool,
    frames: int,
    frames_of: Callable[[R], int],
    desc: str,
    jobs: int = 1,
    scheduler: str | None = None,
    quiet: bool = True,
) -> Iterator[R]:
    """Results of ``func(task)`` for each shard (as they complete), with a progress bar.

    In this process ``func(task, on_frame)`` advances the bar frame by frame
    and the datasets it opened are closed at the end; in a pool or on a Dask
    cluster (:func:`rliac_data.parallel.run_tasks`) the bar advances by shard.

    Args:
        func: the shard function, ``func(task, on_frame=None) -> result``.
        tasks: the shards.
        parallel: run on the executor (else in this process).
        frames: frames over all shards (the bar's total).
        frames_of: frames a result covers.
        desc: the bar's label.
    """
    with progress_bar(frames, desc=desc, quiet=quiet) as bar:
        if parallel:
            for part in run_tasks(
                func, tasks, jobs=jobs, scheduler=scheduler, error=EvaluationError
            ):
                bar.update(frames_of(part))
                yield part
            return
        try:
            for task in tasks:
                part = func(task, bar.update)
                bar.update(min(frames_of(part), 1))  # on_frame ran after all frames but the last
                yield part
        finally:
            close_worker_datasets()


TallyT = TypeVar("TallyT", bound=Tally)


def run_job(
    func: Callable[..., TallyT],
    names: Sequence[str],
    make_shard: Callable[[tuple[str, ...], bool], T],
    *,
    desc: str,
    jobs: int = 1,
    scheduler: str | None = None,
    quiet: bool = True,
) -> TallyT:
    """Plan the shards of ``names``, run ``func`` on each and merge the tallies.

    Args:
        func: the shard function, ``func(shard, on_frame=None) -> Tally``.
        names: frames to handle (at least one).
        make_shard: ``(names, sequential) -> shard``: ``sequential`` is True for
            the one shard run in this process (read with ``iter_frames``).
        desc: the progress bar's label.
        jobs: worker processes (1 = this process).
        scheduler: Dask scheduler address; overrides ``jobs``.
        quiet: no progress bar.
    """
    parallel, chunks = plan_shards(names, jobs=jobs, scheduler=scheduler)
    shards = [make_shard(chunk, not parallel) for chunk in chunks]
    total: TallyT | None = None
    for part in run_shards(
        func,
        shards,
        parallel=parallel,
        frames=len(names),
        frames_of=lambda r: r.frames,
        desc=desc,
        jobs=jobs,
        scheduler=scheduler,
        quiet=quiet,
    ):
        total = part if total is None else total.merge(part)
    if total is None:
        msg = f"{desc}: no frame to handle"
        raise EvaluationError(msg)
    return total


def read_frames(
    paths: tuple[str, ...], names: Sequence[str], fields: Sequence[str], *, sequential: bool
) -> Iterator[Any]:
    """The frames ``names`` of the worker's dataset with only ``fields`` decoded.

    ``sequential``: one pass with ``iter_frames`` (reads each chunk once; the
    shard covers the split in order), else one random read per frame (a
    shard of a pool reads only its own frames' chunks).
    """
    ds = worker_dataset(paths)
    if sequential:
        yield from ds.iter_frames(tuple(fields), names=tuple(names))
    else:
        for name in names:
            yield ds.read(name, tuple(fields))


def worker_dataset(paths: tuple[str, ...]) -> Any:
    """The dataset of ``paths``, opened once per process.

    Keyed by process id: a forked worker must not share the parent's file
    offsets, so it opens its own.
    """
    from rliac_data.mcap.reader import open_dataset

    key = (os.getpid(), paths)
    ds = _OPEN.get(key)
    if ds is None:
        ds = open_dataset(list(paths))
        _OPEN[key] = ds
    return ds


def close_worker_datasets() -> None:
    """Close the datasets this process opened through :func:`worker_dataset`."""
    pid = os.getpid()
    for key in [k for k in _OPEN if k[0] == pid]:
        _OPEN.pop(key).close()


__all__ = [
    "SHOW_MISSING",
    "Misses",
    "Tally",
    "close_worker_datasets",
    "plan_shards",
    "read_frames",
    "run_job",
    "run_shards",
    "shard_names",
    "split_names",
    "worker_dataset",
]
