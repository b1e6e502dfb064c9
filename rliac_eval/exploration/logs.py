"""Per-run logs: our CSV, and the reference C++ program's text log.

CSV: one row per logged iteration with the fields of
:class:`~rliac_eval.exploration.simulator.StepRecord` (times in s).

Reference log (what ``ExperimentEvaluation::update_log_file`` writes), one
entry per iteration::

    Region scores
    0.61 0.58 nan ...        (mean F1 of the held-out frames of each region)
    Current region = 3
    Time = 1234

Anything else in the file (the reference writes its parameter files first) is
skipped. Read back, an entry's overall error is 1 - the mean of its non-NaN
scores, as the reference Matlab scripts compute it; time is in seconds (the
reference writes integers, we write three decimals).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import fields
from pathlib import Path

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_data.files import atomic_path, atomic_write_text
from rliac_eval.exploration.simulator import StepRecord

CSV_FIELDS = tuple(f.name for f in fields(StepRecord))
_TYPES = {f.name: f.type for f in fields(StepRecord)}


def write_csv(path: Path, records: Sequence[StepRecord]) -> None:
    """Write ``records`` as CSV (atomic: a temporary file renamed on success)."""
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(CSV_FIELDS)
        for r in records:
            writer.writerow([_fmt(getattr(r, name)) for name in CSV_FIELDS])


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return repr(value)
    return str(value)


def read_csv(path: Path) -> tuple[StepRecord, ...]:
    """Records of a CSV log written by :func:`write_csv`."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as err:
        msg = f"{path}: cannot read the run log ({err})"
        raise EvaluationError(msg) from err
    out = []
    for number, row in enumerate(rows, start=2):
        try:
            out.append(
                StepRecord(
                    step=int(row["step"]),
                    time_s=float(row["time_s"]),
                    region=int(row["region"]),
                    area=row["area"],
                    frame=row["frame"],
                    error=float(row["error"]),
                    region_error=float(row["region_error"]),
                    progress=float(row["progress"]),
                    move_s=float(row["move_s"]),
                    learn_s=float(row["learn_s"]),
                )
            )
        except (KeyError, TypeError, ValueError) as err:
            msg = f"{path}, line {number}: expected the columns {', '.join(CSV_FIELDS)} ({err})"
            raise EvaluationError(msg) from err
    return tuple(out)


def format_reference_log(records: Sequence[StepRecord], region_scores: np.ndarray) -> str:
    """The reference log text of a run (one entry per record)."""
    scores = np.asarray(region_scores, dtype=np.float64)
    if scores.ndim != 2 or scores.shape[0] != len(records):
        msg = f"Expected one row of region scores per record ({len(records)}), got {scores.shape}"
        raise EvaluationError(msg)
    parts = []
    for r, row in zip(records, scores, strict=True):
        line = "".join(("nan" if math.isnan(v) else f"{v:.6g}") + " " for v in row)
        parts.append(f"Region scores\n{line}\nCurrent region = {r.region}\nTime = {r.time_s:.3f}\n")
    return "".join(parts)


def write_reference_log(
    path: Path, records: Sequence[StepRecord], region_scores: np.ndarray
) -> None:
    """Write a run in the reference log format (atomic)."""
    atomic_write_text(path, format_reference_log(records, region_scores))


def parse_reference_log(text: str, *, source: str = "log") -> tuple[StepRecord, ...]:
    """Records of a reference log: step, time, region and overall error per entry.

    Raises:
        EvaluationError: an entry is incomplete or a value is not a number
            (names ``source`` and the line).
    """
    lines = text.splitlines()
    out: list[StepRecord] = []
    error: float | None = None
    region: int | None = None
    i = 0
    while i < len(lines):
        line = lines[i].strip()
        where = f"{source}, line {i + 1}"
        if line.startswith("Region scores"):
            if i + 1 >= len(lines):
                msg = f"{where}: 'Region scores' is not followed by a line of scores"
                raise EvaluationError(msg)
            try:
                values = np.array([float(v) for v in lines[i + 1].split()], dtype=np.float64)
            except ValueError as err:
                msg = f"{source}, line {i + 2}: expected numbers after 'Region scores' ({err})"
                raise EvaluationError(msg) from err
            finite = values[np.isfinite(values)]
            error = 1.0 - float(finite.mean()) if finite.size else math.nan
            region = None
            i += 2
            continue
        if line.startswith("Current region"):
            try:
                region = int(line.split("=", 1)[1])
            except (IndexError, ValueError) as err:
                msg = f"{where}: expected 'Current region = k', but got {line!r}"
                raise EvaluationError(msg) from err
        elif line.startswith("Time"):
            try:
                now = float(line.split("=", 1)[1])
            except (IndexError, ValueError) as err:
                msg = f"{where}: expected 'Time = t', but got {line!r}"
                raise EvaluationError(msg) from err
            if error is None:
                msg = f"{where}: 'Time' without a preceding 'Region scores' entry"
                raise EvaluationError(msg)
            out.append(
                StepRecord(
                    step=len(out),
                    time_s=now,
                    region=-1 if region is None else region,
                    area="",
                    frame="",
                    error=error,
                )
            )
            error, region = None, None
        i += 1
    if not out:
        msg = f"{source}: no 'Region scores' / 'Time' entry found; is it a reference log?"
        raise EvaluationError(msg)
    return tuple(out)


def read_reference_log(path: Path) -> tuple[StepRecord, ...]:
    """Records of the reference log at ``path`` (see :func:`parse_reference_log`)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as err:
        msg = f"{path}: cannot read the log ({err})"
        raise EvaluationError(msg) from err
    return parse_reference_log(text, source=str(path))


__all__ = [
    "CSV_FIELDS",
    "format_reference_log",
    "parse_reference_log",
    "read_csv",
    "read_reference_log",
    "write_csv",
    "write_reference_log",
]
