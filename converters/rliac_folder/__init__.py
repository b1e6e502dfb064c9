"""The reference program's folder layout: converter (``--from rliac-folder``) and one writer.

:mod:`.read` converts a folder, :mod:`.write` writes one, both for
``rliac-data synth --format rliac-folder`` (a generated building) and for
``rliac-data export --format rliac-folder`` (a unified dataset); :mod:`.files`
holds the file names and ``rliac_frames.txt`` both sides share.
"""

from __future__ import annotations

from rliac_data.converters.rliac_folder.read import convert, detect, load_profile, probe

__all__ = ["convert", "detect", "load_profile", "probe"]
