"""``rliac-eval predict``: write a registered method's maps as PNG files."""

from __future__ import annotations

from typing import Any

import click

from rliac_data.cli.base import (
    jobs_option,
    params_option,
    quiet_option,
    registry_option,
    scheduler_option,
    skip_damaged_option,
)


@click.command()
@click.argument("dataset", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False))
@registry_option(
    "--method",
    "-m",
    registry="rliac_eval.methods:METHODS",
    choice=False,
    required=True,
    help="Registered method: {names}.",
)
@click.option(
    "--out",
    "-o",
    required=True,
    type=click.Path(file_okay=False),
    help="Folder for <frame name>.png (names with / make subfolders).",
)
@click.option(
    "--split",
    type=click.Choice(["eval", "all"]),
    default="eval",
    show_default=True,
    help="Frames to predict.",
)
@jobs_option("Worker processes predicting and writing maps.")
@scheduler_option()
@click.option(
    "--bits",
    type=click.Choice(["8", "16"]),
    default="8",
    show_default=True,
    help="PNG depth of the maps.",
)
@params_option(
    "--param", "-p", "params", help="Method parameter (JSON value), e.g. -p opening=5. Repeatable."
)
@click.option(
    "--weights",
    type=click.Path(exists=True, dir_okay=False),
    help="Weights file for methods that need one (e.g. cam); passed as parameter `weights`.",
)
@click.option(
    "--classes",
    type=click.Path(exists=True, dir_okay=False),
    help="Class list for methods that take one (e.g. cam); passed as parameter `classes`.",
)
@quiet_option
@skip_damaged_option
def predict(
    dataset: tuple[str, ...],
    method: str,
    out: str,
    split: str,
    jobs: int,
    scheduler: str | None,
    bits: str,
    params: dict[str, Any],
    weights: str | None,
    classes: str | None,
    quiet: bool,
) -> None:
    """Run a registered saliency method on DATASET and write its maps as PNGs.

    The maps are ready for `rliac-eval saliency DATASET -m NAME=OUT`.

    \b
    Example:
      rliac-eval predict office.mcap --method bms --out maps/bms/
      rliac-eval predict office.mcap -m bms -p variant=reference --split all -o maps/bms-ref/
    """
    from rliac_eval.saliency import predict_maps

    values = dict(params)
    if weights is not None:
        values["weights"] = weights
    if classes is not None:
        values["classes"] = classes
    count = predict_maps(
        list(dataset),
        method,
        out,
        split=split,
        jobs=jobs,
        scheduler=scheduler,
        bits=int(bits),
        params=values,
        quiet=quiet,
    )
    click.echo(f"{out}: {count} maps of {method} written ({bits}-bit PNG)")
