"""ISL: incremental saliency learning from the depth segmentation (PAPER.md sections 2-4).

Importing this package registers the saliency methods ``isl`` and ``cam``
(:mod:`rliac_eval.isl.methods`); the other names load on first use, so the
import stays light (no OpenCV, scikit-learn or torch until needed).
"""

from __future__ import annotations

import importlib
from typing import Any

from rliac_eval.isl import methods

_LAZY = {
    "FeatureExtractor": "rliac_eval.isl.features",
    "FeatureMap": "rliac_eval.isl.features",
    "available_features": "rliac_eval.isl.features",
    "get_features": "rliac_eval.isl.features",
    "OnlineForest": "rliac_eval.isl.forest",
    "IncrementalSaliencyLearner": "rliac_eval.isl.learner",
    "ModelFileError": "rliac_eval.isl.learner",
    "f1_error": "rliac_eval.isl.learner",
    "Superpixels": "rliac_eval.isl.superpixels",
}

del methods


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'rliac_eval.isl' has no attribute {name!r}")


__all__ = [
    "FeatureExtractor",
    "FeatureMap",
    "IncrementalSaliencyLearner",
    "ModelFileError",
    "OnlineForest",
    "Superpixels",
    "available_features",
    "f1_error",
    "get_features",
]
