"""ISL and CAM as registered saliency methods ("isl", "cam").

:mod:`rliac_eval.methods` names them lazily (``METHODS.lazy``), so this
module and its heavy dependencies load on first use, e.g.
``get_method("isl", model="isl.npz")`` or ``rliac-eval predict DATASET -m cam
-p weights=\\"cam.pt\\"``. Both load their model lazily on the first
prediction (and again in each worker process), so they pickle cheaply.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rliac_data.frame import Frame
from rliac_eval.methods.registry import SaliencyMethod


class IslMethod(SaliencyMethod):
    """A trained ISL model (``rliac-eval isl ... --save MODEL``) predicting from RGB.

    Args:
        model: the ``.npz`` model file.
        weights: CNN weights file, when the model uses CNN features and the
            file has moved since training.
    """

    name = "isl"
    fields = ("rgb",)

    def __init__(self, model: str, weights: str | None = None) -> None:
        self.model = model
        self.weights = weights
        self._learner: Any = None

    def __getstate__(self) -> dict[str, Any]:
        return {"model": self.model, "weights": self.weights, "_learner": None}

    def learner(self) -> Any:
        """The loaded :class:`~rliac_eval.isl.learner.IncrementalSaliencyLearner`."""
        if self._learner is None:
            from rliac_eval.isl.learner import IncrementalSaliencyLearner

            overrides = {} if self.weights is None else {"weights": self.weights}
            self._learner = IncrementalSaliencyLearner.load(self.model, feature_overrides=overrides)
        return self._learner

    def predict(self, frame: Frame) -> np.ndarray:
        """HxW float32 saliency in [0, 1]."""
        return np.asarray(self.learner().predict(frame), dtype=np.float32)


class CamMethod(SaliencyMethod):
    """Class activation maps of GoogLeNet-CAM, absent classes zeroed, superpixel upsampling.

    Args:
        weights: local GoogLeNet-CAM state_dict file (required; never downloaded).
        classes: text file of the ImageNet class indices present in the
            dataset (one per line); None enables all 1000 classes.
    """

    name = "cam"
    fields = ("rgb",)

    def __init__(self, weights: str, classes: str | None = None) -> None:
        self.weights = weights
        self.classes = classes
        self._cam: Any = None

    def __getstate__(self) -> dict[str, Any]:
        return {"weights": self.weights, "classes": self.classes, "_cam": None}

    def predict(self, frame: Frame) -> np.ndarray:
        """HxW float32 saliency in [0, 1]."""
        if self._cam is None:
            from rliac_eval.isl.cam import ClassActivationSaliency

            self._cam = ClassActivationSaliency(weights=self.weights, classes=self.classes)
        return np.asarray(self._cam.predict(frame.rgb), dtype=np.float32)


__all__ = ["CamMethod", "IslMethod"]
