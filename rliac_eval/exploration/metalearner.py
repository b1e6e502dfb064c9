"""Meta-learner: per-region error history and learning progress (PAPER.md 7).

Paper: LP_i(n) = (2/pi) |atan(-beta)|, beta the least-squares slope of the
error over the last ``tau`` = 10 samples of region i (x = sample index);
regions with fewer than 3 samples get a very high progress (R-MAX-like).

Reference code (``variant="reference"``): the history starts with an error of
1, is smoothed by a running mean over ``smooth`` samples, and LP = -100 x the
slope of an orthogonal (total least squares) line fit over the last
``window`` = 15 smoothed samples (at most 100 points), 100 below 3 samples
(real ones: the initial 1 does not count, as in the paper variant).
"""

from __future__ import annotations

import math

import numpy as np

from rliac_data.errors import EvaluationError

#: Progress of a region with fewer than ``min_samples`` samples (paper), >= any LP.
RMAX_PROGRESS = 1.0
#: The same for the reference code.
REFERENCE_RMAX_PROGRESS = 100.0


def least_squares_slope(y: np.ndarray) -> float:
    """Ordinary least-squares slope of ``y`` against its index 0..n-1."""
    y = np.asarray(y, dtype=np.float64)
    n = y.size
    if n < 2:
        return 0.0
    x = np.arange(n, dtype=np.float64) - (n - 1) / 2.0
    return float(x @ (y - y.mean()) / (x @ x))


def orthogonal_slope(y: np.ndarray) -> float:
    """Slope of the orthogonal (total least squares) line through (index, y).

    Vertical lines have slope +-inf; fewer than 2 points give 0.
    """
    y = np.asarray(y, dtype=np.float64)
    if y.size < 2:
        return 0.0
    pts = np.stack([np.arange(y.size, dtype=np.float64), y], axis=1)
    pts -= pts.mean(axis=0)
    # The principal direction of the centred points is the fitted line.
    _, _, vt = np.linalg.svd(pts, full_matrices=False)
    dx, dy = vt[0]
    if dx == 0.0:
        return math.copysign(math.inf, dy)
    return float(dy / dx)


def learning_progress(errors: np.ndarray, tau: int = 10) -> float:
    """(2/pi) |atan(-beta)| with beta the least-squares slope of the last ``tau`` errors."""
    beta = least_squares_slope(np.asarray(errors)[-tau:])
    return 2.0 / math.pi * abs(math.atan(-beta))


class MetaLearner:
    """Error history and learning progress of every region.

    Args:
        n_regions: number of regions (indices 0..n-1).
        variant: ``"paper"`` or ``"reference"`` (see the module docstring).
        tau: regression window of the paper variant (samples).
        min_samples: below this many samples a region gets the R-MAX progress.
        window: regression window of the reference variant (smoothed samples).
        max_points: cap on the regression points of the reference variant.
        smooth: running-mean length of the reference variant (samples).

    Attributes:
        history_: per region, the list of errors (1 - F1) in arrival order.
    """

    def __init__(
        self,
        n_regions: int,
        *,
        variant: str = "paper",
        tau: int = 10,
        min_samples: int = 3,
        window: int = 15,
        max_points: int = 100,
        smooth: int = 1,
    ) -> None:
        if variant not in ("paper", "reference"):
            msg = f"Expected variant 'paper' or 'reference', but got {variant!r}"
            raise EvaluationError(msg)
        if n_regions < 1 or tau < 2 or window < 2 or smooth < 1:
            msg = f"Expected n_regions >= 1, tau >= 2, window >= 2, smooth >= 1, got {n_regions}, {tau}, {window}, {smooth}"
            raise EvaluationError(msg)
        self.n_regions = n_regions
        self.variant = variant
        self.tau = tau
        self.min_samples = min_samples
        self.window = window
        self.max_points = max_points
        self.smooth = smooth
        self.reset()

    def reset(self) -> MetaLearner:
        """Forget every sample."""
        start = [1.0] if self.variant == "reference" else []
        self.history_: list[list[float]] = [list(start) for _ in range(self.n_regions)]
        self._smoothed: list[list[float]] = [list(start) for _ in range(self.n_regions)]
        rmax = RMAX_PROGRESS if self.variant == "paper" else REFERENCE_RMAX_PROGRESS
        self.progress_ = np.full(self.n_regions, rmax)
        return self

    def n_samples(self, region: int) -> int:
        """Samples observed in ``region`` (the reference's initial 1 excluded)."""
        return len(self.history_[region]) - (self.variant == "reference")

    def update(self, region: int, error: float) -> float:
        """Add the error (1 - F1) of a new frame of ``region``; return its new progress."""
        if not 0 <= region < self.n_regions:
            msg = f"Expected a region index in [0, {self.n_regions}), but got {region}"
            raise EvaluationError(msg)
        hist = self.history_[region]
        if not math.isfinite(error):
            # The reference code repeats the last error when a frame has no label.
            error = hist[-1] if hist else 1.0
        hist.append(float(error))
        if self.variant == "paper":
            lp = (
                RMAX_PROGRESS
                if len(hist) < self.min_samples
                else learning_progress(np.asarray(hist), self.tau)
            )
        else:
            smoothed = self._smoothed[region]
            smoothed.append(float(np.mean(hist[-self.smooth :])))
            # The seeded initial error is no sample: R-MAX until min_samples real ones.
            if self.n_samples(region) < self.min_samples:
                lp = REFERENCE_RMAX_PROGRESS
            else:
                pts = np.asarray(smoothed[-self.window :])[-self.max_points :]
                lp = -100.0 * orthogonal_slope(pts)
        self.progress_[region] = lp
        return lp

    def progress(self) -> np.ndarray:
        """Last learning progress of every region (the RL reward), copy."""
        return self.progress_.copy()


__all__ = [
    "REFERENCE_RMAX_PROGRESS",
    "RMAX_PROGRESS",
    "MetaLearner",
    "learning_progress",
    "least_squares_slope",
    "orthogonal_slope",
]
