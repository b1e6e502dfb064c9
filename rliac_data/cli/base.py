"""Shared pieces of both CLIs (rliac-data, rliac-eval): error mapping, group, options."""

from __future__ import annotations

import functools
import sys
import warnings
from collections.abc import Callable
from typing import Any, TypeVar

import click

from rliac_data.errors import RliacError, RliacWarning

F = TypeVar("F", bound=Callable[..., Any])


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: Any = None,
    line: str | None = None,
) -> None:
    if issubclass(category, RliacWarning):
        click.echo(f"warning: {message}", err=True)
    else:
        _DEFAULT_SHOW(message, category, filename, lineno, file, line)


_DEFAULT_SHOW = warnings.showwarning


def fail_cleanly(func: F) -> F:
    """Turn an :class:`RliacError` into one line on stderr and exit code 1.

    :class:`RliacWarning` warnings are printed as ``warning: ...`` lines.
    """

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            with warnings.catch_warnings():
                warnings.showwarning = _show_warning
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


def version_option(prog_name: str) -> Callable[[F], F]:
    """``--version``: the version and, when known, the git commit (asked only when given)."""

    def show(ctx: click.Context, _param: click.Parameter, value: bool) -> None:
        if value and not ctx.resilient_parsing:
            from rliac_data.version import describe

            click.echo(f"{prog_name} {describe()}")
            ctx.exit()

    return click.option(
        "--version",
        is_flag=True,
        expose_value=False,
        is_eager=True,
        callback=show,
        help="Show the version (and the git commit) and exit.",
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
