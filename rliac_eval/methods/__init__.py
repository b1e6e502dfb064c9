"""Saliency methods by name: built-in baselines and the registry.

Importing this package registers the built-ins ``bms``, ``spectral``,
``finegrained`` and ``segmentation``, and the learnt methods ``isl`` and
``cam`` (whose heavy dependencies load only when one is built).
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

# last: the ISL/CAM module registers itself through the registry imported above
from rliac_eval.isl import methods as _isl_methods  # noqa: E402

del bms, opencv, segmentation_method, _isl_methods

__all__ = [
    "BUILTIN_METHODS",
    "SaliencyMethod",
    "available_methods",
    "get_method",
    "method_class",
    "register_method",
]
