"""Frames of an evaluation cut into shards for :func:`rliac_data.parallel.run_tasks`.

The saliency and box jobs score the frames of a split in shards, in this
process, in a process pool or on a Dask cluster; each worker opens the
dataset once (:func:`worker_dataset`).
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from rliac_data.errors import EvaluationError

_OPEN: dict[tuple[int, tuple[str, ...]], Any] = {}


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


__all__ = ["close_worker_datasets", "shard_names", "split_names", "worker_dataset"]
