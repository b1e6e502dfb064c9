"""``rliac-data convert``: a source dataset into one unified MCAP file."""

from __future__ import annotations

from pathlib import Path

import click

from rliac_data.cli.base import RegistryChoice, quiet_option, registry_option


@click.command()
@click.argument("source", type=click.Path(path_type=Path))
@click.argument("out", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--from",
    "source_format",
    type=RegistryChoice("rliac_data.converters:CONVERTERS", extra=("auto",)),
    default="auto",
    show_default=True,
    help="Source format; auto recognises the layout and says what it found.",
)
@registry_option(
    "--profile",
    registry="rliac_data.converters.ensta.profiles:builtin_names",
    choice=False,
    metavar="NAME|FILE",
    help=(
        "Profile: a built-in name of ROS bags ({names}; rliac-data profiles) or a TOML file "
        "(a path with / or ending in .toml) of topics, frames, intrinsics, depth scale; "
        "default: a ROS bag's built-in profile found by its topics, a folder format's own."
    ),
)
@click.option(
    "--no-register",
    is_flag=True,
    help="Keep depth as recorded instead of registering it to rgb (other frame or intrinsics).",
)
@click.option("--every", type=int, default=1, show_default=True, help="Keep one frame in N.")
@click.option("--rate", "rate_hz", type=float, help="Keep at most this many frames per second.")
@click.option(
    "--eval-split",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="File of frame names (one a line) held out for evaluation.",
)
@click.option(
    "--estimate-poses",
    is_flag=True,
    help="Compute poses where the source has none (RGB-D odometry).",
)
@click.option(
    "--compression",
    type=click.Choice(("zstd", "lz4", "none")),
    default="zstd",
    show_default=True,
    help="Chunk compression of OUT (zstd at level 1; lz4 is faster and larger).",
)
@click.option(
    "--chunk-size",
    "chunk_mib",
    type=click.FloatRange(min=0.001),
    default=4.0,
    show_default=True,
    help="Chunk size of OUT (MiB): larger compresses better, smaller reads a frame faster.",
)
@click.option("--force", is_flag=True, help="Overwrite OUT if it exists.")
@click.option(
    "--strict", is_flag=True, help="Fail on the first unreadable frame instead of skipping it."
)
@quiet_option
def convert(
    source: Path,
    out: Path,
    source_format: str,
    profile: str | None,
    no_register: bool,
    every: int,
    rate_hz: float | None,
    eval_split: Path | None,
    estimate_poses: bool,
    compression: str,
    chunk_mib: float,
    force: bool,
    strict: bool,
    quiet: bool,
) -> None:
    """Convert SOURCE (a ROS bag, Washington, Ciptadi or reference folder) into OUT.mcap.

    OUT is written atomically: on an error or Ctrl-C it keeps its old content
    (or does not exist). Unreadable frames are skipped and counted (--strict
    fails instead); a summary ends the run.

    \b
    Example:
      rliac-data convert office.bag office.mcap
      rliac-data convert robot.bag robot.mcap --profile my_robot.toml --rate 2
      rliac-data convert d435_bag/ d435.mcap --profile realsense
      rliac-data convert rgbd-scenes/ scenes.mcap --from washington --estimate-poses
    """
    from rliac_data.converters import ConvertOptions, read_eval_split
    from rliac_data.converters.ensta.profiles import profile_option
    from rliac_data.converters.run import run_conversion

    options = ConvertOptions(
        profile=None if profile is None else profile_option(profile),
        every=every,
        rate_hz=rate_hz,
        eval_split=None if eval_split is None else read_eval_split(eval_split),
        estimate_poses=estimate_poses,
        strict=strict,
        quiet=quiet,
        compression=compression,
        chunk_size=round(chunk_mib * 2**20),
        register_depth=not no_register,
    )
    summary, found = run_conversion(
        source, out, source_format=source_format, options=options, force=force
    )
    if source_format == "auto":
        click.echo(f"recognised: {found.description} (--from {found.name})")
    click.echo(f"wrote {out}")
    for line in summary.lines():
        click.echo(line)
