"""``rliac-data info``: what a dataset holds."""

from __future__ import annotations

import json

import click


@click.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of text.")
def info(files: tuple[str, ...], as_json: bool) -> None:
    """Frames, duration, topics, camera, poses, grid and ground truth of FILES.

    Several files (a dataset and its layers) are shown as one dataset. Every
    chunk is checked (decompressed, its CRC compared): a damaged file is named
    on one line with what to do (exit 1).

    \b
    Example:
      rliac-data info office.mcap
      rliac-data info office.mcap office.seg.mcap --json
    """
    from rliac_data.mcap.reader import open_dataset
    from rliac_data.summary import dataset_summary, format_summary

    with open_dataset(list(files)) as ds:
        ds.check_chunks()
        summary = dataset_summary(ds)
    click.echo(json.dumps(summary, indent=2) if as_json else format_summary(summary))
