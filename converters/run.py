"""``--from auto``: recognise a source's layout, then run its converter.

Every converter of :data:`rliac_data.converters.CONVERTERS` has a
``detect(source) -> str | None``; :func:`recognise` asks each in turn and
takes the one that answers. :func:`run_conversion` is what ``rliac-data
convert`` calls: it refuses an existing output without ``force``, opens the
:class:`~rliac_data.mcap.writer.DatasetWriter` with what the converter's
``probe(source, options)`` returns and closes it atomically: on any error or
Ctrl-C the target keeps its old content or does not exist.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from rliac_data.converters import CONVERTERS
from rliac_data.converters.options import ConversionSummary, ConvertOptions
from rliac_data.errors import ConversionError, RliacError
from rliac_data.mcap.writer import DatasetWriter


@dataclass(frozen=True)
class Recognised:
    """What :func:`recognise` found.

    Attributes:
        name: the ``--from`` name (``ensta``, ``washington``, ...).
        description: the converter's one-line description of the source.
    """

    name: str
    description: str


def recognise(source: Path) -> Recognised:
    """The source format of ``source``, asking every converter's ``detect()``.

    Raises:
        ConversionError: the source does not exist, or no converter (or more
            than one) recognises it.
    """
    source = Path(source)
    if not source.exists():
        msg = f"{source}: no such file or folder"
        raise ConversionError(msg)
    if source.is_dir() and not any(source.iterdir()):
        msg = f"{source}: the folder is empty; expected a dataset to convert"
        raise ConversionError(msg)
    found: list[Recognised] = []
    for name in CONVERTERS:
        try:
            description = CONVERTERS.get(name).detect(source)
        except RliacError:
            description = None
        if description:
            found.append(Recognised(name, description))
    if not found and _is_dataset(source):
        msg = (
            f"{source}: already a unified rliac dataset (it has the 'rliac' metadata record); "
            "nothing to convert: open it as it is"
        )
        raise ConversionError(msg)
    if not found:
        known = ", ".join(CONVERTERS)
        msg = (
            f"{source}: not a layout any converter recognises ({known}); "
            "name the format with --from"
        )
        raise ConversionError(msg)
    if len(found) > 1:
        names = "; ".join(f"{r.name}: {r.description}" for r in found)
        msg = f"{source}: several converters recognise it ({names}); name the format with --from"
        raise ConversionError(msg)
    return found[0]


def _is_dataset(source: Path) -> bool:
    from rliac_data.mcap.reader import McapFile

    if not source.is_file() or source.suffix != ".mcap":
        return False
    try:
        McapFile(source).close()
    except RliacError:
        return False
    return True


def run_conversion(
    source: Path,
    out: Path,
    *,
    source_format: str = "auto",
    options: ConvertOptions | None = None,
    force: bool = False,
) -> tuple[ConversionSummary, Recognised]:
    """Convert ``source`` into the unified MCAP file ``out``.

    Args:
        source: the source file or folder.
        out: the ``.mcap`` file to write (atomically).
        source_format: a ``--from`` name or ``auto``.
        options: the user's options (default: all defaults).
        force: replace an existing ``out``.

    Returns:
        The converter's summary, with duration (s) and output size (bytes),
        and what was recognised.
    """
    source, out = Path(source), Path(out)
    options = options or ConvertOptions()
    if out.suffix != ".mcap":
        msg = f"{out}: expected an output file name ending in .mcap"
        raise ConversionError(msg)
    if out.exists() and not force:
        msg = f"{out}: exists; pass --force to overwrite it"
        raise ConversionError(msg)
    if source_format == "auto":
        found = recognise(source)
        converter = CONVERTERS.get(found.name)
    else:
        converter = CONVERTERS.get(source_format)  # unknown names fail here
        description = converter.detect(source) if source.exists() else None
        found = Recognised(source_format, description or str(source))
    start = time.perf_counter()
    info = converter.probe(source, options)
    chunking = {"compression": options.compression, "chunk_size": options.chunk_size}
    with DatasetWriter(out, force=force, **info.writer_kwargs(), **chunking) as writer:
        # The converter raises when no frame could be written: the writer then aborts.
        summary = converter.convert(source, writer, options)
    duration = time.perf_counter() - start
    return summary.timed(duration, out.stat().st_size), found


__all__ = ["Recognised", "recognise", "run_conversion"]
