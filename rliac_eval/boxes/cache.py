"""Per-frame cache of generated proposals, keyed by everything that made them.

Re-ranking with a new map must not rerun EdgeBoxes, and nothing stale may be
reused. A cached entry is keyed by the generator's name, version and every
parameter, the source code of the modules that compute it, the OpenCV and
rliac versions, the frame's name and stamp, and the content hashes of the
files its inputs (rgb, depth, SegBoxes, a model file) come from;
the content hash covers every message of a file, so a changed recording or
layer gets new keys. Entries are ``.npz`` files written atomically (so
parallel workers never read half a file) and hold their key material, which
is compared on reading.

The default folder is ``$XDG_CACHE_HOME/rliac/proposals`` (``~/.cache/...``).
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data import __version__
from rliac_data.files import atomic_path, code_hash
from rliac_eval.boxes.generators import ProposalGenerator, Proposals


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/rliac/proposals``, or ``~/.cache/rliac/proposals``."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "rliac" / "proposals"


def key_material(
    generator: ProposalGenerator, frame_name: str, stamp_ns: int, inputs: Mapping[str, str]
) -> dict[str, Any]:
    """Everything that made a frame's proposals (JSON-ready).

    Args:
        generator: the generator with its parameters.
        frame_name, stamp_ns: the frame.
        inputs: input topic -> content hash of the file it was read from.
    """
    import cv2

    return {
        "generator": generator.name,
        "generator_version": generator.version,
        "code": code_hash(type(generator).__module__, *generator.code_modules),
        "params": generator.get_params(),
        "opencv": cv2.__version__,
        "rliac": __version__,
        "frame": frame_name,
        "stamp_ns": int(stamp_ns),
        "inputs": dict(sorted(inputs.items())),
    }


class ProposalCache:
    """Proposals on disk, one file per generator x frame x inputs.

    Args:
        root: cache folder (created on the first write).

    Attributes:
        hits, misses: look-ups answered from disk, and not.
    """

    def __init__(self, root: str | os.PathLike[str]) -> None:
        self.root = Path(root)
        self.hits = 0
        self.misses = 0

    @staticmethod
    def key(material: Mapping[str, Any]) -> str:
        """sha256 of the canonical JSON of the key material."""
        text = json.dumps(material, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def path(self, material: Mapping[str, Any]) -> Path:
        """Where the entry of ``material`` lives."""
        key = self.key(material)
        return self.root / str(material["generator"]) / key[:2] / f"{key}.npz"

    def get(self, material: Mapping[str, Any]) -> Proposals | None:
        """The cached proposals of ``material``, or None (missing, unreadable or not the same key)."""
        path = self.path(material)
        try:
            with np.load(path, allow_pickle=False) as data:
                stored = json.loads(str(data["material"]))
                boxes = data["boxes"]
                scores = data["scores"] if bool(data["has_scores"]) else None
                labels = tuple(str(v) for v in data["labels"]) if bool(data["has_labels"]) else None
        except (OSError, KeyError, ValueError, zipfile.BadZipFile):
            self.misses += 1
            return None
        if stored != json.loads(json.dumps(material, sort_keys=True)):
            self.misses += 1
            return None
        self.hits += 1
        return Proposals(boxes, scores, labels)

    def put(self, material: Mapping[str, Any], proposals: Proposals) -> Path:
        """Store ``proposals`` under ``material`` (atomically: temporary file, then rename)."""
        path = self.path(material)
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path, suffix=".npz") as tmp:
            np.savez(
                tmp,
                material=np.array(json.dumps(material, sort_keys=True)),
                boxes=proposals.boxes,
                scores=proposals.scores if proposals.scores is not None else np.zeros(0),
                has_scores=np.array(proposals.scores is not None),
                labels=np.array(proposals.labels or (), dtype=str),
                has_labels=np.array(proposals.labels is not None),
            )
        return path


__all__ = ["ProposalCache", "default_cache_dir", "key_material"]
