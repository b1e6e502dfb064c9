"""``rliac-data export``: a dataset back out as PNG frames or a reference folder."""

from __future__ import annotations

from pathlib import Path

import click

from rliac_data.cli.base import RegistryChoice, quiet_option, skip_damaged_option


@click.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.argument("out_dir", type=click.Path(file_okay=False))
@click.option(
    "--format",
    "fmt",
    type=RegistryChoice("rliac_data.converters:EXPORTERS"),
    default="png",
    show_default=True,
    help="png: RGB frames as OUT_DIR/<frame name>.png (sub-folders where names hold '/'); "
    "rliac-folder: the reference C++ program's image_data/ and .dat files.",
)
@click.option("--force", is_flag=True, help="Replace OUT_DIR if it exists and is not empty.")
@quiet_option
@skip_damaged_option
def export(files: tuple[str, ...], out_dir: str, fmt: str, force: bool, quiet: bool) -> None:
    """Write the frames of FILES (a dataset and its layers) into OUT_DIR.

    png feeds external saliency methods (DSS, SalGAN, CAM); rliac-folder
    lets the reference program run on the data (imgNNN.png, imgNNN_depth.png,
    imgNNN_GT.png from the segmentation layer or the ground truth,
    input_region_map.dat, region_map.dat). OUT_DIR is written atomically.

    \b
    Example:
      rliac-data export office.mcap frames/ --format png
      rliac-data export office.mcap office.seg.mcap ref/ --format rliac-folder
    """
    from rliac_data.converters import export as run_export

    summary = run_export(
        [Path(f) for f in files], Path(out_dir), format=fmt, force=force, quiet=quiet
    )
    click.echo(f"wrote {summary.frames} frames to {summary.out} ({summary.format})")
    if fmt == "rliac-folder":
        click.echo(f"  {summary.segmentation_masks} _GT masks, {summary.regions} regions")
    if summary.not_kept:
        click.echo(f"  not kept by the {fmt} format: {', '.join(summary.not_kept)}")
