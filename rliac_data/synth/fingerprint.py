"""Identity of the generator's code, for caches of generated buildings.

``GENERATOR_VERSION`` seeds the generator's random streams and is bumped by
hand; an edit of the rendering, the looks or the plans can change every
pixel without it. A cache of generated files is therefore keyed on the
source of the whole ``rliac_data.synth`` package as well.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

from rliac_data.synth.building import GENERATOR_VERSION


@functools.lru_cache(maxsize=1)
def generator_fingerprint() -> str:
    """sha256 (hex) of ``GENERATOR_VERSION`` and every source file of ``rliac_data.synth``."""
    digest = hashlib.sha256(f"generator {GENERATOR_VERSION}\n".encode())
    for path in sorted(Path(__file__).parent.rglob("*.py")):
        digest.update(path.relative_to(Path(__file__).parent).as_posix().encode() + b"\0")
        digest.update(path.read_bytes())
    return digest.hexdigest()


__all__ = ["generator_fingerprint"]
