"""Shared pieces of the click CLIs: error mapping and common options."""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from typing import Any, TypeVar

import click

from rliac_data.errors import RliacError

F = TypeVar("F", bound=Callable[..., Any])


def fail_cleanly(func: F) -> F:
    """Turn an :class:`RliacError` into one line on stderr and exit code 1."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except RliacError as err:
            click.echo(f"error: {err}", err=True)
            sys.exit(1)
        except KeyboardInterrupt:
            click.echo("interrupted", err=True)
            sys.exit(130)

    return wrapper  # type: ignore[return-value]


quiet_option = click.option(
    "--quiet", "-q", is_flag=True, help="No progress bar (it is also off when stderr is not a TTY)."
)


def jobs_option(help: str = "Worker processes.") -> Callable[[F], F]:
    """``--jobs/-j N``: worker processes, at least 1 (default 1)."""
    return click.option(
        "--jobs", "-j", type=click.IntRange(min=1), default=1, show_default=True, help=help
    )


def scheduler_option(
    help: str = "Dask scheduler (tcp://host:8786); overrides --jobs.",
) -> Callable[[F], F]:
    """``--scheduler ADDRESS``: run on a Dask cluster instead of the process pool."""
    return click.option("--scheduler", metavar="ADDRESS", default=None, help=help)


class RliacGroup(click.Group):
    """A click group whose commands all map RliacError to a one-line message."""

    def add_command(self, cmd: click.Command, name: str | None = None) -> None:
        if cmd.callback is not None:
            cmd.callback = fail_cleanly(cmd.callback)
        super().add_command(cmd, name)


__all__ = ["RliacGroup", "fail_cleanly", "jobs_option", "quiet_option", "scheduler_option"]
