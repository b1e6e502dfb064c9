"""Mean, standard deviation and a 95 % confidence interval of a metric over runs.

The interval is Student's t: ``mean +/- t_{0.975, n-1} * std / sqrt(n)`` with
the sample standard deviation (``ddof=1``). It assumes the runs are
independent draws (one seed each) of a roughly normal metric; with 5-10 runs
that is the usual reporting choice and, unlike a bootstrap, it does not
collapse to a zero-width interval on tiny samples. One run has no spread over
seeds: ``std`` is NaN, and so is the interval unless the run's results file
carries an interval over its frames (the paired frame bootstrap of
:mod:`rliac_eval.stats`), which :attr:`Summary.ci_method` then names.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

#: Confidence level of :attr:`Summary.ci_low` / :attr:`Summary.ci_high`.
CONFIDENCE = 0.95
#: How the interval over seeds is computed (shown in tables and the CSV).
CI_METHOD = "t"
#: How an interval over the frames of one run is computed.
FRAME_CI_METHOD = "frame bootstrap"


@dataclass(frozen=True)
class Summary:
    """One metric over ``n`` runs.

    Attributes:
        mean: sample mean.
        std: sample standard deviation (ddof=1); NaN for one run.
        n: number of runs.
        ci_low, ci_high: the 95 % t interval of the mean; for one run, the
            interval over its frames when its file has one, else NaN.
        ci_method: what the interval is (:data:`CI_METHOD` over seeds,
            :data:`FRAME_CI_METHOD` over frames).
    """

    mean: float
    std: float
    n: int
    ci_low: float = math.nan
    ci_high: float = math.nan
    ci_method: str = CI_METHOD

    @property
    def half_width(self) -> float:
        """Half the width of the confidence interval (NaN for one run)."""
        return (self.ci_high - self.ci_low) / 2.0


def t_interval(mean: float, std: float, n: int, confidence: float = CONFIDENCE) -> Summary:
    """The summary of ``n`` runs of given sample mean and std, with its t interval."""
    # scipy.special's inverse Student t CDF: scipy.stats takes seconds to import
    from scipy.special import stdtrit

    if n < 2 or not math.isfinite(std):
        return Summary(mean, math.nan, n)
    half = float(stdtrit(n - 1, 0.5 + confidence / 2.0)) * std / math.sqrt(n)
    return Summary(mean, std, n, mean - half, mean + half)


def summarize(values: Iterable[float]) -> Summary:
    """Mean, std and t interval of the finite ``values`` (NaN and None dropped).

    All values missing gives a NaN mean with ``n = 0``.
    """
    arr = np.asarray([v for v in values if v is not None], dtype=float)
    arr = arr[np.isfinite(arr)]
    if arr.size == 0:
        return Summary(math.nan, math.nan, 0)
    std = float(arr.std(ddof=1)) if arr.size > 1 else math.nan
    return t_interval(float(arr.mean()), std, int(arr.size))


def pool(
    groups: Sequence[tuple[float, float, int]], *, ddof: int = 0, interval: bool = True
) -> Summary:
    """Combine groups already summarised as (mean, std, n) into one summary.

    Exactly the mean and sample std (ddof=1) of all the groups' runs put
    together. Used for results files that each hold the mean and std of
    several runs (the exploration's, whose std is numpy's default, the
    population std: ``ddof=0``).

    Args:
        groups: (mean, std, n) of each group; a group of one run may have a NaN std.
        ddof: delta degrees of freedom of the groups' stds.
        interval: compute the t interval (False: mean, std and n only, for curves).
    """
    kept = [(m, s, n) for m, s, n in groups if n > 0 and math.isfinite(m)]
    total = sum(n for _, _, n in kept)
    if total == 0:
        return Summary(math.nan, math.nan, 0)
    mean = sum(m * n for m, _, n in kept) / total
    if total < 2:
        return Summary(mean, math.nan, total)
    if any(n > 1 and not math.isfinite(s) for _, s, n in kept):
        return Summary(mean, math.nan, total)
    within = sum((n - ddof) * s * s for _, s, n in kept if n > 1)
    between = sum(n * (m - mean) ** 2 for m, _, n in kept)
    std = math.sqrt((within + between) / (total - 1))
    return t_interval(mean, std, total) if interval else Summary(mean, std, total)


__all__ = [
    "CI_METHOD",
    "CONFIDENCE",
    "FRAME_CI_METHOD",
    "Summary",
    "pool",
    "summarize",
    "t_interval",
]
