"""Registry of saliency methods by name.

A method is a class with hyperparameters in ``__init__`` (sklearn style) and
``predict(frame) -> HxW`` map (float32 in [0, 1] or uint8 0..255). Register
one without touching the CLI::

    from rliac_eval.methods import METHODS, SaliencyMethod

    @METHODS.register("mine")
    class Mine(SaliencyMethod):
        fields = ("rgb",)
        def predict(self, frame): ...
"""

from __future__ import annotations

import inspect
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_data.frame import Frame
from rliac_data.registry import Registry


class SaliencyMethod(ABC):
    """A saliency method: frame in, HxW map out.

    Class attributes:
        name: registry name (set by ``METHODS.register``).
        fields: frame fields ``predict`` reads (``rgb``, ``depth_mm``,
            ``segmentation``, ...), so readers decode only those.
    """

    name: ClassVar[str] = ""
    fields: ClassVar[tuple[str, ...]] = ("rgb",)

    @abstractmethod
    def predict(self, frame: Frame) -> np.ndarray:
        """Saliency map of ``frame``: HxW float32 in [0, 1] or uint8, same size as the frame."""

    @classmethod
    def for_dataset(cls, dataset: Any, **params: Any) -> SaliencyMethod:
        """An instance for ``dataset`` (a reader Dataset); override to read e.g. its camera."""
        del dataset
        return cls.create(**params)

    @classmethod
    def create(cls, **params: Any) -> SaliencyMethod:
        """``cls(**params)``, with unknown parameter names reported as an EvaluationError."""
        try:
            inspect.signature(cls).bind(**params)
        except TypeError as err:
            accepted = [p for p in inspect.signature(cls).parameters if not p.startswith("_")]
            msg = (
                f"method {cls.name or cls.__name__}: {err}; "
                f"its parameters are: {', '.join(accepted) or 'none'}"
            )
            raise EvaluationError(msg) from None
        return cls(**params)

    def get_params(self) -> dict[str, Any]:
        """Hyperparameters (the ``__init__`` arguments) by name, for provenance."""
        names = [
            p
            for p in inspect.signature(type(self).__init__).parameters
            if p != "self" and not p.startswith("_")
        ]
        return {p: getattr(self, p) for p in names if hasattr(self, p)}


#: Saliency methods by name.
METHODS: Registry[type[SaliencyMethod]] = Registry(
    "saliency method", error=EvaluationError, group="rliac.methods"
)


def get_method(name: str, **params: Any) -> SaliencyMethod:
    """A new instance of the method registered as ``name``, with ``params``."""
    return METHODS.get(name).create(**params)


def ready_methods() -> tuple[str, ...]:
    """Methods that run with no parameter at all (no model or weights file), sorted.

    The ``--builtin all`` of ``rliac-eval saliency`` and the maps ``rliac-eval
    boxes`` runs on the fly; a plug-in whose ``__init__`` needs nothing joins them.
    """
    return tuple(n for n in METHODS.names() if _needs_nothing(METHODS.get(n)))


def _needs_nothing(cls: type) -> bool:
    params = inspect.signature(cls).parameters.values()
    variadic = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
    return all(p.default is not p.empty or p.kind in variadic for p in params)


def as_unit_float(smap: np.ndarray) -> np.ndarray:
    """Min-max normalise a real-valued map to float32 [0, 1] (zeros if constant)."""
    smap = np.asarray(smap, dtype=np.float32)
    lo, hi = float(smap.min()), float(smap.max())
    if not hi > lo:
        return np.zeros_like(smap)
    return np.clip((smap - lo) / (hi - lo), 0.0, 1.0)


__all__ = ["METHODS", "SaliencyMethod", "as_unit_float", "get_method", "ready_methods"]
