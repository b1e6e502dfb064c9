"""The ``rliac-eval`` command: score saliency maps, box proposals, exploration.

Each subcommand lives in its own module of this package and registers itself
on :data:`main`; the modules are thin (parse, call the library, print).
"""

from __future__ import annotations

import importlib

import click

from rliac_data.cli._base import RliacGroup
from rliac_eval import __version__


@click.group(cls=RliacGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="rliac-eval")
def main() -> None:
    """Offline benchmark of RL-IAC: saliency ROC, proposals, exploration.

    \b
    Example:
      rliac-eval saliency demo.mcap --builtin bms,spectral --out results/
      rliac-eval leaderboard results/*.json --format md
    """


#: Modules of this package that define subcommands, in help order.
COMMAND_MODULES: tuple[str, ...] = ("saliency", "predict", "leaderboard", "isl", "exploration")

for _name in COMMAND_MODULES:
    importlib.import_module(f"rliac_eval.cli.{_name}")

__all__ = ["main"]
