"""Writers of a synthetic building in every native format (``synth --format``).

Each module named in :data:`FORMAT_MODULES` exposes ``write(building, out:
Path, *, force: bool = False, **options) -> Path``: it lays the building out
exactly as the real release of that format does and writes ``manifest.json``
beside it with the ground truth the generator used.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from rliac_data.errors import DatasetError

#: ``--format`` name -> module implementing it (imported on demand).
FORMAT_MODULES: dict[str, str] = {
    "mcap": "rliac_data.synth.formats.mcap",
    "ensta-rosbag": "rliac_data.synth.formats.ensta_rosbag",
    "washington-v1": "rliac_data.synth.formats.washington_v1",
    "washington-v2": "rliac_data.synth.formats.washington_v2",
    "ciptadi": "rliac_data.synth.formats.ciptadi",
    "rliac-folder": "rliac_data.synth.formats.rliac_folder",
}


def format_module(name: str) -> ModuleType:
    """The module writing native format ``name``."""
    try:
        return importlib.import_module(FORMAT_MODULES[name])
    except KeyError:
        known = ", ".join(sorted(FORMAT_MODULES))
        msg = f"Unknown format {name!r}; expected one of: {known}"
        raise DatasetError(msg) from None


__all__ = ["FORMAT_MODULES", "format_module"]
