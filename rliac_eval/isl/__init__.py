"""ISL: incremental saliency learning from the depth segmentation (PAPER.md sections 2-4).

The saliency methods ``isl`` and ``cam`` live in :mod:`rliac_eval.isl.methods`
(named in ``rliac_eval.methods.METHODS``); the names below load on first
use, so the import stays light (no OpenCV, scikit-learn or torch until needed).
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "FeatureExtractor": "rliac_eval.isl.features",
    "FeatureMap": "rliac_eval.isl.features",
    "FEATURES": "rliac_eval.isl.features",
    "get_features": "rliac_eval.isl.features",
    "OnlineForest": "rliac_eval.isl.forest",
    "IncrementalSaliencyLearner": "rliac_eval.isl.learner",
    "ModelFileError": "rliac_eval.isl.learner",
    "Superpixels": "rliac_eval.isl.superpixels",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'rliac_eval.isl' has no attribute {name!r}")


__all__ = [
    "FEATURES",
    "FeatureExtractor",
    "FeatureMap",
    "IncrementalSaliencyLearner",
    "ModelFileError",
    "OnlineForest",
    "Superpixels",
    "get_features",
]
