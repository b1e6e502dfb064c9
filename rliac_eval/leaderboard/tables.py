"""Leaderboard tables as format-free grids: one per task x dataset, and the pivot.

A :class:`Grid` holds cells that know their number, spread and rank mark
(best / second); :mod:`rliac_eval.leaderboard.render` writes it as Markdown,
LaTeX or HTML.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from rliac_data.errors import EvaluationError
from rliac_eval.leaderboard.entries import (
    RUNS_METRIC,
    Entry,
    direction,
    main_metric,
    mismatch_notes,
)
from rliac_eval.leaderboard.pairwise import beats, table_tests, tests_note
from rliac_eval.leaderboard.stats import CI_METHOD, CONFIDENCE, FRAME_CI_METHOD, Summary
from rliac_eval.results import task_spec

BEST = "best"
SECOND = "second"


@dataclass(frozen=True)
class Cell:
    """One table cell.

    Attributes:
        text: the cell's text when it is not a number (a method name, a note).
        value: the summary shown (mean, with ``± std`` when ``n > 1``), or None.
        count: show the mean without decimals (a count identical over runs).
        interval: show the confidence interval ``[low, high]`` instead of the mean.
        mark: ``best``, ``second`` or "".
        show_n: append ``(n)`` (the runs behind a cell differ within the table).
    """

    text: str = ""
    value: Summary | None = None
    count: bool = False
    interval: bool = False
    mark: str = ""
    show_n: bool = False

    @property
    def numeric(self) -> bool:
        """True for number cells (right-aligned)."""
        return self.value is not None


@dataclass(frozen=True)
class Grid:
    """One table, independent of the output format.

    Attributes:
        title: heading above the table.
        caption: one-sentence caption (LaTeX ``\\caption``).
        label: LaTeX label (``tab:...``).
        header: column names, the first one over the row labels.
        rows: cells, one tuple per row, ``header``-long.
        notes: sentences printed under the table (spread, mismatches).
        numeric_columns: which columns hold numbers (right-aligned).
    """

    title: str
    caption: str
    label: str
    header: tuple[str, ...]
    rows: tuple[tuple[Cell, ...], ...]
    notes: tuple[str, ...]
    numeric_columns: tuple[bool, ...]


def _marks(values: Sequence[float], higher: bool | None) -> list[str]:
    """Best and second-best marks of ``values`` (ties share a mark; NaN unmarked)."""
    if higher is None:
        return [""] * len(values)
    finite = sorted({v for v in values if math.isfinite(v)}, reverse=higher)
    best = finite[0] if finite else math.nan
    second = finite[1] if len(finite) > 1 else math.nan
    return [BEST if v == best else SECOND if v == second else "" for v in values]


def _sort_key(value: float, higher: bool) -> tuple[int, float]:
    if not math.isfinite(value):
        return (1, 0.0)
    return (0, -value if higher else value)


def _is_count(entries: Sequence[Entry], metric: str) -> bool:
    values = [r.metrics.get(metric) for e in entries for r in e.results]
    present = [v for v in values if v is not None]
    return bool(present) and all(isinstance(v, int) and not isinstance(v, bool) for v in present)


def _spread_note(ns: set[int], frames: str = "") -> str:
    """The table's note on spread; ``frames`` describes intervals over frames ("" = none)."""
    pct = f"{CONFIDENCE:.0%}"
    if ns == {1}:
        if frames:
            return f"One run per cell; {pct} intervals over frames: {frames}."
        return "One run per cell: no spread."
    runs = f"n = {next(iter(ns))} runs" if len(ns) == 1 else "n runs in parentheses"
    note = f"Mean ± sample std over seeds ({runs}); {pct} intervals: Student's {CI_METHOD}"
    return note + (f"; single runs: intervals over frames, {frames}." if frames else ".")


def _frames_note(entries: Sequence[Entry], metric: str) -> str:
    """How the frame intervals of ``metric`` in ``entries`` were drawn ("" = none)."""
    records = [
        r.intervals[metric]
        for e in entries
        if len(e.results) == 1
        and e.metrics.get(metric) is not None
        and e.metrics[metric].ci_method == FRAME_CI_METHOD
        for r in e.results
    ]
    if not records:
        return ""
    resamples = sorted({int(r.get("resamples") or 0) for r in records})
    ns = sorted({int(r.get("n") or 0) for r in records})
    n = str(ns[0]) if len(ns) == 1 else f"{ns[0]}-{ns[-1]}"
    what = str(records[0].get("method", "frame bootstrap"))
    return f"{what}, {'/'.join(map(str, resamples))} resamples of n = {n} frames"


def _shown_metrics(task: str, entries: Sequence[Entry], main: str) -> list[str]:
    spec = task_spec(task)
    if spec is not None and spec.columns:
        names = list(spec.columns)
    else:
        names = []
        for e in entries:
            names += [m for m in e.metrics if m not in names]
    if main and main not in names:
        names.insert(0, main)
    pooled = {n[: -len("_mean")] for n in names if n.endswith("_mean")}
    # A file summarising several runs: its X_std is already the spread of X_mean, and
    # its run count is the n column.
    return [
        n
        for n in names
        if n != RUNS_METRIC and not (n.endswith("_std") and n[: -len("_std")] in pooled)
    ]


