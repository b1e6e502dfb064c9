"""Saliency methods by name: built-in baselines and the registry.

Importing this package registers the built-ins ``bms``, ``spectral``,
``finegrained`` and ``segmentation``.
"""

from __future__ import annotations

from rliac_eval.methods import bms, opencv, segmentation_method
from rliac_eval.methods.registry import (
    SaliencyMethod,
    available_methods,
    get_method,
    method_class,
    register_method,
)

#: Methods that need no weights (``--builtin`` of ``rliac-eval saliency``).
BUILTIN_METHODS: tuple[str, ...] = ("bms", "spectral", "finegrained", "segmentation")

del bms, opencv, segmentation_method

__all__ = [
    "BUILTIN_METHODS",
    "SaliencyMethod",
    "available_methods",
    "get_method",
    "method_class",
    "register_method",
]
