"""Saliency methods by name: built-in baselines and the registry.

Importing this package registers the built-ins ``bms``, ``spectral``,
``finegrained`` and ``segmentation``, and names the learnt methods ``isl``
and ``cam``, which load (with their heavy dependencies) on first use.
"""

from __future__ import annotations

from rliac_eval.methods import bms, opencv, segmentation_method
from rliac_eval.methods.registry import METHODS, SaliencyMethod, get_method

#: Methods that need no weights (``--builtin`` of ``rliac-eval saliency``).
BUILTIN_METHODS: tuple[str, ...] = ("bms", "spectral", "finegrained", "segmentation")

METHODS.lazy("isl", "rliac_eval.isl.methods:IslMethod")
METHODS.lazy("cam", "rliac_eval.isl.methods:CamMethod")

del bms, opencv, segmentation_method

__all__ = ["BUILTIN_METHODS", "METHODS", "SaliencyMethod", "get_method"]
