"""Leaderboard grids written as Markdown, LaTeX (booktabs) or HTML; entries as long CSV."""

from __future__ import annotations

import csv
import html
import io
import math
from collections.abc import Sequence

from rliac_eval.leaderboard.entries import Entry
from rliac_eval.leaderboard.stats import CI_METHOD, Summary
from rliac_eval.leaderboard.tables import BEST, SECOND, Cell, Grid

FORMATS = ("md", "latex", "csv", "html")
#: Columns of the long CSV, one row per task x dataset x method x metric.
CSV_COLUMNS = (
    "task",
    "dataset",
    "method",
    "metric",
    "value",
    "std",
    "n",
    "seeds",
    "dataset_hash",
    "ground_truth_hash",
    "version",
    "date",
    "ci95_low",
    "ci95_high",
    "ci_method",
    "ground_truth",
    "reference",
)


def _number(value: float, digits: int) -> str:
    return f"{value:.{digits}f}"


def cell_parts(cell: Cell, digits: int) -> tuple[str, str]:
    """(value, spread) texts of a number cell; spread "" when there is none."""
    v = cell.value if cell.value is not None else Summary(math.nan, math.nan, 0)
    if cell.interval:
        if not math.isfinite(v.ci_low):
            return "-", ""
        return f"[{_number(v.ci_low, digits)}, {_number(v.ci_high, digits)}]", ""
    if not math.isfinite(v.mean):
        return "-", ""
    spread = math.isfinite(v.std) and v.n > 1
    if cell.count and (not spread or v.std == 0.0):
        return str(round(v.mean)), ""
    d = 1 if cell.count else digits
    return _number(v.mean, d), _number(v.std, d) if spread else ""


def _n_suffix(cell: Cell) -> str:
    return f" ({cell.value.n})" if cell.show_n and cell.value is not None and cell.value.n else ""


def plain(cell: Cell, digits: int) -> str:
    """The cell as plain text: ``0.812 ± 0.013``."""
    if not cell.numeric:
        return cell.text
    value, spread = cell_parts(cell, digits)
    return value + (f" ± {spread}" if spread else "") + _n_suffix(cell)


# -- Markdown --------------------------------------------------------------------------


def _md_cell(cell: Cell, digits: int) -> str:
    text = plain(cell, digits).replace("|", "\\|")
    if cell.mark == BEST:
        return f"**{text}**"
    if cell.mark == SECOND:
        return f"<ins>{text}</ins>"
    return text


def markdown(grid: Grid, digits: int = 3) -> str:
    """GitHub Markdown: a heading, the table, its notes (best bold, second underlined)."""
    align = ["---:" if num else "---" for num in grid.numeric_columns] or ["---"] * len(grid.header)
    lines = [
        f"### {grid.title}",
        "",
        "| " + " | ".join(h.replace("|", "\\|") for h in grid.header) + " |",
        "|" + "|".join(align) + "|",
    ]
    lines += ["| " + " | ".join(_md_cell(c, digits) for c in row) + " |" for row in grid.rows]
    lines.append("")
    lines += [f"{n}  " for n in grid.notes]
    return "\n".join(lines).rstrip() + "\n"


# -- LaTeX -----------------------------------------------------------------------------

_TEX = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
    "±": r"$\pm$",
    "—": "---",
    "≥": r"$\geq$",
}


def tex_escape(text: str) -> str:
    """``text`` safe in LaTeX text mode (specials escaped, ± as ``$\\pm$``)."""
    return "".join(_TEX.get(ch, ch) for ch in text)


def _tex_cell(cell: Cell, digits: int) -> str:
    if not cell.numeric:
        return tex_escape(cell.text)
    value, spread = cell_parts(cell, digits)
    if value == "-":
        return "--"
    body = value + (rf" \pm {spread}" if spread else "")
    body += _n_suffix(cell).replace(" ", "\\,") if cell.show_n else ""
    if cell.mark == BEST:
        return rf"$\mathbf{{{body}}}$"
    if cell.mark == SECOND:
        return rf"\underline{{${body}$}}"
    return f"${body}$"


