"""The results JSON shared by every task (saliency, boxes, exploration).

One file per task x dataset x method::

    {"format": "rliac-results", "version": 1,
     "task": "saliency", "dataset": "office", "method": "bms",
     "main_metric": "auc", "higher_is_better": true,
     "metrics": {"auc": 0.81, ...},
     "curves": {"roc": {"fpr": [...], "tpr": [...], "thresholds": [...]}},
     "intervals": {"auc": {"estimate": 0.81, "low": 0.78, "high": 0.84,
                           "level": 0.95, "resamples": 1000, "n": 40,
                           "unit": "frame", "seed": 0, "method": "..."}},
     "comparisons": {"sr": {"auc": {"difference": 0.05, "low": 0.01,
                                    "high": 0.09, "p": 0.012, "p_min": 0.002,
                                    "n": 40, "resamples": 1000, ...}}},
     "provenance": {"dataset_content_hash": "...", "tool": "rliac",
                    "tool_version": "0.1.0", "parameters": {...}, "seed": null,
                    "created": "2026-01-01T00:00:00Z",
                    "ground_truth_hash": "...", "ground_truth": "layer"}}

``intervals`` (optional) holds a metric's interval over the evaluated
frames (:mod:`rliac_eval.stats.bootstrap`); ``comparisons`` (optional) the
paired difference of this method minus another one scored in the same run,
on the frames both have (``n``), per metric: the leaderboard's significance
marks come from them. NaN and infinities are written as ``null`` (strict JSON).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Protocol

from rliac_data import __version__
from rliac_data.errors import EvaluationError
from rliac_data.files import atomic_write_text

RESULTS_FORMAT = "rliac-results"
RESULTS_VERSION = 1
#: Suffix of the per-frame file written beside a results JSON (``<stem>.frames.npz``).
FRAMES_SUFFIX = ".frames.npz"

Scalar = float | int | str | bool | None


class FramesFile(Protocol):
    """What a results record may carry beside it: its per-frame state (a ``FrameSample``)."""

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write it to ``path``."""
        ...


@dataclass(frozen=True)
class TaskSpec:
    """How a task's results are ranked.

    Attributes:
        main_metric: key of ``metrics`` the leaderboard sorts by.
        higher_is_better: sort direction.
        columns: metrics shown in leaderboard tables, in order.
        directions: other metrics that rank methods, with their direction
            (True = higher is better); a metric in neither is not ranked
            (counts, thresholds), so no best is marked for it.
    """

    main_metric: str
    higher_is_better: bool = True
    columns: tuple[str, ...] = ()
    directions: Mapping[str, bool] = field(default_factory=dict)

    def higher_is_better_for(self, metric: str) -> bool | None:
        """Direction of ``metric``: the main metric's, else ``directions``, else None (unranked)."""
        if metric == self.main_metric:
            return self.higher_is_better
        return self.directions.get(metric)


_TASKS: dict[str, TaskSpec] = {}


def register_task(task: str, spec: TaskSpec) -> None:
    """Declare the main metric of ``task`` (each task module calls this once)."""
    _TASKS[task] = spec


def task_spec(task: str) -> TaskSpec | None:
    """The spec of ``task``, or None when no module registered it."""
    return _TASKS.get(task)


register_task(
    "saliency",
    TaskSpec(
        main_metric="auc",
        columns=(
            "auc",
            "mean_frame_auc",
            "max_f",
            "max_f_threshold",
            "mae",
            "frames_used",
            "frames_missing",
        ),
        directions={"mean_frame_auc": True, "max_f": True, "mae": False},
    ),
)


register_task(
    "boxes",
    TaskSpec(
        main_metric="dr_100",
        columns=(
            "dr_100",
            "dr_auc",
            "recall_0.7",
            "average_recall",
            "mean_proposals",
            "frames_used",
            "frames_missing",
        ),
    ),
)


