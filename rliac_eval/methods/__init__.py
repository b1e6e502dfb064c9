"""Saliency methods by name: built-in baselines and the registry.

Importing this package registers the built-ins ``bms``, ``spectral``,
``finegrained`` and ``segmentation``, and names the learnt methods ``isl``
and ``cam``, which load (with their heavy dependencies) on first use.
:func:`ready_methods` names those that run with no parameter (no model or
weights file). Installed distributions add methods as ``rliac.methods``
entry points (docs/plugins.md).
"""

from __future__ import annotations

from rliac_eval.methods import bms, opencv, segmentation_method
from rliac_eval.methods.registry import METHODS, SaliencyMethod, get_method, ready_methods

METHODS.lazy("isl", "rliac_eval.isl.methods:IslMethod")
METHODS.lazy("cam", "rliac_eval.isl.methods:CamMethod")

del bms, opencv, segmentation_method

__all__ = ["METHODS", "SaliencyMethod", "get_method", "ready_methods"]
