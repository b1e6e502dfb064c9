"""Washington RGB-D Scenes v1 and v2: the converter (``--from washington``) and native writers.

:mod:`.read` converts both releases, :mod:`.write_v1` and :mod:`.write_v2`
lay a generated building out as each release does, :mod:`.scenes` holds the
facts of the release they share, ``profile.toml`` its conventions.
"""

from __future__ import annotations

from rliac_data.converters.washington.read import convert, detect, load_profile, probe
from rliac_data.converters.washington.scenes import V1_SCENES

__all__ = ["V1_SCENES", "convert", "detect", "load_profile", "probe"]
