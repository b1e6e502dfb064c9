"""The Ciptadi / GIT RGB-D saliency set: the converter (``--from ciptadi``) and native writer.

:mod:`.read` converts the ``RGB/``, ``depth/``, ``GT/`` layout, :mod:`.write`
lays a generated building out in it, ``profile.toml`` holds the camera and
depth conventions.
"""

from __future__ import annotations

from rliac_data.converters.ciptadi.read import convert, detect, load_profile, probe

__all__ = ["convert", "detect", "load_profile", "probe"]
