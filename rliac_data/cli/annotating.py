"""``rliac-data annotations ...`` (and, later, ``annotate``): annotation files and their layers."""

from __future__ import annotations

import click

from rliac_data.cli.base import RliacGroup, quiet_option


@click.group(cls=RliacGroup)
def annotations() -> None:
    """Ground truth made by people: annotation files (ANN.json) and their layers.

    \b
    Example:
      rliac-data annotations commit ANN.json --dataset office.mcap -o office.gt.mcap
    """


@annotations.command()
@click.argument("annotation_file", type=click.Path(dir_okay=False))
@click.option(
    "--dataset",
    "datasets",
    multiple=True,
    required=True,
    type=click.Path(dir_okay=False),
    help="Dataset file the annotations belong to (repeat for several base files).",
)
@click.option(
    "-o",
    "--output",
    required=True,
    type=click.Path(dir_okay=False),
    help="Ground-truth layer to write (.mcap).",
)
@click.option(
    "--include-bootstrapped",
    is_flag=True,
    help="Commit bootstrapped frames too (not checked by a person).",
)
@click.option("--force", is_flag=True, help="Overwrite OUTPUT if it exists.")
@quiet_option
def commit(
    annotation_file: str,
    datasets: tuple[str, ...],
    output: str,
    include_bootstrapped: bool,
    force: bool,
    quiet: bool,
) -> None:
    """Write the ground-truth layer of ANNOTATION_FILE for its dataset.

    The layer holds /ground_truth/saliency, /ground_truth/boxes (and their
    Foxglove mirrors) and /frame/area of every checked frame, the eval split
    and a provenance record; every command reads it beside the dataset.

    \b
    Example:
      rliac-data annotations commit ANN.json --dataset office.mcap -o office.gt.mcap
      rliac-eval saliency office.mcap office.gt.mcap --builtin bms --out results/
    """
    from rliac_data.annotations.commit import commit as run_commit

    summary = run_commit(
        annotation_file,
        list(datasets),
        output,
        include_bootstrapped=include_bootstrapped,
        force=force,
        quiet=quiet,
    )
    click.echo(summary.line())
