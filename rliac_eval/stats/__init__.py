"""Statistics of the benchmark's verdicts: frame bootstrap, DeLong, Holm, tests over seeds.

- :mod:`~rliac_eval.stats.bootstrap`: the paired frame bootstrap of the
  saliency and box figures (intervals, differences, p-values), the unit
  of the leaderboard's intervals and tests;
- :mod:`~rliac_eval.stats.delong`: DeLong's test of correlated AUCs (its
  check on independent units);
- :mod:`~rliac_eval.stats.multiple`: Holm's correction over one table, and a tested pair of it;
- :mod:`~rliac_eval.stats.seeds`: exact permutation tests over seeds.
"""

from __future__ import annotations

from rliac_eval.stats.bootstrap import (
    BOOTSTRAP_METHOD,
    DEFAULT_LEVEL,
    DEFAULT_RESAMPLES,
    DEFAULT_SEED,
    Difference,
    FrameBootstrap,
    FrameSample,
    Interval,
    boxes_sample,
    frame_bootstrap,
    resample_weights,
    saliency_sample,
)
from rliac_eval.stats.delong import DeLongTest, delong_covariance, delong_test
from rliac_eval.stats.multiple import ALPHA, PairTest, holm
from rliac_eval.stats.records import frames_of, with_frame_statistics
from rliac_eval.stats.seeds import SeedTest, permutation_test, sign_flip_test, smallest_p

__all__ = [
    "ALPHA",
    "BOOTSTRAP_METHOD",
    "DEFAULT_LEVEL",
    "DEFAULT_RESAMPLES",
    "DEFAULT_SEED",
    "DeLongTest",
    "Difference",
    "FrameBootstrap",
    "FrameSample",
    "Interval",
    "PairTest",
    "SeedTest",
    "boxes_sample",
    "delong_covariance",
    "delong_test",
    "frame_bootstrap",
    "frames_of",
    "holm",
    "permutation_test",
    "resample_weights",
    "saliency_sample",
    "sign_flip_test",
    "smallest_p",
    "with_frame_statistics",
]
