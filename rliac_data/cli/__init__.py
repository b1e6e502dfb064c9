"""The ``rliac-data`` command: convert, inspect, verify and derive datasets.

Each subcommand lives in its own module of this package, which knows nothing
of :data:`main`; this module adds them. The modules are thin (parse, call
the library, print).
"""

from __future__ import annotations

import click

from rliac_data.cli import (
    annotating,
    convert,
    export,
    info,
    profiles,
    recover,
    segment,
    synth,
    verify,
)
from rliac_data.cli.base import RliacGroup, version_option


@click.group(cls=RliacGroup, context_settings={"help_option_names": ["-h", "--help"]})
@version_option("rliac-data")
def main() -> None:
    """Datasets for RL-IAC in one MCAP schema of ROS 2 messages.

    \b
    Example:
      rliac-data synth demo.mcap --building office --frames 200
      rliac-data info demo.mcap
    """


#: Subcommands, in help order.
COMMANDS: tuple[click.Command, ...] = (
    synth.synth,
    convert.convert,
    profiles.profiles_group,
    info.info,
    verify.verify,
    recover.recover,
    segment.segment,
    export.export,
    annotating.annotate,
    annotating.annotations_group,
)
for _command in COMMANDS:
    main.add_command(_command)

__all__ = ["main"]
