"""The ``rliac-eval`` command: score saliency maps, box proposals, exploration.

Each subcommand lives in its own module of this package, which knows nothing
of :data:`main`; this module adds them. The modules are thin (parse, call
the library, print).
"""

from __future__ import annotations

import click

from rliac_data.cli.base import RliacGroup, version_option
from rliac_eval.cli import (
    boxes,
    exploration,
    isl,
    leaderboard,
    predict,
    report,
    reproduce,
    saliency,
)


@click.group(cls=RliacGroup, context_settings={"help_option_names": ["-h", "--help"]})
@version_option("rliac-eval")
def main() -> None:
    """Offline benchmark of RL-IAC: saliency ROC, proposals, exploration.

    \b
    Example:
      rliac-eval saliency demo.mcap --builtin bms,spectral --out results/
      rliac-eval leaderboard results/*.json --format md
    """


#: Subcommands, in help order.
COMMANDS: tuple[click.Command, ...] = (
    saliency.saliency,
    predict.predict,
    boxes.boxes,
    leaderboard.leaderboard,
    report.report,
    isl.isl,
    exploration.exploration,
    reproduce.reproduce,
)
for _command in COMMANDS:
    main.add_command(_command)

__all__ = ["main"]