@dataclass(frozen=True)
class Provenance:
    """Where a result comes from.

    Attributes:
        dataset_content_hash: ``ds.info.content_hash`` of the evaluated dataset.
        tool_version: rliac version that computed it.
        parameters: every option of the evaluation and of the method.
        seed: random seed, None when nothing was random.
        created: UTC time of computation, ISO 8601.
        tool: program name.
        ground_truth_hash: ``ds.info.ground_truth_hash``, the content hash of
            the file(s) holding the ground truth scored against ("" = none or
            not recorded).
        ground_truth: where that ground truth came from: ``layer`` (a
            ground-truth layer), ``dataset`` (the base files), ``annotations``
            (an annotations file given to the task) or "".
        command: the command line that computed it; "" = the running
            ``rliac-*`` program's own (``sys.argv``), filled when saved.
    """

    dataset_content_hash: str
    tool_version: str = __version__
    parameters: Mapping[str, Any] = field(default_factory=dict)
    seed: int | None = None
    created: str = ""
    tool: str = "rliac"
    ground_truth_hash: str = ""
    ground_truth: str = ""
    command: str = ""

    @classmethod
    def of_dataset(cls, info: Any, **fields: Any) -> Provenance:
        """Provenance of a result computed on the open dataset of ``info`` (a ``DatasetInfo``).

        Fills the dataset and ground-truth hashes; ``fields`` sets the rest.
        """
        return cls(
            dataset_content_hash=info.content_hash,
            ground_truth_hash=info.ground_truth_hash,
            ground_truth=info.ground_truth,
            **fields,
        )


@dataclass(frozen=True)
class Results:
    """One result file: a method scored on a dataset for a task.

    Attributes:
        task: ``saliency``, ``boxes``, ``exploration``, ...
        dataset: dataset name.
        method: method (or strategy) name.
        metrics: scalar metrics by name.
        curves: curve name -> column name -> values (same length per curve).
        provenance: where it comes from.
        main_metric: key of ``metrics`` that ranks methods, for tasks no module
            registered with :func:`register_task` ("" = the registered one).
        higher_is_better: direction of ``main_metric``.
        intervals: metric -> its interval record (estimate, low, high, level,
            resamples, n, unit, seed, method); empty when none was computed.
        comparisons: other method -> metric -> paired difference record
            (difference = this method minus the other, low, high, p, p_min,
            n, resamples, level, test).
        frames: the per-frame state behind ``intervals`` (written beside the
            JSON by :meth:`save`, as ``<stem>.frames.npz``), or None.
        frames_file: name of that file next to the JSON ("" = none), as read.
    """

    task: str
    dataset: str
    method: str
    metrics: Mapping[str, Scalar]
    curves: Mapping[str, Mapping[str, list[float | None]]]
    provenance: Provenance
    main_metric: str = ""
    higher_is_better: bool = True
    intervals: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    comparisons: Mapping[str, Mapping[str, Mapping[str, Any]]] = field(default_factory=dict)
    frames: FramesFile | None = field(default=None, compare=False, repr=False)
    frames_file: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (NaN and infinities as None)."""
        prov = self.provenance
        return {
            "format": RESULTS_FORMAT,
            "version": RESULTS_VERSION,
            "task": self.task,
            "dataset": self.dataset,
            "method": self.method,
            "main_metric": self.main_metric,
            "higher_is_better": self.higher_is_better,
            "metrics": {k: _clean(v) for k, v in self.metrics.items()},
            "curves": {
                name: {col: [_clean(x) for x in vals] for col, vals in cols.items()}
                for name, cols in self.curves.items()
            },
            **({"intervals": _clean_tree(self.intervals)} if self.intervals else {}),
            **({"comparisons": _clean_tree(self.comparisons)} if self.comparisons else {}),
            **({"frames_file": self.frames_file} if self.frames_file else {}),
            "provenance": {
                "dataset_content_hash": prov.dataset_content_hash,
                "tool": prov.tool,
                "tool_version": prov.tool_version,
                "parameters": _clean_tree(prov.parameters),
                "seed": prov.seed,
                "created": prov.created or _now(),
                "ground_truth_hash": prov.ground_truth_hash,
                "ground_truth": prov.ground_truth,
                "command": prov.command or _command_line(),
            },
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "results") -> Results:
        """Parse a dict written by :meth:`to_dict`; ``source`` names it in errors."""
        if data.get("format") != RESULTS_FORMAT:
            msg = f"{source}: expected a results file (format {RESULTS_FORMAT!r}), but got {data.get('format')!r}"
            raise EvaluationError(msg)
        if int(data.get("version", 0)) > RESULTS_VERSION:
            msg = f"{source}: results version {data.get('version')} is newer than this tool ({RESULTS_VERSION})"
            raise EvaluationError(msg)
        missing = [
            k for k in ("task", "dataset", "method", "metrics", "provenance") if k not in data
        ]
        if missing:
            msg = f"{source}: results file lacks {', '.join(missing)}"
            raise EvaluationError(msg)
        prov = data["provenance"]
        return cls(
            task=str(data["task"]),
            dataset=str(data["dataset"]),
            method=str(data["method"]),
            metrics=dict(data["metrics"]),
            curves={k: dict(v) for k, v in data.get("curves", {}).items()},
            main_metric=str(data.get("main_metric", "")),
            higher_is_better=bool(data.get("higher_is_better", True)),
            intervals={str(k): dict(v) for k, v in (data.get("intervals") or {}).items()},
            comparisons={
                str(k): {str(m): dict(r) for m, r in v.items()}
                for k, v in (data.get("comparisons") or {}).items()
            },
            frames_file=str(data.get("frames_file") or ""),
            provenance=Provenance(
                dataset_content_hash=str(prov.get("dataset_content_hash", "")),
                tool=str(prov.get("tool", "rliac")),
                tool_version=str(prov.get("tool_version", "")),
                parameters=dict(prov.get("parameters", {})),
                seed=prov.get("seed"),
                created=str(prov.get("created", "")),
                ground_truth_hash=str(prov.get("ground_truth_hash", "")),
                ground_truth=str(prov.get("ground_truth", "")),
                command=str(prov.get("command", "")),
            ),
        )

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the JSON file (atomically: temporary file, then rename), and ``frames`` beside it."""
        target = Path(path)
        record = self
        if self.frames is not None:
            sidecar = self.frames.save(target.with_name(f"{target.stem}{FRAMES_SUFFIX}"))
            record = replace(self, frames_file=sidecar.name)
        atomic_write_text(target, json.dumps(record.to_dict(), indent=1, allow_nan=False) + "\n")
        return target


