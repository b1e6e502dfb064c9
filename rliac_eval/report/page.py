"""The report as one self-contained HTML page: figures inline, no request outside the file.

Sections: per dataset the figures of each task found in the results (ROC and
PR, detection rate, error over time with its band, time per area) and its
leaderboard table; the pivot of each task's main metric over datasets; the
gallery of sample frames; the provenance of every results file.
"""

from __future__ import annotations

import html
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass

from rliac_eval.leaderboard import Entry, html_table, pivot_tables, task_tables
from rliac_eval.leaderboard.entries import main_metric, reference_of
from rliac_eval.leaderboard.render import TABLE_CSS
from rliac_eval.report import figures
from rliac_eval.report.gallery import GalleryRow

PAGE_CSS = (
    "body{font-family:system-ui,sans-serif;margin:0 auto;max-width:1200px;padding:1em 2em;color:#222}"
    "h1{margin-bottom:0.2em}h2{border-bottom:1px solid #ccc;padding-bottom:4px;margin-top:2em}"
    "nav ul{columns:2}figure.fig{display:inline-block;margin:0.5em 1em 0.5em 0;vertical-align:top}"
    "figure.fig svg{max-width:100%;height:auto}figcaption{font-size:0.85em;color:#444}"
    ".gallery td{padding:2px;text-align:center;vertical-align:top;font-size:0.75em}"
    ".gallery img{display:block;width:160px;height:auto}"
    "table.prov{border-collapse:collapse;font-size:0.8em}table.prov td,table.prov th{border-bottom:1px solid #ddd;padding:2px 6px;text-align:left;vertical-align:top}"
    "code{font-size:0.9em}details summary{cursor:pointer}"
    "@media print{figure.fig{break-inside:avoid}h2{break-before:auto}}"
)

#: Human names of the tasks' sections.
TASK_TITLES = {
    "saliency": "Saliency (pooled ROC)",
    "boxes": "Box proposals (detection rate)",
    "exploration": "Exploration (error over simulated time)",
}


@dataclass(frozen=True)
class Figure:
    """One figure of the page: its id, caption and SVG text."""

    id: str
    caption: str
    svg: str


def _task_order(task: str) -> tuple[int, str]:
    """The paper's order: saliency, boxes, exploration, then any other task by name."""
    order = list(TASK_TITLES)
    return (order.index(task) if task in order else len(order), task)


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "x"


def task_figures(task: str, dataset: str, entries: Sequence[Entry]) -> list[Figure]:
    """The figures of one task on one dataset (those its results have curves for)."""
    made: list[tuple[str, str, str | None]] = []
    if task == "saliency":
        made.append(
            (
                "roc",
                f"ROC curves on {dataset} (pooled over the eval frames)",
                figures.roc_figure(entries, f"{dataset}: ROC"),
            )
        )
        made.append(
            (
                "pr",
                f"Precision-recall curves on {dataset}",
                figures.pr_figure(entries, f"{dataset}: precision-recall"),
            )
        )
    elif task == "boxes":
        made.append(
            (
                "dr",
                f"Detection rate (IoU > 0.5) against the number of proposals on {dataset}",
                figures.detection_figure(entries, f"{dataset}: detection rate"),
            )
        )
    elif task == "exploration":
        made.append(
            (
                "error",
                f"Overall error against simulated time on {dataset}, band: 95 % t interval of the mean over the runs",
                figures.error_figure(entries, f"{dataset}: error rate evolution"),
            )
        )
        made.append(
            (
                "areas",
                f"Share of the time each strategy spent in each area of {dataset}",
                figures.area_figure(entries, f"{dataset}: time per area"),
            )
        )
    return [
        Figure(f"fig-{_slug(task)}-{_slug(dataset)}-{kind}", caption, svg)
        for kind, caption, svg in made
        if svg is not None
    ]


def _figure_html(fig: Figure) -> str:
    return (
        f'<figure class="fig" id="{fig.id}" data-figure="{fig.id}">{fig.svg}'
        f"<figcaption>{html.escape(fig.caption)}</figcaption></figure>"
    )


def _gallery_html(rows: Sequence[GalleryRow]) -> str:
    if not rows:
        return ""
    header = "".join(f"<th>{html.escape(t.title)}</th>" for t in rows[0].tiles)
    body = []
    for row in rows:
        cells = "".join(
            f'<td><img src="{t.uri}" alt="{html.escape(t.title)} of {html.escape(row.frame)}" '
            f'data-figure="gallery"></td>'
            for t in row.tiles
        )
        body.append(f"<tr><th>{html.escape(row.frame)}</th>{cells}</tr>")
    return (
        '<section id="gallery"><h2>Sample frames</h2>'
        "<p>As in the paper's figures: the RGB frame, its ground truth, the depth "
        "segmentation, the saliency maps, and the top 5 proposals of each box set "
        "(ground-truth boxes in green; proposals numbered by rank, red to yellow).</p>"
        f'<table class="gallery"><thead><tr><th>frame</th>{header}</tr></thead>'
        f"<tbody>{''.join(body)}</tbody></table></section>"
    )


def _short(h: str) -> str:
    return "+".join(part[:12] for part in h.split("+")) if h else "-"


