"""The ``rliac-data`` command: convert, inspect, verify and derive datasets.

Each subcommand lives in its own module of this package and registers itself
on :data:`main`; the modules are thin (parse, call the library, print).
"""

from __future__ import annotations

import importlib

import click

from rliac_data import __version__
from rliac_data.cli._base import RliacGroup


@click.group(cls=RliacGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="rliac-data")
def main() -> None:
    """Datasets for RL-IAC in one MCAP schema of ROS 2 messages.

    \b
    Example:
      rliac-data synth demo.mcap --building office --frames 200
      rliac-data info demo.mcap
    """


#: Modules of this package that define subcommands, in help order.
COMMAND_MODULES = ("synth", "convert", "info", "verify", "segment", "export")

for _name in COMMAND_MODULES:
    importlib.import_module(f"rliac_data.cli.{_name}")

__all__ = ["main"]
