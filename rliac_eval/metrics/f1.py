"""The meta-learner's error of a frame: Err = 1 - F1(O, E) (PAPER.md section 7).

O are the observed labels of a frame's pixels (True = salient), E the
estimates at the same pixels (saliency >= 0.5): both boolean, observed first.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from rliac_data.errors import EvaluationError


def f1_error(observed: ArrayLike, estimated: ArrayLike) -> float:
    """``1 - F1(O, E)`` with F1 = 2tp / (2tp + fp + fn).

    Args:
        observed: O, booleans of any shape (True = salient).
        estimated: E, booleans of the same shape (True = estimated salient).

    Returns:
        The error in [0, 1]. With no positive in O nor in E (nothing to find,
        nothing found) F1 is taken as 1, so the error is 0; an empty pair too.

    Raises:
        EvaluationError: an input is not boolean, or the shapes differ.
    """
    o = np.asarray(observed)
    e = np.asarray(estimated)
    for name, a in (("observed", o), ("estimated", e)):
        if a.dtype != np.bool_:
            msg = f"Expected boolean `{name}` (binarise saliency with >= 0.5), but got {a.dtype}"
            raise EvaluationError(msg)
    if o.shape != e.shape:
        msg = f"Expected `observed` and `estimated` of one shape, but got {o.shape} and {e.shape}"
        raise EvaluationError(msg)
    tp = int(np.count_nonzero(o & e))
    wrong = int(np.count_nonzero(o ^ e))  # fp + fn
    if tp == 0 and wrong == 0:
        return 0.0
    return 1.0 - 2.0 * tp / (2.0 * tp + wrong)


__all__ = ["f1_error"]