def provenance_html(entries: Sequence[Entry]) -> str:
    """One row per results file: task, dataset, method, seed, hashes, version, date, command."""
    rows = []
    for e in entries:
        for path, r in zip(e.files, e.results, strict=True):
            p = r.provenance
            params = html.escape(json.dumps(p.parameters, indent=1, default=str))
            gt = _short(p.ground_truth_hash) + (f" ({p.ground_truth})" if p.ground_truth else "")
            rows.append(
                "<tr>"
                f"<td>{html.escape(r.task)}</td><td>{html.escape(r.dataset)}</td>"
                f"<td>{html.escape(r.method)}</td><td>{'-' if p.seed is None else p.seed}</td>"
                f"<td><code title='{html.escape(p.dataset_content_hash)}'>{html.escape(_short(p.dataset_content_hash))}</code></td>"
                f"<td><code title='{html.escape(p.ground_truth_hash)}'>{html.escape(gt)}</code></td>"
                f"<td>{html.escape(reference_of(r) or '-')}</td>"
                f"<td>{html.escape(p.tool)} {html.escape(p.tool_version)}</td>"
                f"<td>{html.escape(p.created)}</td>"
                f"<td><code>{html.escape(p.command or '-')}</code></td>"
                f"<td><details><summary>{html.escape(path.name)}</summary><pre>{params}</pre></details></td>"
                "</tr>"
            )
    head = "".join(
        f"<th>{h}</th>"
        for h in (
            "task",
            "dataset",
            "method",
            "seed",
            "dataset hash",
            "ground-truth hash",
            "reference",
            "tool",
            "created (UTC)",
            "command",
            "file and parameters",
        )
    )
    return (
        '<section id="provenance"><h2>Provenance</h2>'
        f'<table class="prov"><thead><tr>{head}</tr></thead><tbody>{"".join(rows)}</tbody></table></section>'
    )


def render_page(
    entries: Sequence[Entry],
    *,
    title: str,
    gallery_rows: Sequence[GalleryRow] = (),
    extra_sections: Sequence[tuple[str, str, str]] = (),
    digits: int = 3,
) -> str:
    """The whole page.

    Args:
        entries: leaderboard entries of every results file.
        title: page title.
        gallery_rows: sample frames (may be empty).
        extra_sections: (id, heading, HTML body) put after the leaderboards
            (``rliac-eval reproduce`` adds its claims table).
        digits: decimals in the tables.
    """
    grids = {(g.title): g for g in task_tables(entries)}
    groups: dict[tuple[str, str], list[Entry]] = {}
    for e in entries:
        groups.setdefault((e.dataset, e.task), []).append(e)
    nav: list[tuple[str, str]] = []
    body: list[str] = []
    for dataset in sorted({d for d, _ in groups}):
        sid = f"dataset-{_slug(dataset)}"
        nav.append((sid, dataset))
        parts = [f'<section id="{sid}"><h2>{html.escape(dataset)}</h2>']
        tasks = sorted((t for d, t in groups if d == dataset), key=_task_order)
        for task in tasks:
            members = groups[(dataset, task)]
            parts.append(f"<h3>{html.escape(TASK_TITLES.get(task, task))}</h3>")
            parts += [_figure_html(f) for f in task_figures(task, dataset, members)]
            grid = grids.get(f"{task} — {dataset}")
            if grid is not None:
                parts.append(html_table(grid, digits))
        parts.append("</section>")
        body.append("\n".join(parts))
    pivots = []
    for task in sorted({e.task for e in entries}, key=_task_order):
        main, _ = main_metric(task, [e for e in entries if e.task == task])
        if len({e.dataset for e in entries if e.task == task}) > 1 and main:
            pivots += [g for g in pivot_tables(entries, main) if g.title.startswith(f"{task} ")]
    if pivots:
        nav.append(("leaderboards", "Leaderboards across datasets"))
        body.append(
            '<section id="leaderboards"><h2>Leaderboards across datasets</h2>'
            + "".join(f"<h3>{html.escape(g.title)}</h3>{html_table(g, digits)}" for g in pivots)
            + "</section>"
        )
    for sid, heading, content in extra_sections:
        nav.append((sid, heading))
        body.append(f'<section id="{sid}"><h2>{html.escape(heading)}</h2>{content}</section>')
    if gallery_rows:
        nav.append(("gallery", "Sample frames"))
        body.append(_gallery_html(gallery_rows))
    nav.append(("provenance", "Provenance"))
    body.append(provenance_html(entries))
    files = sum(len(e.files) for e in entries)
    toc = "".join(f'<li><a href="#{sid}">{html.escape(text)}</a></li>' for sid, text in nav)
    # Content-Security-Policy: nothing may be fetched (images are data: URIs, styles inline).
    csp = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"
    return (
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
        f"<meta http-equiv='Content-Security-Policy' content=\"{csp}\">"
        f"<title>{html.escape(title)}</title><style>{PAGE_CSS}{TABLE_CSS}</style></head>\n<body>\n"
        f"<h1>{html.escape(title)}</h1><p>{files} results files, {len(entries)} method x dataset "
        f"entries. Figures are inline SVG; the page needs no network.</p>"
        f"<nav><ul>{toc}</ul></nav>\n" + "\n".join(body) + "\n</body></html>\n"
    )


__all__ = ["TASK_TITLES", "Figure", "provenance_html", "render_page", "task_figures"]
