"""rliac_data.converters: each source format's reader, native writer and profile, side by side.

One subpackage per format (``ensta``, ``washington``, ``ciptadi``,
``rliac_folder``, ``png``), each with ``read.py`` (the converter into the
unified schema), ``write.py`` (the native writer of a generated building, or
the exporter of a dataset) and ``profile.toml``. Three registries name them:

- :data:`CONVERTERS` (``rliac-data convert --from``): modules with
  ``detect(source) -> str | None``, ``probe(source, options) -> SourceInfo``
  and ``convert(source, writer, options) -> ConversionSummary``;
  :func:`rliac_data.converters.run.run_conversion` drives them.
- :data:`WRITERS` (``rliac-data synth --format``): functions
  ``write(building, out, *, force, quiet, **options) -> NativeOutput`` that lay
  a generated building out as the real release of the format does;
  :func:`write_native` is the one entry point.
- :data:`EXPORTERS` (``rliac-data export --format``): functions
  ``export(dataset, out, *, force, quiet) -> ExportSummary`` that write a
  unified dataset back out as a folder; :func:`export` is the entry point.

Every entry is named lazily (``Registry.lazy``), so listing the names, as
``--help`` does, imports no format.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from rliac_data.converters.options import (
    ConversionSummary,
    ConvertOptions,
    ExportSummary,
    Skipped,
    SourceInfo,
    read_eval_split,
)
from rliac_data.errors import ConversionError, DatasetError
from rliac_data.registry import Registry

if TYPE_CHECKING:
    from rliac_data.manifest import NativeOutput
    from rliac_data.mcap.reader import Dataset
    from rliac_data.mcap.writer import DatasetWriter


class SourceConverter(Protocol):
    """A source format's converter (a module such as ``rliac_data.converters.ensta``)."""

    def detect(self, source: Path) -> str | None:
        """One line saying what ``source`` is, or None when it is not of this format."""

    def probe(self, source: Path, options: ConvertOptions) -> SourceInfo:
        """What the writer needs before the first frame (camera, names, pose source)."""

    def convert(
        self, source: Path, writer: DatasetWriter, options: ConvertOptions
    ) -> ConversionSummary:
        """Write the frames of ``source`` into ``writer`` (opened from :meth:`probe`)."""


class NativeWriter(Protocol):
    """Writes a generated building in a native format (``synth --format``)."""

    def __call__(
        self, building: Any, out: Path, *, force: bool = False, quiet: bool = False, **options: Any
    ) -> NativeOutput:
        """Write ``building`` at ``out``; options a writer does not know are ignored."""


class Exporter(Protocol):
    """Writes an open unified dataset into a folder format (``export --format``)."""

    def __call__(
        self, dataset: Dataset, out: Path, *, force: bool = False, quiet: bool = False
    ) -> ExportSummary:
        """Write the frames of ``dataset`` into folder ``out`` (atomically)."""


#: Source formats of ``rliac-data convert --from``.
CONVERTERS: Registry[SourceConverter] = Registry(
    "source format", error=ConversionError, group="rliac.converters"
)
CONVERTERS.lazy("ensta", "rliac_data.converters.ensta")
CONVERTERS.lazy("washington", "rliac_data.converters.washington")
CONVERTERS.lazy("ciptadi", "rliac_data.converters.ciptadi")
CONVERTERS.lazy("rliac-folder", "rliac_data.converters.rliac_folder")

#: Native writers of ``rliac-data synth --format``; ``mcap`` (the unified schema) is the
#: generator's own writer, no format's.
WRITERS: Registry[NativeWriter] = Registry("format", error=DatasetError, group="rliac.writers")
WRITERS.lazy("mcap", "rliac_data.synth.mcap:write")
WRITERS.lazy("ensta-rosbag", "rliac_data.converters.ensta.write:write")
WRITERS.lazy("washington-v1", "rliac_data.converters.washington.write_v1:write")
WRITERS.lazy("washington-v2", "rliac_data.converters.washington.write_v2:write")
WRITERS.lazy("ciptadi", "rliac_data.converters.ciptadi.write:write")
WRITERS.lazy("rliac-folder", "rliac_data.converters.rliac_folder.write:write")

#: Folder formats of ``rliac-data export --format``.
EXPORTERS: Registry[Exporter] = Registry(
    "export format", error=DatasetError, group="rliac.exporters"
)
EXPORTERS.lazy("png", "rliac_data.converters.png.write:export")
EXPORTERS.lazy("rliac-folder", "rliac_data.converters.rliac_folder.write:export")


def write_native(
    format: str,
    building: Any,
    out: Path,
    *,
    force: bool = False,
    quiet: bool = False,
    **options: Any,
) -> NativeOutput:
    """Write a generated building in native format ``format`` (what ``rliac-data synth`` does).

    Args:
        format: a :data:`WRITERS` name (``mcap``, ``ensta-rosbag``, ``washington-v1``, ...).
        building: a generated building (:func:`rliac_data.synth.generate`).
        out: the output file or folder (see the format's writer).
        force: replace an existing output.
        quiet: no progress bar.
        **options: the format's own options (``compression``, ``normalised_depth``, ...);
            a writer ignores those of other formats.

    Returns:
        Where the output is, the name each generated frame gets once converted,
        and the eval split under those names.

    Beside a native format (all but ``mcap``, where the generator is the
    source and writes its truth into the file itself), the building's exact
    ground truth goes into an annotation file
    (:func:`rliac_data.annotations.truth.sidecar_path`, e.g.
    ``ensta.bag.annotations.json``) under the converted frame names, with the
    eval split: the same door a person's annotations take
    (``rliac-data annotations commit``). No converter reads it.

    Raises:
        DatasetError: unknown format, existing output without ``force``, bad option.
    """
    from rliac_data.annotations.truth import TruthRecorder

    writer = WRITERS.get(format)
    if format == "mcap":
        return writer(building, Path(out), force=force, quiet=quiet, **options)
    recorder = TruthRecorder(building)
    output = writer(recorder, Path(out), force=force, quiet=quiet, **options)
    recorder.save(output)
    return output


def export(
    dataset: Path | Sequence[Path],
    out: Path,
    *,
    format: str = "png",
    force: bool = False,
    quiet: bool = False,
) -> ExportSummary:
    """Write the frames of a unified dataset (or base + layers) into folder ``out``.

    Args:
        dataset: the ``.mcap`` file, or several opened as one (base + layers).
        out: output folder, replaced atomically.
        format: an :data:`EXPORTERS` name (``png`` or ``rliac-folder``).
        force: replace an existing non-empty folder.
        quiet: no progress bar.

    Raises:
        DatasetError: unknown format, non-empty ``out`` without ``force``, unreadable dataset.
    """
    from rliac_data.converters._common import check_output
    from rliac_data.mcap.reader import open_dataset

    exporter = EXPORTERS.get(format)
    check_output(Path(out), force=force)  # before the dataset is read
    with open_dataset(dataset) as ds:
        return exporter(ds, Path(out), force=force, quiet=quiet)


__all__ = [
    "CONVERTERS",
    "EXPORTERS",
    "WRITERS",
    "ConversionSummary",
    "ConvertOptions",
    "ExportSummary",
    "Exporter",
    "NativeWriter",
    "Skipped",
    "SourceConverter",
    "SourceInfo",
    "export",
    "read_eval_split",
    "write_native",
]
