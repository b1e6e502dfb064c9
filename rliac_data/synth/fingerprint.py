"""Identity of the generator's code, for caches of generated buildings.

``GENERATOR_VERSION`` seeds the generator's random streams and is bumped by
hand; an edit of the rendering, the looks or the plans can change every
pixel without it. A cache of generated files is therefore keyed on the
source of every module of the ``rliac_data.synth`` package as well.
"""

from __future__ import annotations

import functools
import hashlib

from rliac_data.files import code_hash
from rliac_data.synth.building import GENERATOR_VERSION


@functools.lru_cache(maxsize=1)
def generator_fingerprint() -> str:
    """sha256 (hex) of ``GENERATOR_VERSION`` and the source of every ``rliac_data.synth`` module."""
    package = __name__.rpartition(".")[0]  # rliac_data.synth
    text = f"generator {GENERATOR_VERSION} {code_hash(package)}"
    return hashlib.sha256(text.encode()).hexdigest()


__all__ = ["generator_fingerprint"]
