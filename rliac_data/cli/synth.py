"""``rliac-data synth``: generate a synthetic RGB-D building in a native format."""

from __future__ import annotations

import time
from pathlib import Path

import click

from rliac_data.cli.base import RegistryChoice, Size, quiet_option

_BUILDINGS = ("room", "office", "short-corridor", "long-corridor")
# The generator's STYLES and DEFAULT_STYLE (a test keeps them equal; importing it here is slow).
_STYLES = ("plain", "lab")
_DEFAULT_STYLE = "lab"


#: Bytes a pixel of one frame takes on disk, by output format (measured: office, lab look,
#: 40 frames at 320x240; rgb + depth + ground truth, the format's own compression).
_BYTES_PER_PIXEL = {"ensta-rosbag": 5.6, "mcap": 2.8}
_BYTES_PER_PIXEL_IMAGES = 2.6  # PNG folders (washington, ciptadi, rliac-folder)
#: Generation rate on the quiet 2-core machine: 4000 frames of 640x480 in 363 s, plus set-up.
_SECONDS_PER_PIXEL = 363 / (4000 * 640 * 480)
_SETUP_SECONDS = 3.0
#: Below these, nothing is announced.
_ANNOUNCE_SECONDS, _ANNOUNCE_BYTES = 60.0, 2e9


def expected_cost(fmt: str, frames: int, size: tuple[int, int]) -> tuple[float, float]:
    """(bytes on disk, seconds) that generating ``frames`` of ``size`` px in ``fmt`` should take."""
    pixels = frames * size[0] * size[1]
    per_pixel = _BYTES_PER_PIXEL.get(fmt, _BYTES_PER_PIXEL_IMAGES)
    return pixels * per_pixel, _SETUP_SECONDS + pixels * _SECONDS_PER_PIXEL


#: Segmentation and ISL features of the exploration's pixel cache (issue 22: 300 frames of the
#: long corridor at 160x120 in 8.7 s of CPU).
_PIXEL_CACHE_SECONDS_PER_PIXEL = 8.7 / (300 * 160 * 120)


def announcement(
    fmt: str,
    frames: int,
    size: tuple[int, int],
    *,
    with_pixel_cache: bool = False,
    hint: str = "--frames and --size make it smaller",
) -> str:
    """What a long generation will cost, in words ("" when it is short and small).

    ``with_pixel_cache`` adds the exploration's segmentation and features of every
    frame; ``hint`` says how to make it smaller.
    """
    size_bytes, eta = expected_cost(fmt, frames, size)
    if with_pixel_cache:
        eta += frames * size[0] * size[1] * _PIXEL_CACHE_SECONDS_PER_PIXEL
    if eta <= _ANNOUNCE_SECONDS and size_bytes <= _ANNOUNCE_BYTES:
        return ""
    what = "generation, segmentation and features" if with_pixel_cache else "generation"
    return (
        f"{frames} frames of {size[0]}x{size[1]} ({fmt}): expect about "
        f"{size_bytes / 1e9:.1f} GB and {eta / 60:.0f} min of {what} on a quiet 2-core machine "
        f"({hint})"
    )


@click.command()
@click.argument("out", type=click.Path(path_type=Path))
@click.option(
    "--building",
    type=click.Choice(_BUILDINGS),
    default="office",
    show_default=True,
    help="Which building: one tabletop room, the ENSTA-like office, or an artificial "
    "building of table rooms on corridors.",
)
@click.option(
    "--frames",
    type=click.IntRange(min=1),
    default=None,
    help="Total frame count, spread over the sequences [default: the building's own, "
    "office 4000, room 300, short-corridor ~1050, long-corridor ~2780].",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Same seed, same bytes.")
@click.option(
    "--style",
    type=click.Choice(_STYLES),
    default=_DEFAULT_STYLE,
    show_default=True,
    help="Look: 'lab' (textures, photographs, lamps with shadows, clutter, camera model) "
    "or 'plain' (flat colours, the look of the earlier figures); recorded in the output.",
)
@click.option(
    "--size",
    default="640x480",
    show_default=True,
    type=Size(minimum=(16, 12)),
    help="Image size (px); intrinsics are the Kinect's, scaled.",
)
@click.option(
    "--format",
    "fmt",
    type=RegistryChoice("rliac_data.converters:WRITERS"),
    default="mcap",
    show_default=True,
    help="Output layout: the unified MCAP schema or a real dataset's native layout.",
)
@click.option(
    "--compressed", is_flag=True, help="ensta-rosbag: colour as sensor_msgs/CompressedImage."
)
@click.option(
    "--compression",
    type=click.Choice(["none", "bz2", "lz4"]),
    default="none",
    show_default=True,
    help="ensta-rosbag: chunk compression of the bag.",
)
@click.option(
    "--normalised-depth",
    is_flag=True,
    help="ciptadi: 8-bit normalised depth (not metric) instead of uint16 mm.",
)
@click.option("--force", is_flag=True, help="Overwrite OUT if it exists.")
@quiet_option
def synth(
    out: Path,
    building: str,
    frames: int | None,
    seed: int,
    style: str,
    size: tuple[int, int],
    fmt: str,
    compressed: bool,
    compression: str,
    normalised_depth: bool,
    force: bool,
    quiet: bool,
) -> None:
    """Generate a synthetic RGB-D building and write it to OUT.

    Renders every frame (RGB, Kinect-like depth, exact pose) with its ground
    truth (saliency mask, object boxes, area, occupancy grid, region layout,
    eval split) and writes it in FORMAT, with a manifest.json of the ground
    truth beside native layouts. Deterministic: the same seed and version
    give identical output.

    \b
    Example:
      rliac-data synth demo.mcap --building office --frames 200
      rliac-data synth old.mcap --building office --frames 200 --style plain
      rliac-data synth scenes/ --building short-corridor --format washington-v1
      rliac-data synth robot.bag --format ensta-rosbag --compression lz4
    """
    from rliac_data.converters import write_native
    from rliac_data.synth import generate
    from rliac_data.synth.render import keep_freed_memory

    keep_freed_memory()
    start = time.perf_counter()
    b = generate(building, frames=frames, seed=seed, size=size, style=style)
    text = announcement(fmt, b.frame_count, size)
    if text:
        click.echo(f"synth: {text}", err=True)
    written = write_native(
        fmt,
        b,
        out,
        force=force,
        compressed=compressed,
        compression=compression,
        normalised_depth=normalised_depth,
        quiet=quiet,
    )
    seconds = time.perf_counter() - start
    click.echo(
        f"{written.path}: {b.frame_count} frames in {len(b.sequences)} sequences of {building} "
        f"(seed {seed}, {style} style, {size[0]}x{size[1]}, {fmt}) in {seconds:.1f} s"
    )
