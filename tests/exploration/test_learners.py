"""Learners in the loop: the ISL forest's cached held-out predictions change no result."""

from __future__ import annotations

from typing import Any

import numpy as np

from rliac_eval.exploration.learners import LearnerSpec
from rliac_eval.exploration.simulator import SimulationConfig, simulate


class Plain:
    """The same forest seen only through partial_fit / predict_proba (no cached rows)."""

    def __init__(self, forest: Any) -> None:
        self.forest = forest

    def partial_fit(self, x: np.ndarray, y: np.ndarray) -> Plain:
        self.forest.partial_fit(x, y)
        return self

    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(self.forest.predict_proba(x))


def test_isl_runs_equal_with_and_without_cached_rows(env, pixels) -> None:  # type: ignore[no-untyped-def]
    spec = LearnerSpec("isl", {"n_trees": 6, "trees_per_update": 2})
    config = SimulationConfig("rliac", seed=3, steps=25, samples_per_frame=30)
    cached = spec.build(0)
    assert callable(cached.cached_rows)  # type: ignore[attr-defined]
    a = simulate(env, pixels, cached, config)
    b = simulate(env, pixels, Plain(spec.build(0)), config)
    assert a.records == b.records
    np.testing.assert_array_equal(a.region_scores, b.region_scores)
    assert a.records[-1].error < a.records[0].error  # it learnt something
