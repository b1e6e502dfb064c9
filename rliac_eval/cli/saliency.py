"""``rliac-eval saliency``: ROC and friends of saliency maps against pixelwise ground truth."""

from __future__ import annotations

import warnings
from pathlib import Path

import click

from rliac_data.cli.base import (
    jobs_option,
    quiet_option,
    registry_option,
    scheduler_option,
    skip_damaged_option,
)


@click.command()
@click.argument("dataset", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False))
@click.option(
    "--method",
    "-m",
    "methods",
    multiple=True,
    metavar="NAME=PATH",
    help="A method's maps: a folder of <frame name>.png (8/16-bit, any size), a layer .mcap "
    "with /saliency/NAME, or just NAME for a /saliency/NAME topic of DATASET. Repeatable.",
)
@registry_option(
    "--builtin",
    "-b",
    registry="rliac_eval.methods:METHODS",
    choice=False,
    default="",
    metavar="NAMES",
    help="Comma-separated registered methods run on the fly ({names}; 'all' = every one "
    "that needs no parameter).",
)
@click.option(
    "--split",
    type=click.Choice(["eval", "all"]),
    default="eval",
    show_default=True,
    help="Frames scored: the dataset's eval split, or every frame with ground truth.",
)
@click.option(
    "--annotations",
    type=click.Path(exists=True, dir_okay=False),
    help='Ground truth from this JSON ({"masks": {"<frame name>": "<png>"}}) '
    "instead of /ground_truth/saliency.",
)
@click.option("--allow-missing", is_flag=True, help="Score methods lacking maps for some frames.")
@jobs_option("Worker processes reading and scoring frames.")
@scheduler_option()
@click.option(
    "--out",
    "-o",
    required=True,
    type=click.Path(file_okay=False),
    help="Folder for the results JSON per method, roc.csv and roc.png.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the table as JSON records.")
@quiet_option
@skip_damaged_option
def saliency(
    dataset: tuple[str, ...],
    methods: tuple[str, ...],
    builtin: str,
    split: str,
    annotations: str | None,
    allow_missing: bool,
    jobs: int,
    scheduler: str | None,
    out: str,
    as_json: bool,
    quiet: bool,
) -> None:
    """Score saliency maps on DATASET (one or more files: base + layers) as pooled ROC.

    Prints, per method: AUC of the pooled pixelwise ROC, mean per-frame AUC,
    max F-measure (beta^2 = 0.3) and its threshold, MAE, frames used and
    missing. Ground-truth pixels of value 128 are ignored.

    \b
    Example:
      rliac-eval saliency office.mcap --builtin bms,spectral --out results/
      rliac-eval saliency office.mcap office.seg.mcap -m isl=maps/isl/ \\
          --builtin segmentation --jobs 2 --out results/
    """
    from rliac_eval.maps import builtin_sources, parse_method_spec
    from rliac_eval.methods import ready_methods
    from rliac_eval.saliency import evaluate_saliency, summary_table, write_outputs

    names = [n.strip() for n in builtin.split(",") if n.strip()]
    if names == ["all"]:
        names = list(ready_methods())
    sources = [parse_method_spec(spec) for spec in methods] + builtin_sources(names)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        evaluations = evaluate_saliency(
            list(dataset),
            sources,
            split=split,
            annotations=annotations,
            allow_missing=allow_missing,
            jobs=jobs,
            scheduler=scheduler,
            quiet=quiet,
        )
    for w in caught:
        click.echo(f"warning: {w.message}", err=True)
    write_outputs(evaluations, Path(out))
    table = summary_table(evaluations)
    if as_json:
        click.echo(table.to_json(orient="records", indent=1))
        return
    click.echo(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    click.echo(f"results: {out}/ (one JSON per method, roc.csv, roc.png)")
