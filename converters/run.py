"""``--from auto``: recognise a source's layout, then run its converter.

Every module of :data:`rliac_data.converters.CONVERTER_MODULES` has a
``detect(source) -> str | None``; :func:`recognise` asks each in turn and
takes the one that answers. :func:`run_conversion` is what ``rliac-data
convert`` calls: it refuses an existing output without ``force``, opens the
:class:`~rliac_data.mcap.writer.DatasetWriter` with what the converter's
``probe(source, options)`` returns (a converter without ``probe`` gets a
factory it calls once it knows the camera), and closes it atomically: on any
error or Ctrl-C the target keeps its old content or does not exist.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rliac_data.errors import ConversionError, RliacError
from rliac_data.mcap.writer import DatasetWriter

from . import CONVERTER_MODULES, converter_module
from ._options import ConversionSummary, ConvertOptions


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
    for name in CONVERTER_MODULES:
        try:
            module = converter_module(name)
        except ImportError:  # a converter not written yet must not break the others
            continue
        detector = getattr(module, "detect", None)
        if detector is None:
            continue
        try:
            description = detector(source)
        except RliacError:
            description = None
        if description:
            found.append(Recognised(name, description))
    if not found:
        known = ", ".join(CONVERTER_MODULES)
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


class _WriterFactory:
    """Opens the DatasetWriter on first call, with the converter's keyword arguments."""

    def __init__(self, out: Path, *, force: bool) -> None:
        self.out, self.force = out, force
        self.writer: DatasetWriter | None = None

    def __call__(self, **kwargs: Any) -> DatasetWriter:
        if self.writer is not None:
            msg = f"{self.out}: the converter opened the output twice"
            raise ConversionError(msg)
        self.writer = DatasetWriter(self.out, force=self.force, **kwargs)
        return self.writer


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
    else:
        module = converter_module(source_format)  # unknown names fail here
        detector = getattr(module, "detect", None)
        description = (detector(source) if detector and source.exists() else None) or str(source)
        found = Recognised(source_format, description)
    module = converter_module(found.name)
    factory = _WriterFactory(out, force=force)
    start = time.perf_counter()
    try:
        probe = getattr(module, "probe", None)
        if probe is not None:  # the converter says what the writer needs up front
            info = probe(source, options)
            summary = module.convert(source, factory(**info.writer_kwargs()), options)
        else:  # the converter opens the writer through the factory when it knows
            summary = module.convert(source, factory, options)
    except BaseException:
        if factory.writer is not None:
            factory.writer.abort()
        raise
    if factory.writer is None:
        msg = f"{source}: the {found.name} converter found nothing to write"
        raise ConversionError(msg)
    if summary.frames_written == 0:
        factory.writer.abort()
        reasons = "; ".join(f"{n} x {r}" for r, n in summary.skipped_by_reason().items())
        msg = f"{source}: no frame could be converted" + (f" ({reasons})" if reasons else "")
        raise ConversionError(msg)
    try:
        factory.writer.close()
    except BaseException:
        factory.writer.abort()
        raise
    duration = time.perf_counter() - start
    return summary.timed(duration, out.stat().st_size), found


__all__ = ["Recognised", "recognise", "run_conversion"]
