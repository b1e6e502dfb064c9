"""``rliac-data segment``: depth segmentation of every frame into a layer file."""

from __future__ import annotations

import json

import click

from rliac_data.cli.base import jobs_option, quiet_option, scheduler_option, skip_damaged_option


@click.command()
@click.argument("file", type=click.Path(exists=True, dir_okay=False))
@click.option(
    "-o",
    "--output",
    required=True,
    type=click.Path(dir_okay=False),
    help="Layer file to write (.mcap): /segmentation/mask, /segmentation/boxes and annotations.",
)
@click.option(
    "--profile",
    type=click.Choice(["floor", "tabletop"]),
    default=None,
    help="Parameter profile; default the dataset's hint, else floor.",
)
@click.option(
    "--support-planes",
    type=click.Choice(["major", "all"]),
    default=None,
    help=(
        "Cluster the objects above the profile's one tracked major plane (major, the paper)"
        " or above every support plane found: the floor and the table tops (all); default"
        " the profile's (major)."
    ),
)
@jobs_option("Worker processes (frames split in contiguous chunks at sequence boundaries).")
@scheduler_option("Dask scheduler (tcp://host:8786): the chunks run on its workers.")
@click.option("--force", is_flag=True, help="Overwrite OUTPUT if it exists.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@quiet_option
@skip_damaged_option
def segment(
    file: str,
    output: str,
    profile: str | None,
    support_planes: str | None,
    jobs: int,
    scheduler: str | None,
    force: bool,
    as_json: bool,
    quiet: bool,
) -> None:
    """Segment the depth of every frame of FILE (objects on the floor or a tabletop).

    Writes the masks (255 salient, 0 not salient, 125 undetermined, 75
    unavailable) and the SegBoxes (every candidate, labelled `object` or by
    the filter that rejected it) to OUTPUT, a layer that `open_dataset` (and
    every command taking several files) merges with FILE by frame name. The
    major plane is tracked along each sequence of frames.

    \b
    Example:
      rliac-data segment office.mcap -o office.seg.mcap --jobs 2
      rliac-data segment room.mcap -o room.seg.mcap --support-planes all
      rliac-data segment office.mcap -o office.seg.mcap --scheduler tcp://10.0.0.5:8786
      rliac-data info office.mcap office.seg.mcap
    """
    from rliac_data.segmentation.dataset import segment_dataset

    summary = segment_dataset(
        file,
        output,
        profile=profile,
        support_planes=support_planes,
        jobs=jobs,
        scheduler=scheduler,
        force=force,
        quiet=quiet,
    )
    if as_json:
        click.echo(json.dumps(summary.as_dict(), indent=2))
        return
    click.echo(
        f"{summary.output}: {summary.frames} frames segmented with profile {summary.profile} "
        f"in {summary.seconds:.1f} s; {summary.kept} of {summary.candidates} candidates kept"
    )
    if summary.warnings:
        for text, count in summary.warnings.items():
            click.echo(f"  warning: {text}: {count} frames")
    else:
        click.echo("  no warnings")
