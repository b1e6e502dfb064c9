"""rliac_data.converters: one module per source format into the unified MCAP schema.

Each module named in :data:`CONVERTER_MODULES` exposes
``detect(source: Path) -> str | None`` (a one-line description of what it
recognised, or None) and ``convert(source: Path, writer: DatasetWriter,
options: ConvertOptions) -> ConversionSummary``, and optionally
``probe(source: Path, options: ConvertOptions) -> SourceInfo`` (what the
writer needs before the first frame: camera, dataset name, pose source).
``detect.run_conversion`` opens the :class:`DatasetWriter` from the probe and
hands it to ``convert``.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from rliac_data.errors import ConversionError

#: ``--from`` name -> module implementing it (imported on demand).
CONVERTER_MODULES: dict[str, str] = {
    "ensta": "rliac_data.converters.rosbag",
    "washington": "rliac_data.converters.washington",
    "ciptadi": "rliac_data.converters.ciptadi",
    "rliac-folder": "rliac_data.converters.rliac_folder",
}


def converter_module(name: str) -> ModuleType:
    """The module converting source format ``name``."""
    try:
        return importlib.import_module(CONVERTER_MODULES[name])
    except KeyError:
        known = ", ".join(sorted(CONVERTER_MODULES))
        msg = f"Unknown source format {name!r}; expected one of: {known}"
        raise ConversionError(msg) from None


__all__ = ["CONVERTER_MODULES", "converter_module"]
