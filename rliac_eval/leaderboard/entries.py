"""Results files grouped into entries: one method on one dataset for one task, over its seeds.

Runs of one method with different seeds become one :class:`Entry` whose
metrics are :class:`~rliac_eval.leaderboard.stats.Summary` objects. A file
that already summarises several runs (the exploration writes ``X_mean``,
``X_std`` and ``runs``) counts as that many runs: its metric ``X_mean`` is
pooled exactly with the other files' runs.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rliac_data.errors import EvaluationError
from rliac_eval.leaderboard.stats import FRAME_CI_METHOD, Summary, pool, summarize
from rliac_eval.results import RESULTS_FORMAT, Results, load_results, task_spec

#: Metric holding the number of runs a file already summarises.
RUNS_METRIC = "runs"


@dataclass(frozen=True, eq=False)
class Entry:
    """One method on one dataset for one task, aggregated over its result files.

    Attributes:
        task, dataset, method: what was scored.
        metrics: metric name -> summary over the runs (numeric metrics only).
        files: the result files, one per seed.
        results: their contents, in the order of ``files``.
    """

    task: str
    dataset: str
    method: str
    metrics: Mapping[str, Summary]
    files: tuple[Path, ...]
    results: tuple[Results, ...]

    @property
    def seeds(self) -> tuple[int | None, ...]:
        """Seed of each file (None where nothing was random or it was not recorded)."""
        return tuple(r.provenance.seed for r in self.results)

    @property
    def dataset_hashes(self) -> tuple[str, ...]:
        """Distinct dataset content hashes of the files."""
        return _distinct(r.provenance.dataset_content_hash for r in self.results)

    @property
    def ground_truth_hashes(self) -> tuple[str, ...]:
        """Distinct ground-truth hashes of the files ("" = not recorded)."""
        return _distinct(r.provenance.ground_truth_hash for r in self.results)

    @property
    def versions(self) -> tuple[str, ...]:
        """Distinct tool versions of the files."""
        return _distinct(r.provenance.tool_version for r in self.results)

    @property
    def created(self) -> str:
        """Latest computation date of the files (ISO 8601, UTC)."""
        return max((r.provenance.created for r in self.results), default="")

    @property
    def reference(self) -> str:
        """What the error was measured against (``ground-truth``, ``segmentation``), "" if unsaid."""
        return "/".join(_distinct(reference_of(r) for r in self.results))

    def runs(self) -> int:
        """Number of runs behind the entry's main numbers."""
        return max((s.n for s in self.metrics.values()), default=len(self.results))


def reference_of(results: Results) -> str:
    """The ``reference`` a result's error was measured against (metrics, else parameters)."""
    value = results.metrics.get("reference")
    if not isinstance(value, str):
        value = results.provenance.parameters.get("reference", "")
    return str(value or "")


def _distinct(values: Iterable[str]) -> tuple[str, ...]:
    out: list[str] = []
    for v in values:
        if v not in out:
            out.append(v)
    return tuple(out)


def result_files(paths: Iterable[str | os.PathLike[str]]) -> list[Path]:
    """Result files named by ``paths``: files as given, folders searched for results JSON.

    Raises:
        EvaluationError: a path that does not exist, or no results file at all.
    """
    out: list[Path] = []
    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            for candidate in sorted(p.rglob("*.json")):
                try:
                    data = json.loads(candidate.read_text())
                except (OSError, ValueError):
                    continue
                if isinstance(data, dict) and data.get("format") == RESULTS_FORMAT:
                    out.append(candidate)
        elif p.exists():
            out.append(p)
        else:
            msg = f"{p}: no such results file or folder"
            raise EvaluationError(msg)
    if not out:
        msg = "Expected results JSON files, but found none"
        raise EvaluationError(msg)
    return out


def load_all(paths: Iterable[str | os.PathLike[str]]) -> list[tuple[Path, Results]]:
    """(file, results) of every results file named by ``paths``."""
    return [(f, load_results(f)) for f in result_files(paths)]


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _float(value: Any) -> float:
    return float(value) if _is_number(value) else math.nan


