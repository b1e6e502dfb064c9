"""Shared pieces of both CLIs (rliac-data, rliac-eval): error mapping, group, options."""

from __future__ import annotations

import functools
import importlib
import json
import sys
import warnings
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, TypeVar

import click

from rliac_data.errors import RliacError, RliacWarning

if TYPE_CHECKING:
    from rliac_data.registry import Registry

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

    :class:`RliacWarning` warnings are printed as ``warning: ...`` lines. A
    command that left out damaged frames (``--skip-damaged``) ends with one
    line per file counting them.
    """

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            _lost_frames()  # none yet: the count is this command's
            with warnings.catch_warnings():
                warnings.showwarning = _show_warning
                result = func(*args, **kwargs)
            for path, (lost, total) in _lost_frames().items():
                click.echo(
                    f"skipped damaged data: {lost} of {total} frames of {path} left out; "
                    f"results record it (content hash ...~lost{lost})",
                    err=True,
                )
            return result
        except RliacError as err:
            click.echo(f"error: {err}", err=True)
            sys.exit(1)
        except KeyboardInterrupt:
            click.echo("interrupted", err=True)
            sys.exit(130)

    return wrapper  # type: ignore[return-value]


def _lost_frames() -> dict[str, tuple[int, int]]:
    """(lost, total) frames per file left out since the last call (none when no dataset was read)."""
    damage = sys.modules.get("rliac_data.mcap.damage")
    return {} if damage is None else damage.take_lost()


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


def _set_skip_damaged(ctx: click.Context, param: click.Parameter, value: bool) -> None:
    from rliac_data.mcap.damage import set_skip_default

    del param
    set_skip_default(value)
    ctx.call_on_close(lambda: set_skip_default(False))  # the choice is the command's only


#: ``--skip-damaged``: datasets opened by the command (here and in its worker
#: processes) leave out the frames of damaged chunks instead of failing; the
#: lost frames are named in a warning and recorded in the content hash
#: (``...~lost<N>``) that every result and layer keeps.
skip_damaged_option = click.option(
    "--skip-damaged",
    is_flag=True,
    expose_value=False,
    callback=_set_skip_damaged,
    help="Leave out the frames of damaged chunks (counted, and recorded in the results) "
    "instead of failing; `rliac-data recover` repairs the file once for all.",
)


class Size(click.ParamType):
    """``WIDTHxHEIGHT`` in pixels -> ``(width, height)``, at least ``minimum``.

    Args:
        minimum: the smallest (width, height) accepted (px).
    """

    name = "WIDTHxHEIGHT"

    def __init__(self, minimum: tuple[int, int] = (1, 1)) -> None:
        self.minimum = minimum

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        if isinstance(value, tuple):
            return value
        try:
            w, h = (int(v) for v in str(value).lower().split("x"))
        except ValueError:
            self.fail(
                f"expected WIDTHxHEIGHT in pixels, e.g. 160x120, but got {value!r}", param, ctx
            )
        if w < self.minimum[0] or h < self.minimum[1]:
            least = f"{self.minimum[0]}x{self.minimum[1]}"
            self.fail(f"expected at least {least} pixels, but got {value!r}", param, ctx)
        return w, h


class KeyValue(click.ParamType):
    """``KEY=VALUE`` -> ``(key, value)``; the value is parsed as JSON when it is JSON, else kept as text."""

    name = "KEY=VALUE"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        if isinstance(value, tuple):
            return value
        key, sep, text = str(value).partition("=")
        if not sep or not key.strip():
            self.fail(f"expected KEY=VALUE, but got {value!r}", param, ctx)
        try:
            return key.strip(), json.loads(text)
        except ValueError:
            return key.strip(), text


def params_option(*param_decls: str, help: str) -> Callable[[F], F]:
    """A repeatable ``KEY=VALUE`` option whose value reaches the command as a dict."""
    return click.option(
        *param_decls,
        type=KeyValue(),
        multiple=True,
        callback=lambda _ctx, _param, pairs: dict(pairs),
        help=help,
    )


def registry(target: str) -> Registry[Any]:
    """The registry at ``"module:ATTRIBUTE"``, imported only when asked for."""
    module, _, attribute = target.partition(":")
    found: Registry[Any] = getattr(importlib.import_module(module), attribute)
    return found


def registry_names(target: str) -> tuple[str, ...]:
    """The names at ``"module:ATTRIBUTE"``: a registry's, or what a function of no argument returns."""
    found: Any = registry(target)
    return tuple(found.names() if hasattr(found, "names") else found())


class RegistryChoice(click.Choice):
    """A choice among a registry's names (built-ins and plug-ins), read when click needs them.

    The registry is imported on first use (``--help`` or parsing), so that
    building the CLI imports no heavy module and a plug-in installed later shows.

    Args:
        target: ``"module:ATTRIBUTE"`` of the :class:`~rliac_data.registry.Registry`.
        extra: choices before the registry's (``"auto"``).
    """

    def __init__(self, target: str, *, extra: Sequence[str] = ()) -> None:
        self.target = target
        self.extra = tuple(extra)
        super().__init__(())

    @property
    def choices(self) -> tuple[str, ...]:
        return (*self.extra, *registry(self.target).names())

    @choices.setter
    def choices(self, _value: Any) -> None:  # click.Choice.__init__ assigns it
        pass


class RegistryOption(click.Option):
    """An option whose help names a registry's entries: ``{names}`` in the help is replaced.

    Args:
        registry: ``"module:ATTRIBUTE"`` of the registry (keyword of ``click.option``).
    """

    def __init__(self, *args: Any, registry: str, **kwargs: Any) -> None:
        self.registry_target = registry
        super().__init__(*args, **kwargs)
        self.help_template = self.help or ""

    def get_help_record(self, ctx: click.Context) -> tuple[str, str] | None:
        names = ", ".join(registry_names(self.registry_target))
        self.help = self.help_template.replace("{names}", names)
        return super().get_help_record(ctx)


def registry_option(
    *param_decls: str, registry: str, choice: bool = True, **kwargs: Any
) -> Callable[[F], F]:
    """``click.option`` over a registry: its names are the choices (``choice``) and fill ``{names}``.

    With ``choice=False`` the value is free text (a comma-separated list, say)
    that the library checks against the registry; the help still lists the names.
    """
    if choice:
        kwargs.setdefault("type", RegistryChoice(registry))
    return click.option(*param_decls, cls=RegistryOption, registry=registry, **kwargs)


class RliacGroup(click.Group):
    """A click group whose commands all map RliacError to a one-line message.

    :class:`RliacWarning` warnings are one ``warning: ...`` line each while
    the group runs, ``--help`` included (a plug-in left out says so there).
    """

    def add_command(self, cmd: click.Command, name: str | None = None) -> None:
        if cmd.callback is not None:
            cmd.callback = fail_cleanly(cmd.callback)
        super().add_command(cmd, name)

    def main(self, *args: Any, **kwargs: Any) -> Any:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return super().main(*args, **kwargs)


__all__ = [
    "KeyValue",
    "RegistryChoice",
    "RegistryOption",
    "RliacGroup",
    "Size",
    "fail_cleanly",
    "jobs_option",
    "params_option",
    "quiet_option",
    "registry",
    "registry_names",
    "registry_option",
    "scheduler_option",
    "skip_damaged_option",
]
