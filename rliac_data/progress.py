"""Progress bars for long work: tqdm on stderr, off when not a TTY or quiet."""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar

from tqdm import tqdm

T = TypeVar("T")


def progress(
    iterable: Iterable[T],
    *,
    total: int | None = None,
    desc: str = "",
    unit: str = "frame",
    quiet: bool = False,
) -> Iterator[T]:
    """Wrap ``iterable`` in a progress bar shown on stderr when it is a TTY."""
    disable = quiet or not sys.stderr.isatty()
    yield from tqdm(iterable, total=total, desc=desc, unit=unit, disable=disable, file=sys.stderr)


__all__ = ["progress"]
