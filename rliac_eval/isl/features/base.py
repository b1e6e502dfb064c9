"""The feature-extractor interface of ISL and its registry by name."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_data.registry import Registry


@dataclass(frozen=True, eq=False)
class FeatureMap:
    """Dense features of one image.

    Attributes:
        values: H' x W' x C float32; cell (i, j) covers image pixels
            ``[i*stride, (i+1)*stride) x [j*stride, (j+1)*stride)``.
        stride: image pixels per feature cell along each axis (px).
    """

    values: np.ndarray
    stride: int

    @property
    def shape(self) -> tuple[int, int]:
        """(H', W') in cells."""
        return int(self.values.shape[0]), int(self.values.shape[1])

    @property
    def n_features(self) -> int:
        """C, the number of features per cell."""
        return int(self.values.shape[2])

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Image coordinates (px) of the cell centres: (rows H', cols W')."""
        h, w = self.shape
        half = (self.stride - 1) / 2.0
        return np.arange(h) * self.stride + half, np.arange(w) * self.stride + half


class FeatureExtractor(ABC):
    """Image in, :class:`FeatureMap` out; hyperparameters in ``__init__``."""

    name: ClassVar[str] = ""

    @abstractmethod
    def extract(self, rgb: np.ndarray) -> FeatureMap:
        """Features of an HxWx3 uint8 RGB image."""

    def get_params(self) -> dict[str, Any]:
        """Hyperparameters by name (saved with a model so it can be rebuilt)."""
        return {}


def check_rgb(rgb: np.ndarray) -> np.ndarray:
    """``rgb`` if it is HxWx3 uint8, else an :class:`EvaluationError`."""
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        msg = f"Expected an HxWx3 uint8 RGB image, but got {rgb.shape} {rgb.dtype}"
        raise EvaluationError(msg)
    return rgb


#: Feature extractors by name.
FEATURES: Registry[type[FeatureExtractor]] = Registry(
    "feature extractor", error=EvaluationError, group="rliac.features"
)


def get_features(name: str, **params: Any) -> FeatureExtractor:
    """A new extractor registered as ``name`` with ``params``."""
    return FEATURES.get(name)(**params)


__all__ = [
    "FEATURES",
    "FeatureExtractor",
    "FeatureMap",
    "check_rgb",
    "get_features",
]
