"""``rliac-data recover``: the intact part of a damaged or cut-short file, as a sound file."""

from __future__ import annotations

import click


@click.command()
@click.argument("file", type=click.Path(exists=True, dir_okay=False))
@click.argument("output", type=click.Path(dir_okay=False))
@click.option("--force", is_flag=True, help="Overwrite OUTPUT if it exists.")
def recover(file: str, output: str, force: bool) -> None:
    """Write the intact part of FILE to OUTPUT, with a new summary, index and statistics.

    Reads FILE in order without its summary, keeps every record of every
    intact chunk (and of a chunk cut short, every whole record), drops the
    frames whose messages a damaged chunk held, keeps the metadata it can
    read and rewrites the dataset's record (frame count, content hash, a
    `recovered` note), so no cache or result of FILE is reused. Prints the
    damage and the messages kept and lost per topic.

    \b
    Example:
      rliac-data recover robot.mcap robot.recovered.mcap
      rliac-data verify robot.recovered.mcap
    """
    from rliac_data.mcap.recover import format_report
    from rliac_data.mcap.recover import recover as run_recover

    click.echo(format_report(run_recover(file, output, force=force)))
