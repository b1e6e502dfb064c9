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
    help="Table format.",
)
@click.option(
    "--out", "-o", type=click.Path(dir_okay=False), help="Write to this file instead of stdout."
)
def leaderboard(results: tuple[str, ...], fmt: str, out: str | None) -> None:
    """Leaderboard tables from RESULTS (results JSON files or folders of them).

    One table per task x dataset, methods as rows, best first by the task's
    main metric (saliency: pooled AUC).

    \b
    Example:
      rliac-eval leaderboard results/*.json --format md
      rliac-eval leaderboard results/ --format latex --out table.tex
    """
    from rliac_eval.leaderboard import leaderboard as make

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        text = make(results, fmt)
    for w in caught:
        click.echo(f"warning: {w.message}", err=True)
    if out:
        Path(out).write_text(text)
        click.echo(f"{out}: written")
    else:
        click.echo(text, nl=not text.endswith("\n"))