def results_filename(results: Results) -> str:
    """``<task>_<dataset>_<method>.json`` with unsafe characters replaced."""
    raw = f"{results.task}_{results.dataset}_{results.method}"
    safe = "".join(c if c.isalnum() or c in "-_." else "-" for c in raw)
    return f"{safe}.json"


def load_results(path: str | os.PathLike[str]) -> Results:
    """Read a results JSON file.

    Raises:
        EvaluationError: missing, unreadable or not a results file.
    """
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except FileNotFoundError:
        msg = f"{p}: no such results file"
        raise EvaluationError(msg) from None
    except (OSError, ValueError) as err:
        msg = f"{p}: not a readable JSON results file ({err})"
        raise EvaluationError(msg) from err
    if not isinstance(data, dict):
        msg = f"{p}: expected a JSON object, but got {type(data).__name__}"
        raise EvaluationError(msg)
    return Results.from_dict(data, str(p))


def _command_line() -> str:
    """The running command line when it is an ``rliac-*`` program, else ""."""
    import shlex
    import sys

    if not sys.argv or not Path(sys.argv[0]).name.startswith("rliac-"):
        return ""
    return shlex.join([Path(sys.argv[0]).name, *sys.argv[1:]])


def _now() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "item"):  # numpy scalar
        return _clean(value.item())
    return value


def _clean_tree(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _clean_tree(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean_tree(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return _clean(value)


__all__ = [
    "FRAMES_SUFFIX",
    "RESULTS_FORMAT",
    "RESULTS_VERSION",
    "FramesFile",
    "Provenance",
    "Results",
    "TaskSpec",
    "load_results",
    "register_task",
    "results_filename",
    "task_spec",
]
