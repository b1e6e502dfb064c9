"""Leaderboard tables from results JSON files (any task).

Results of one method on one dataset with several seeds are aggregated into
mean, sample std and a 95 % Student's t interval with the number of runs
(:mod:`~rliac_eval.leaderboard.stats`); a table says when its rows come from
different dataset versions or ground truths. Two shapes: one table per task x
dataset (methods as rows, sorted by the task's main metric), or the pivot of
one metric (methods x datasets, best bold, second underlined). Formats:
Markdown, LaTeX (booktabs), HTML, and CSV in long form.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterable, Sequence

from rliac_data.errors import EvaluationError
from rliac_eval.leaderboard.entries import (
    Entry,
    build_entries,
    load_all,
    mismatch_notes,
    result_files,
)
from rliac_eval.leaderboard.render import (
    CSV_COLUMNS,
    FORMATS,
    html_page,
    html_table,
    latex,
    long_csv,
    markdown,
)
from rliac_eval.leaderboard.stats import CI_METHOD, CONFIDENCE, Summary, pool, summarize
from rliac_eval.leaderboard.tables import Cell, Grid, pivot_tables, task_tables


class LeaderboardWarning(UserWarning):
    """Rows of one table were computed on different dataset versions or ground truths."""


def render(
    entries: Sequence[Entry], fmt: str = "md", *, metric: str | None = None, digits: int = 3
) -> str:
    """The entries as one document in ``fmt`` (md, latex, csv or html).

    Args:
        entries: from :func:`build_entries`.
        fmt: output format.
        metric: pivot this metric (methods x datasets) instead of one table per
            task and dataset; for csv, keep only this metric's rows.
        digits: decimals of non-count numbers.

    Raises:
        EvaluationError: unknown format, or a metric no result has.
    """
    if fmt not in FORMATS:
        msg = f"Expected a format among {', '.join(FORMATS)}, but got {fmt!r}"
        raise EvaluationError(msg)
    if fmt == "csv":
        if metric is not None and not any(metric in e.metrics for e in entries):
            pivot_tables(entries, metric)  # raises, listing the metrics there are
        return long_csv(entries, None if metric is None else [metric])
    grids = pivot_tables(entries, metric) if metric else task_tables(entries)
    if fmt == "html":
        return html_page(grids, digits)
    write = markdown if fmt == "md" else latex
    return "\n".join(write(g, digits) for g in grids)


def leaderboard(
    paths: Iterable[str | os.PathLike[str]],
    fmt: str = "md",
    *,
    metric: str | None = None,
    digits: int = 3,
) -> str:
    """Load results files (or folders of them) and render them (see :func:`render`).

    Warns (:class:`LeaderboardWarning`) when the rows of a table come from
    different dataset versions or ground truths; the tables say so too.
    """
    entries = build_entries(load_all(paths))
    groups: dict[tuple[str, str], list[Entry]] = {}
    for e in entries:
        groups.setdefault((e.task, e.dataset), []).append(e)
    for (task, dataset), members in sorted(groups.items()):
        for note in mismatch_notes(members):
            warnings.warn(f"{task} on {dataset}: {note}", LeaderboardWarning, stacklevel=2)
    return render(entries, fmt, metric=metric, digits=digits)


__all__ = [
    "CI_METHOD",
    "CONFIDENCE",
    "CSV_COLUMNS",
    "FORMATS",
    "Cell",
    "Entry",
    "Grid",
    "LeaderboardWarning",
    "Summary",
    "build_entries",
    "html_page",
    "html_table",
    "latex",
    "leaderboard",
    "load_all",
    "long_csv",
    "markdown",
    "mismatch_notes",
    "pivot_tables",
    "pool",
    "render",
    "result_files",
    "summarize",
    "task_tables",
]
