"""Saliency learners the loop can drive, by name.

The loop works on cached pixel samples (:mod:`rliac_eval.exploration.pixels`),
so a learner only needs ``partial_fit(X, y)`` and ``predict_proba(X)``
(sklearn conventions). Names:

- ``isl``: the incremental random forest of the ISL package (PAPER.md 3),
  when that package is installed;
- ``sgd``: sklearn's logistic SGD (fast; for smoke runs and tests);
- ``nb``: sklearn's Gaussian naive Bayes (fast).

A learner spec is a name plus keyword parameters, so that worker processes
can build their own learner from a picklable description.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_data.registry import Registry
from rliac_eval.exploration.simulator import PixelLearner

_CLASSES = np.array([False, True])


class SklearnPixelLearner:
    """Adapts an sklearn estimator with ``partial_fit(X, y, classes)`` to the loop.

    Args:
        estimator: an unfitted sklearn classifier supporting ``partial_fit``.
    """

    def __init__(self, estimator: Any) -> None:
        self.estimator = estimator
        self.n_samples_ = 0

    def partial_fit(self, x: np.ndarray, y: np.ndarray) -> SklearnPixelLearner:
        """Update the estimator with NxD samples and N boolean labels."""
        self.estimator.partial_fit(x, np.asarray(y, dtype=bool), classes=_CLASSES)
        self.n_samples_ += len(y)
        return self

    def fit(self, x: np.ndarray, y: np.ndarray) -> SklearnPixelLearner:
        """Train the estimator once on a whole dataset (the offline model).

        A dataset of one class goes through ``partial_fit`` with both classes
        named (sklearn's ``fit`` of a linear model refuses a single class).
        """
        y = np.asarray(y, dtype=bool)
        if np.unique(y).size < 2:
            self.estimator.partial_fit(x, y, classes=_CLASSES)
        else:
            self.estimator.fit(x, y)
        self.n_samples_ = len(y)
        return self

    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        """Nx2 probabilities (column 1 = salient)."""
        p = np.asarray(self.estimator.predict_proba(x))
        if p.shape[1] == 1:  # only one class seen so far
            seen = bool(self.estimator.classes_[0])
            return (
                np.column_stack([1.0 - p[:, 0], p[:, 0]])
                if seen
                else np.column_stack([p[:, 0], 1.0 - p[:, 0]])
            )
        return p


def _sgd(seed: int, **params: Any) -> PixelLearner:
    from sklearn.linear_model import SGDClassifier

    kwargs = {"loss": "log_loss", "alpha": 1e-4, "random_state": seed, **params}
    return SklearnPixelLearner(SGDClassifier(**kwargs))


def _nb(seed: int, **params: Any) -> PixelLearner:
    from sklearn.naive_bayes import GaussianNB

    return SklearnPixelLearner(GaussianNB(**params))


def _isl(seed: int, **params: Any) -> PixelLearner:
    try:
        from rliac_eval.isl.forest import OnlineForest
    except ImportError as err:
        msg = f"The ISL learner is not available ({err}); choose another with --learner"
        raise EvaluationError(msg) from err
    return OnlineForest(random_state=seed, **params)


#: Learner builders ``build(seed, **params)`` by name.
LEARNERS: Registry[Callable[..., PixelLearner]] = Registry(
    "learner", error=EvaluationError, group="rliac.learners"
)
LEARNERS.add("isl", _isl)
LEARNERS.add("sgd", _sgd)
LEARNERS.add("nb", _nb)


@dataclass(frozen=True)
class LearnerSpec:
    """A picklable description of a learner: registry name and parameters."""

    name: str = "isl"
    params: Mapping[str, Any] = field(default_factory=dict)

    def build(self, seed: int) -> PixelLearner:
        """A fresh learner seeded with ``seed``."""
        return LEARNERS.get(self.name)(seed, **dict(self.params))


__all__ = ["LEARNERS", "LearnerSpec", "SklearnPixelLearner"]
