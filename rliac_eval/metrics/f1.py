"""The meta-learner's error of a frame: Err = 1 - F1(O, E) (PAPER.md section 7).

O are the observed labels of a frame's pixels (True = salient), E the
estimates at the same pixels (saliency >= 0.5): both boolean, observed first.

Where O holds no salient pixel, F1 is not defined by the paper. By default
such a frame scores F1 = 1 when nothing is estimated salient (an error of 0)
and 0 on any false positive; ``nan_without_positive=True`` follows the
reference code instead (``Evaluation.h``, ``getF1measure``: NaN when
tp + fn = 0), so the frame has no error at all and callers leave it out.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from rliac_data.errors import EvaluationError


def f1_error(
    observed: ArrayLike, estimated: ArrayLike, *, nan_without_positive: bool = False
) -> float:
    """``1 - F1(O, E)`` with F1 = 2tp / (2tp + fp + fn).

    Args:
        observed: O, booleans of any shape (True = salient).
        estimated: E, booleans of the same shape (True = estimated salient).
        nan_without_positive: return NaN when O has no positive (the reference
            code's rule: such a frame has no error).

    Returns:
        The error in [0, 1], or NaN (see ``nan_without_positive``). By
        default, with no positive in O nor in E (nothing to find, nothing
        found) F1 is taken as 1, so the error is 0; an empty pair too.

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
    if nan_without_positive and not o.any():
        return math.nan
    tp = int(np.count_nonzero(o & e))
    wrong = int(np.count_nonzero(o ^ e))  # fp + fn
    if tp == 0 and wrong == 0:
        return 0.0
    return 1.0 - 2.0 * tp / (2.0 * tp + wrong)


__all__ = ["f1_error"]
