"""``rliac-data profiles``: the built-in sensor profiles of ROS bag conversion."""

from __future__ import annotations

import click

from rliac_data.cli.base import RliacGroup


@click.group(name="profiles", cls=RliacGroup, invoke_without_command=True)
@click.pass_context
def profiles_group(ctx: click.Context) -> None:
    """List the built-in sensor profiles convert picks from a bag's topics (or --profile NAME).

    \b
    Example:
      rliac-data profiles
      rliac-data profiles show realsense > my_camera.toml
    """
    if ctx.invoked_subcommand is not None:
        return
    from rliac_data.converters.ensta.profiles import BUILTIN, builtin

    for name in BUILTIN:
        profile = builtin(name)
        click.echo(f"{name:<13} {profile.label}: rgb {profile.rgb[0]}, depth {profile.depth[0]}")


@profiles_group.command()
@click.argument("name")
def show(name: str) -> None:
    """Print the built-in profile NAME as a whole TOML file, to start a custom one from.

    \b
    Example:
      rliac-data profiles show openni > my_robot.toml
    """
    from rliac_data.converters.ensta.profiles import builtin, to_toml

    profile = builtin(name)
    header = (
        f"rliac-data profile {name}: {profile.label}.\n"
        "Edit it and convert with --profile FILE.toml; topic entries list candidates, the "
        "first one\nthe bag has is used."
    )
    click.echo(to_toml(profile, header=header), nl=False)
