"""Feature extractors of ISL by name: ``make3d`` (hand-crafted) and ``cnn`` (torch).

The ``cnn`` module imports torch only when an extractor is built.
"""

from __future__ import annotations

from rliac_eval.isl.features import cnn, make3d
from rliac_eval.isl.features.base import FEATURES, FeatureExtractor, FeatureMap, get_features

del cnn, make3d

__all__ = ["FEATURES", "FeatureExtractor", "FeatureMap", "get_features"]