def _metric_summary(name: str, rows: Sequence[Results]) -> Summary:
    """One metric over the files: pooled where a file summarises several runs."""
    stem = name[: -len("_mean")] if name.endswith("_mean") else ""
    if stem and all(_is_number(r.metrics.get(RUNS_METRIC)) for r in rows):
        groups = [
            (
                _float(r.metrics.get(name)),
                _float(r.metrics.get(f"{stem}_std")),
                int(r.metrics[RUNS_METRIC] or 0),
            )
            for r in rows
        ]
        return pool(groups)
    summary = summarize(_float(r.metrics.get(name)) for r in rows)
    interval = rows[0].intervals.get(name) if len(rows) == 1 else None
    if interval is not None and summary.n == 1:
        low, high = _float(interval.get("low")), _float(interval.get("high"))
        if math.isfinite(low) and math.isfinite(high):
            return Summary(summary.mean, math.nan, 1, low, high, FRAME_CI_METHOD)
    return summary


def build_entries(results: Sequence[tuple[Path, Results]]) -> list[Entry]:
    """Group results by task, dataset and method, aggregating the seeds.

    Raises:
        EvaluationError: two files for the same task, dataset, method and seed
            (a seed counted twice would shrink the interval).
    """
    groups: dict[tuple[str, str, str], list[tuple[Path, Results]]] = {}
    for path, r in results:
        groups.setdefault((r.task, r.dataset, r.method), []).append((path, r))
    entries = []
    for (task, dataset, method), members in sorted(groups.items()):
        seen: dict[int | None, Path] = {}
        for path, r in members:
            seed = r.provenance.seed
            if seed in seen:
                which = "no recorded seed" if seed is None else f"seed {seed}"
                msg = (
                    f"two {task} results for method {method!r} on dataset {dataset!r} with "
                    f"{which}: {seen[seed]} and {path} (runs to aggregate need distinct seeds)"
                )
                raise EvaluationError(msg)
            seen[seed] = path
        rows = [r for _, r in members]
        names: list[str] = []
        for r in rows:
            names += [k for k, v in r.metrics.items() if k not in names and _is_number(v)]
        spec = task_spec(task)
        if spec is not None:
            names += [c for c in spec.columns if c not in names]
        metrics = {n: _metric_summary(n, rows) for n in names}
        entries.append(
            Entry(task, dataset, method, metrics, tuple(p for p, _ in members), tuple(rows))
        )
    return entries


def main_metric(task: str, entries: Sequence[Entry]) -> tuple[str, bool]:
    """Main metric and direction of ``task``: the registered spec, else the files' own."""
    spec = task_spec(task)
    if spec is not None:
        return spec.main_metric, spec.higher_is_better
    declared = next((r for e in entries for r in e.results if r.main_metric), None)
    if declared is not None:
        return declared.main_metric, declared.higher_is_better
    first = next((m for e in entries for m in e.metrics), "")
    return first, True


def direction(task: str, metric: str, entries: Sequence[Entry]) -> bool | None:
    """True if higher ``metric`` is better, False if lower, None if it does not rank methods."""
    spec = task_spec(task)
    if spec is not None:
        return spec.higher_is_better_for(metric)
    main, higher = main_metric(task, entries)
    return higher if metric == main else None


def mismatch_notes(entries: Sequence[Entry]) -> list[str]:
    """Sentences saying where rows of one table come from different data.

    Compares dataset content hashes and ground-truth hashes over every file of
    ``entries`` (one table: one task on one dataset, or one pivot column).
    """
    notes = []
    for what, attr in (
        ("dataset versions", "dataset_content_hash"),
        ("ground truths", "ground_truth_hash"),
    ):
        by_hash: dict[str, list[str]] = {}
        for e in entries:
            for r in e.results:
                h = getattr(r.provenance, attr)
                label = (
                    f"{e.method}"
                    if e.dataset == entries[0].dataset
                    else f"{e.method} on {e.dataset}"
                )
                if label not in by_hash.setdefault(h, []):
                    by_hash[h].append(label)
        if len(by_hash) > 1:
            parts = [
                f"{(h[:10] + '...') if h else 'unrecorded'} ({', '.join(methods)})"
                for h, methods in sorted(by_hash.items())
            ]
            notes.append(
                f"rows were computed on {len(by_hash)} different {what}: {'; '.join(parts)}"
            )
    return notes


__all__ = [
    "RUNS_METRIC",
    "Entry",
    "build_entries",
    "direction",
    "load_all",
    "main_metric",
    "mismatch_notes",
    "reference_of",
    "result_files",
]
