"""Leaderboard tables from results JSON files (any task).

One table per task x dataset, methods as rows, sorted by the task's main
metric (``rliac_eval.results.register_task``); rendered as Markdown, LaTeX,
CSV or HTML with pandas.
"""

from __future__ import annotations

import html
import math
import os
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rliac_data.errors import EvaluationError
from rliac_eval.results import RESULTS_FORMAT, Results, load_results, task_spec

FORMATS = ("md", "latex", "csv", "html")


class LeaderboardWarning(UserWarning):
    """Results in one table were computed on different versions of the dataset."""


@dataclass(frozen=True, eq=False)
class LeaderboardTable:
    """One task x dataset table.

    Attributes:
        task: task name.
        dataset: dataset name.
        table: pandas DataFrame, one row per method (index ``method``), best first.
        main_metric: the column it is sorted by.
        count_columns: columns holding integers in every file (shown without decimals).
    """

    task: str
    dataset: str
    table: Any
    main_metric: str
    count_columns: tuple[str, ...] = ()


def result_files(paths: Iterable[str | os.PathLike[str]]) -> list[Path]:
    """Result files named by ``paths``: files as given, folders searched for results JSON."""
    import json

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


def _columns(task: str, rows: Sequence[Results]) -> tuple[list[str], str, bool]:
    """Columns, main metric and direction: registered spec, else the files' own."""
    spec = task_spec(task)
    if spec is not None and spec.columns:
        columns = list(spec.columns)
    else:
        columns = []
        for r in rows:
            columns += [k for k, v in r.metrics.items() if k not in columns and _is_number(v)]
    declared = next((r for r in rows if r.main_metric), None)
    if spec is not None:
        main, higher = spec.main_metric, spec.higher_is_better
    elif declared is not None:
        main, higher = declared.main_metric, declared.higher_is_better
    else:
        main, higher = (columns[0] if columns else ""), True
    if main and main not in columns:
        columns.insert(0, main)
    return columns, main, higher


def _is_number(value: Any) -> bool:
    return value is None or (isinstance(value, int | float) and not isinstance(value, bool))


def build_tables(results: Sequence[tuple[Path, Results]]) -> list[LeaderboardTable]:
    """Group results by task and dataset into sorted tables.

    Raises:
        EvaluationError: two results for the same task, dataset and method.
    """
    import pandas as pd

    groups: dict[tuple[str, str], list[tuple[Path, Results]]] = {}
    for path, r in results:
        groups.setdefault((r.task, r.dataset), []).append((path, r))
    tables = []
    for (task, dataset), members in sorted(groups.items()):
        seen: dict[str, Path] = {}
        for path, r in members:
            if r.method in seen:
                msg = (
                    f"two {task} results for method {r.method!r} on dataset {dataset!r}: "
                    f"{seen[r.method]} and {path}"
                )
                raise EvaluationError(msg)
            seen[r.method] = path
        hashes = {r.provenance.dataset_content_hash for _, r in members}
        if len(hashes) > 1:
            warnings.warn(
                f"{task} on {dataset}: results come from {len(hashes)} different dataset "
                "versions (content hashes differ)",
                LeaderboardWarning,
                stacklevel=2,
            )
        rows = [r for _, r in members]
        columns, main, higher = _columns(task, rows)
        frame = pd.DataFrame(
            [
                {"method": r.method, **{c: _as_float(r.metrics.get(c)) for c in columns}}
                for r in rows
            ]
        ).set_index("method")
        if main:
            frame = frame.sort_values(main, ascending=not higher, na_position="last", kind="stable")
        counts = tuple(
            c
            for c in columns
            if all(isinstance(r.metrics.get(c), int | None) for r in rows)
            and any(isinstance(r.metrics.get(c), int) for r in rows)
        )
        tables.append(LeaderboardTable(task, dataset, frame, main, counts))
    return tables


def _as_float(value: Any) -> float:
    if value is None:
        return math.nan
    if isinstance(value, bool):
        return float(value)
    if isinstance(value, int | float):
        return float(value)
    return math.nan


def _formatted(t: LeaderboardTable, digits: int) -> Any:
    """Cells as text: counts without decimals, NaN as ``-``."""
    out = t.table.copy().astype(object)
    for col in t.table.columns:
        counts = col in t.count_columns
        out[col] = [
            "-" if math.isnan(v) else (str(int(v)) if counts else f"{v:.{digits}f}")
            for v in t.table[col]
        ]
    return out


def render(tables: Sequence[LeaderboardTable], fmt: str = "md", *, digits: int = 3) -> str:
    """The tables as one document in ``fmt`` (md, latex, csv or html)."""
    import pandas as pd

    if fmt not in FORMATS:
        msg = f"Expected a format among {', '.join(FORMATS)}, but got {fmt!r}"
        raise EvaluationError(msg)
    if fmt == "csv":
        frames = [
            t.table.reset_index().assign(task=t.task, dataset=t.dataset)[
                ["task", "dataset", "method", *t.table.columns]
            ]
            for t in tables
        ]
        return str(pd.concat(frames, ignore_index=True).to_csv(index=False))
    parts = []
    for t in tables:
        title = f"{t.task} — {t.dataset}"
        shown = _formatted(t, digits)
        if fmt == "md":
            parts.append(_markdown(title, shown, t.main_metric))
        elif fmt == "latex":
            parts.append(
                shown.to_latex(
                    caption=f"{t.task} on {t.dataset}, sorted by {t.main_metric}",
                    label=f"tab:{t.task}-{t.dataset}",
                    escape=True,
                )
            )
        else:
            parts.append(f"<h2>{html.escape(title)}</h2>\n" + shown.to_html(border=0))
    if fmt == "html":
        body = "\n".join(parts)
        return (
            "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>rliac leaderboard</title>"
            "<style>table{border-collapse:collapse}td,th{padding:2px 8px;text-align:right}"
            "</style></head>\n<body>\n" + body + "\n</body></html>\n"
        )
    return "\n".join(parts)


def _markdown(title: str, shown: Any, main: str) -> str:
    header = ["method", *shown.columns]
    lines = [
        f"### {title}",
        "",
        f"Sorted by `{main}`." if main else "",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "|".join(["---", *["---:"] * len(shown.columns)]) + "|",
    ]
    for method, row in shown.iterrows():
        cells = [str(method).replace("|", "\\|"), *row.tolist()]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def leaderboard(paths: Iterable[str | os.PathLike[str]], fmt: str = "md") -> str:
    """Load results files (or folders of them) and render every table in ``fmt``."""
    return render(build_tables(load_all(paths)), fmt)


__all__ = [
    "FORMATS",
    "LeaderboardTable",
    "LeaderboardWarning",
    "build_tables",
    "leaderboard",
    "load_all",
    "render",
    "result_files",
]