def latex(grid: Grid, digits: int = 3) -> str:
    """A ``table`` float with booktabs rules, right-aligned numbers, caption and label.

    Needs ``\\usepackage{booktabs}`` in the preamble.
    """
    cols = "".join("r" if num else "l" for num in grid.numeric_columns) or "l" * len(grid.header)
    lines = [
        r"\begin{table}[tbp]",
        r"\centering",
        rf"\caption{{{tex_escape(grid.caption)}}}",
        rf"\label{{{grid.label}}}",
        rf"\begin{{tabular}}{{{cols}}}",
        r"\toprule",
        " & ".join(tex_escape(h) for h in grid.header) + r" \\",
        r"\midrule",
    ]
    lines += [" & ".join(_tex_cell(c, digits) for c in row) + r" \\" for row in grid.rows]
    lines += [r"\bottomrule", r"\end{tabular}"]
    if grid.notes:
        lines.append(
            r"\par\smallskip{\footnotesize " + r" \\ ".join(tex_escape(n) for n in grid.notes) + "}"
        )
    lines.append(r"\end{table}")
    return "\n".join(lines) + "\n"


# -- HTML ------------------------------------------------------------------------------

#: Style of the tables in a page (also used by the report).
TABLE_CSS = (
    "table.lb{border-collapse:collapse;margin:0.5em 0}"
    "table.lb caption{caption-side:top;text-align:left;font-weight:600;padding-bottom:4px}"
    "table.lb th,table.lb td{padding:2px 10px;border-bottom:1px solid #ddd}"
    "table.lb thead th{border-bottom:2px solid #333}"
    "table.lb td.num,table.lb th.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}"
    "p.note{font-size:0.85em;color:#444;margin:2px 0}"
)


def _html_cell(cell: Cell, digits: int) -> str:
    text = html.escape(plain(cell, digits))
    if cell.mark == BEST:
        text = f"<b>{text}</b>"
    elif cell.mark == SECOND:
        text = f"<u>{text}</u>"
    cls = " class=num" if cell.numeric else ""
    return f"<td{cls}>{text}</td>"


def html_table(grid: Grid, digits: int = 3) -> str:
    """The grid as an HTML ``<table class="lb">`` with its notes (no page around it)."""
    numeric = grid.numeric_columns or (False,) * len(grid.header)
    head = "".join(
        f"<th{' class=num' if num else ''}>{html.escape(h)}</th>"
        for h, num in zip(grid.header, numeric, strict=True)
    )
    body = "\n".join(
        "<tr>" + "".join(_html_cell(c, digits) for c in row) + "</tr>" for row in grid.rows
    )
    notes = "".join(f'<p class="note">{html.escape(n)}</p>' for n in grid.notes)
    return (
        f'<table class="lb"><caption>{html.escape(grid.caption)}</caption>'
        f"<thead><tr>{head}</tr></thead>\n<tbody>\n{body}\n</tbody></table>\n{notes}\n"
    )


def html_page(grids: Sequence[Grid], digits: int = 3, title: str = "rliac leaderboard") -> str:
    """A standalone HTML page of the grids."""
    parts = [f"<h2>{html.escape(g.title)}</h2>\n{html_table(g, digits)}" for g in grids]
    return (
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>body{{font-family:sans-serif}}{TABLE_CSS}"
        "</style></head>\n<body>\n" + "\n".join(parts) + "\n</body></html>\n"
    )


# -- CSV -------------------------------------------------------------------------------


def _joined(values: Sequence[object]) -> str:
    return ";".join("" if v is None else str(v) for v in values)


def long_csv(entries: Sequence[Entry], metrics: Sequence[str] | None = None) -> str:
    """One row per task x dataset x method x metric, the shape leaderboard sites import.

    Columns are :data:`CSV_COLUMNS`; ``value`` is the mean over the seeds, ``std``
    the sample std (empty for one run), several hashes or versions are joined
    by ``;``.
    """
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for e in entries:
        for name, s in e.metrics.items():
            if metrics is not None and name not in metrics:
                continue
            writer.writerow(
                [
                    e.task,
                    e.dataset,
                    e.method,
                    name,
                    _csv_float(s.mean),
                    _csv_float(s.std),
                    s.n,
                    _joined(e.seeds),
                    _joined(e.dataset_hashes),
                    _joined(e.ground_truth_hashes),
                    _joined(e.versions),
                    e.created,
                    _csv_float(s.ci_low),
                    _csv_float(s.ci_high),
                    s.ci_method if math.isfinite(s.ci_low) else CI_METHOD,
                    _joined(sorted({r.provenance.ground_truth for r in e.results})),
                    e.reference,
                ]
            )
    return buf.getvalue()


def _csv_float(value: float) -> str:
    return repr(float(value)) if math.isfinite(value) else ""


__all__ = [
    "CSV_COLUMNS",
    "FORMATS",
    "TABLE_CSS",
    "cell_parts",
    "html_page",
    "html_table",
    "latex",
    "long_csv",
    "markdown",
    "plain",
    "tex_escape",
]