def task_table(task: str, dataset: str, entries: Sequence[Entry]) -> Grid:
    """One task on one dataset: methods as rows, best first by the main metric."""
    main, higher = main_metric(task, entries)
    rows_in = sorted(
        entries,
        key=lambda e: _sort_key(e.metrics.get(main, Summary(math.nan, math.nan, 0)).mean, higher),
    )
    metrics = _shown_metrics(task, rows_in, main)
    counts = {m for m in metrics if _is_count(rows_in, m)}
    reference = any(e.reference for e in rows_in)
    ns = {e.runs() for e in rows_in}
    marks = {
        m: _marks(
            [e.metrics[m].mean if m in e.metrics else math.nan for e in rows_in],
            direction(task, m, rows_in),
        )
        for m in metrics
        if m not in counts
    }
    tests = table_tests(rows_in, main)
    better = beats(tests, higher)
    header = ["method", "n", *metrics, f"{CONFIDENCE:.0%} CI of {main}"]
    if tests:
        header.append("better than")
    if reference:
        header.append("reference")
    missing = Summary(math.nan, math.nan, 0)
    rows = []
    for k, e in enumerate(rows_in):
        cells = [Cell(text=e.method), Cell(value=Summary(e.runs(), math.nan, 1), count=True)]
        for m in metrics:
            cells.append(
                Cell(
                    value=e.metrics.get(m, missing),
                    count=m in counts,
                    mark=marks.get(m, [""] * len(rows_in))[k],
                )
            )
        cells.append(Cell(value=e.metrics.get(main, missing), interval=True))
        if tests:
            cells.append(Cell(text=", ".join(better.get(e.method, [])) or "-"))
        if reference:
            cells.append(Cell(text=e.reference or "-"))
        rows.append(tuple(cells))
    notes = [_spread_note(ns, _frames_note(rows_in, main))]
    notes += [n for n in (tests_note(tests, main),) if n]
    notes += mismatch_notes(rows_in)
    sense = "higher" if higher else "lower"
    return Grid(
        title=f"{task} — {dataset}",
        caption=f"{task} on {dataset}, sorted by {main} ({sense} is better)",
        label=f"tab:{_label(task)}-{_label(dataset)}",
        header=tuple(header),
        rows=tuple(rows),
        notes=tuple(notes),
        numeric_columns=tuple(c.numeric for c in rows[0]) if rows else (),
    )


def task_tables(entries: Sequence[Entry]) -> list[Grid]:
    """One :func:`task_table` per task and dataset, sorted by task then dataset."""
    groups: dict[tuple[str, str], list[Entry]] = {}
    for e in entries:
        groups.setdefault((e.task, e.dataset), []).append(e)
    return [task_table(t, d, members) for (t, d), members in sorted(groups.items())]


def pivot_table(task: str, metric: str, entries: Sequence[Entry]) -> Grid:
    """Methods as rows, datasets as columns, one metric; best bold and second underlined.

    Raises:
        EvaluationError: no entry of ``task`` has ``metric``.
    """
    mine = [e for e in entries if e.task == task and metric in e.metrics]
    if not mine:
        msg = f"no {task} result has the metric {metric!r}"
        raise EvaluationError(msg)
    higher = direction(task, metric, mine)
    datasets = sorted({e.dataset for e in mine})
    methods = sorted({e.method for e in mine})
    cell: dict[tuple[str, str], Entry] = {(e.method, e.dataset): e for e in mine}
    missing = Summary(math.nan, math.nan, 0)

    def value(method: str, dataset: str) -> Summary:
        e = cell.get((method, dataset))
        return e.metrics[metric] if e is not None else missing

    def rank(method: str) -> tuple[int, float]:
        means = [value(method, d).mean for d in datasets]
        finite = [m for m in means if math.isfinite(m)]
        avg = sum(finite) / len(finite) if finite else math.nan
        return _sort_key(avg, higher if higher is not None else True)

    methods.sort(key=rank)
    marks = {d: _marks([value(m, d).mean for m in methods], higher) for d in datasets}
    ns = {value(m, d).n for m in methods for d in datasets if (m, d) in cell}
    count = _is_count(mine, metric)
    rows = []
    for i, m in enumerate(methods):
        cells = [Cell(text=m)]
        for d in datasets:
            cells.append(Cell(value=value(m, d), count=count, mark=marks[d][i], show_n=len(ns) > 1))
        rows.append(tuple(cells))
    notes = [_spread_note(ns, _frames_note(mine, metric))]
    if higher is None:
        notes.append(f"No best marked: {metric} does not rank methods.")
    else:
        notes.append(
            f"Best in bold, second underlined ({'higher' if higher else 'lower'} is better)."
        )
    for d in datasets:
        notes += [f"{d}: {n}" for n in mismatch_notes([e for e in mine if e.dataset == d])]
    return Grid(
        title=f"{task} — {metric}",
        caption=f"{task}: {metric} of each method on each dataset",
        label=f"tab:{_label(task)}-{_label(metric)}",
        header=("method", *datasets),
        rows=tuple(rows),
        notes=tuple(notes),
        numeric_columns=(False, *([True] * len(datasets))),
    )


def pivot_tables(entries: Sequence[Entry], metric: str) -> list[Grid]:
    """One :func:`pivot_table` per task that has ``metric``.

    Raises:
        EvaluationError: no task has it (the message lists the metrics there are).
    """
    tasks = sorted({e.task for e in entries if metric in e.metrics})
    if not tasks:
        known = sorted({m for e in entries for m in e.metrics})
        msg = f"--metric {metric}: no results have it; expected one of {', '.join(known)}"
        raise EvaluationError(msg)
    return [pivot_table(t, metric, entries) for t in tasks]


def _label(text: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in text)


__all__ = [
    "BEST",
    "SECOND",
    "Cell",
    "Grid",
    "pivot_table",
    "pivot_tables",
    "task_table",
    "task_tables",
]
