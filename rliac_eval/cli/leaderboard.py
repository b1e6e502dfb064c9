"""``rliac-eval leaderboard``: tables of results JSON files."""

from __future__ import annotations

import warnings
from pathlib import Path

import click


@click.command()
@click.argument("results", nargs=-1, required=True, type=click.Path(exists=True))
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["md", "latex", "csv", "html"]),
    default="md",
    show_default=True,
    help="Table format (csv: long form, one row per task, dataset, method and metric).",
)
@click.option(
    "--metric",
    help="Pivot this metric: methods as rows, datasets as columns, best bold, second "
    "underlined (csv: only this metric's rows).",
)
@click.option("--digits", default=3, show_default=True, help="Decimals of the numbers.")
@click.option(
    "--out", "-o", type=click.Path(dir_okay=False), help="Write to this file instead of stdout."
)
def leaderboard(
    results: tuple[str, ...], fmt: str, metric: str | None, digits: int, out: str | None
) -> None:
    """Leaderboard tables from RESULTS (results JSON files or folders of them).

    Runs of one method on one dataset with different seeds are aggregated:
    mean ± sample std, n, and a 95 % Student's t interval. Without --metric,
    one table per task x dataset, best first by the task's main metric
    (saliency: pooled AUC); a table says when its rows come from different
    dataset versions or ground truths. LaTeX needs \\usepackage{booktabs}.

    \b
    Example:
      rliac-eval leaderboard results/ --format md
      rliac-eval leaderboard results/ --metric auc --format latex --out auc.tex
      rliac-eval leaderboard results/ --format csv --out leaderboard.csv
    """
    from rliac_eval.leaderboard import leaderboard as make

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        text = make(results, fmt, metric=metric, digits=digits)
    for w in caught:
        click.echo(f"warning: {w.message}", err=True)
    if out:
        Path(out).write_text(text)
        click.echo(f"{out}: written")
    else:
        click.echo(text, nl=not text.endswith("\n"))
