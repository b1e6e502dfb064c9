"""Frame-bootstrap figures written into results records (intervals and paired comparisons)."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from pathlib import Path

from rliac_eval.results import Results
from rliac_eval.stats.bootstrap import (
    DEFAULT_LEVEL,
    DEFAULT_RESAMPLES,
    DEFAULT_SEED,
    FrameSample,
    frame_bootstrap,
)


def with_frame_statistics(
    results: Mapping[str, Results],
    samples: Mapping[str, FrameSample],
    *,
    resamples: int = DEFAULT_RESAMPLES,
    seed: int = DEFAULT_SEED,
    level: float = DEFAULT_LEVEL,
) -> dict[str, Results]:
    """Each method's results with the intervals of its figures and its paired comparisons.

    Args:
        results: method -> its results record (one run, one dataset).
        samples: method -> its frames (same keys as ``results``).
        resamples, seed, level: of the paired frame bootstrap.

    Returns:
        method -> the record with ``intervals`` (metric -> interval),
        ``comparisons`` (other method -> metric -> this minus the other) and
        ``frames`` (its sample, saved beside the JSON by ``Results.save``).
    """
    boot = frame_bootstrap(samples, resamples=resamples, seed=seed, level=level)
    out = {}
    for method, record in results.items():
        comparisons: dict[str, dict[str, dict[str, object]]] = {}
        for other in results:
            if other == method:
                continue
            per_metric = {}
            for metric in boot.intervals.get(method, {}):
                d = boot.difference(method, other, metric)
                if d is not None:
                    per_metric[metric] = d.as_dict()
            if per_metric:
                comparisons[other] = per_metric
        intervals = {k: iv.as_dict() for k, iv in boot.intervals.get(method, {}).items()}
        out[method] = dataclasses.replace(
            record, intervals=intervals, comparisons=comparisons, frames=samples.get(method)
        )
    return out


def frames_of(results: Results, path: str | os.PathLike[str]) -> FrameSample | None:
    """The per-frame state of a results record: carried, or read from beside its file ``path``.

    None when the record has none (older files, exploration results).
    """
    if isinstance(results.frames, FrameSample):
        return results.frames
    if not results.frames_file:
        return None
    return FrameSample.load(Path(path).with_name(results.frames_file))


__all__ = ["frames_of", "with_frame_statistics"]
