"""Progress bars for long work: tqdm on stderr, off when not a TTY or quiet."""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar

from tqdm import tqdm

T = TypeVar("T")


def progress_bar(
    total: int | None, *, desc: str = "", unit: str = "frame", quiet: bool = False
) -> tqdm:
    """A bar updated by hand (``bar.update(n)``), on stderr, off when quiet or not a TTY."""
    disable = quiet or not sys.stderr.isatty()
    return tqdm(total=total, desc=desc, unit=unit, disable=disable, file=sys.stderr)


def progress(
    iterable: Iterable[T],
    *,
    total: int | None = None,
    desc: str = "",
    unit: str = "frame",
    quiet: bool = False,
) -> Iterator[T]:
    """Wrap ``iterable`` in a progress bar shown on stderr when it is a TTY."""
    with progress_bar(total, desc=desc, unit=unit, quiet=quiet) as bar:
        for item in iterable:
            yield item
            bar.update(1)


__all__ = ["progress", "progress_bar"]
