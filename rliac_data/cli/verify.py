"""``rliac-data verify``: read and check every record of a file."""

from __future__ import annotations

import sys

import click


@click.command()
@click.argument("file", type=click.Path(dir_okay=False))
def verify(file: str) -> None:
    """Check FILE: CRCs, every message decodes, frame structure, metadata.

    Prints each problem on its own line and exits with 1 if there is any.

    \b
    Example:
      rliac-data verify office.mcap
    """
    from rliac_data.verify import verify as run_verify

    report = run_verify(file)
    for problem in report.problems:
        click.echo(f"{file}: {problem}")
    status = "ok" if report.ok else f"{len(report.problems)} problem(s)"
    click.echo(f"{file}: {report.frames} frames, {report.messages} messages: {status}")
    if not report.ok:
        sys.exit(1)
