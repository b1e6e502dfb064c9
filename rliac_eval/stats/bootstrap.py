"""Paired frame bootstrap of the benchmark's figures: intervals, differences, p-values.

The resampling unit is the frame: pixels of one frame share the scene, the
light and the method's errors, so they are not independent draws, while
frames are (to a first approximation) draws of the scenes a method will
meet. A resample draws ``n`` frames with replacement; its figure is
computed from the weighted sum of the frames' additive state (a frame drawn
twice counts twice): for saliency the per-frame confusion histograms
(:class:`~rliac_eval.metrics.frames.FrameCounts`), for boxes the per-frame
detected counts (:meth:`~rliac_eval.metrics.detection.ProposalMetrics.frame_table`).
Every figure of a resample is thus the one of the pooled evaluation of those
frames, and no pixel is read again: one (resamples x frames) weight matrix
times one (frames x columns) matrix.

Paired: the resampled frames depend only on the seed and the (sorted) names
of the frames, so every method scored on the same frames of a dataset gets
the same resamples, and the difference of two methods is computed resample
by resample. Methods scored on different frames are paired on the frames
they share (``n`` says how many).

Intervals are percentile intervals (2.5 and 97.5 % of the resampled figures
for 95 %). The p-value of a difference is two-sided,
``min(1, 2 min(1 + #{d* <= 0}, 1 + #{d* >= 0}) / (B + 1))``: the smallest
level at which the percentile interval of the difference excludes 0, and
never below ``2 / (B + 1)`` (0.002 for 1000 resamples).
"""

from __future__ import annotations

import io
import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_data.files import atomic_write_bytes
from rliac_eval.metrics.detection import DEFAULT_MAX_PROPOSALS, ProposalMetrics
from rliac_eval.metrics.frames import auc_rows, frame_mae, max_f_rows
from rliac_eval.metrics.summary import SaliencyMetrics

#: Resamples of the tables' intervals and tests.
DEFAULT_RESAMPLES = 1000
#: Seed of the resampled frames.
DEFAULT_SEED = 0
#: Confidence level of the intervals.
DEFAULT_LEVEL = 0.95
#: ``format`` of a frames file (:meth:`FrameSample.save`).
FRAMES_FORMAT = "rliac-frames"
#: What the intervals are, in tables and results files.
BOOTSTRAP_METHOD = "paired frame bootstrap, percentile"

_CHUNK_VALUES = 1 << 23  # floats of one block of weighted sums (64 MiB)

Statistic = Callable[[np.ndarray], dict[str, np.ndarray]]


@dataclass(frozen=True, eq=False)
class FrameSample:
    """One method's frames: names, additive per-frame columns, and the figures of a sum.

    Attributes:
        names: frame names, one per row of ``columns``.
        columns: (frames, k) float64; any figure of a set of frames is a
            function of the (weighted) sum of their rows.
        kind: ``saliency`` or ``boxes``: which figures the sums give.
        params: what those figures need (saliency: ``codes``, ``beta2``;
            boxes: ``top``, ``headline``).
    """

    names: tuple[str, ...]
    columns: np.ndarray
    kind: str
    params: Mapping[str, Any]

    @property
    def statistic(self) -> Statistic:
        """Maps (rows, k) sums to metric name -> (rows,) figures."""
        if self.kind == "saliency":
            return partial(
                _saliency_statistic,
                codes=int(self.params["codes"]),
                beta2=float(self.params["beta2"]),
            )
        if self.kind == "boxes":
            return partial(
                _boxes_statistic, top=int(self.params["top"]), headline=int(self.params["headline"])
            )
        msg = f"Expected a frame sample of kind saliency or boxes, but got {self.kind!r}"
        raise EvaluationError(msg)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the sample as a compressed ``.npz`` (names, columns, kind and params)."""
        target = Path(path)
        meta = json.dumps({"format": FRAMES_FORMAT, "kind": self.kind, "params": dict(self.params)})
        buf = io.BytesIO()
        names = np.array(self.names, dtype=str)
        np.savez_compressed(buf, names=names, columns=self.columns, meta=np.array(meta))
        atomic_write_bytes(target, buf.getvalue())
        return target

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> FrameSample:
        """Read a sample written by :meth:`save`.

        Raises:
            EvaluationError: missing or not a frames file.
        """
        p = Path(path)
        try:
            with np.load(p, allow_pickle=False) as data:
                meta = json.loads(str(data["meta"]))
                names, columns = tuple(str(n) for n in data["names"]), np.asarray(data["columns"])
        except FileNotFoundError:
            msg = f"{p}: no such frames file"
            raise EvaluationError(msg) from None
        except (OSError, ValueError, KeyError) as err:
            msg = f"{p}: not a frames file ({err})"
            raise EvaluationError(msg) from err
        if not isinstance(meta, dict) or meta.get("format") != FRAMES_FORMAT:
            msg = f"{p}: expected a frames file (format {FRAMES_FORMAT!r})"
            raise EvaluationError(msg)
        return cls(names, columns, str(meta["kind"]), dict(meta["params"]))

    def __post_init__(self) -> None:
        if len(self.names) != self.columns.shape[0]:
            msg = f"Expected one name per frame, but got {len(self.names)} names for {self.columns.shape[0]} frames"
            raise EvaluationError(msg)
        if len(set(self.names)) != len(self.names):
            msg = "Expected distinct frame names in a frame sample, but got repeats"
            raise EvaluationError(msg)

    def rows(self, names: Sequence[str]) -> np.ndarray:
        """The rows of ``names`` (all present), in that order."""
        where = {n: k for k, n in enumerate(self.names)}
        return self.columns[[where[n] for n in names]]

    def estimate(self, names: Sequence[str] | None = None) -> dict[str, float]:
        """Every figure on all frames (or on ``names``), unresampled."""
        rows = self.columns if names is None else self.rows(names)
        return {k: float(v[0]) for k, v in self.statistic(rows.sum(axis=0)[None]).items()}


@dataclass(frozen=True)
class Interval:
    """A figure and its bootstrap interval.

    Attributes:
        estimate: the figure on every frame.
        low, high: the percentile interval.
        level: its confidence level.
        resamples: resamples drawn (those whose figure is undefined, e.g. no
            positive pixel drawn, are left out of the percentiles).
        n: frames resampled.
        seed: seed of the resampled frames.
    """

    estimate: float
    low: float
    high: float
    level: float
    resamples: int
    n: int
    seed: int

    def as_dict(self) -> dict[str, Any]:
        """The results-file form (adds ``method``)."""
        return {
            "estimate": self.estimate,
            "low": self.low,
            "high": self.high,
            "level": self.level,
            "resamples": self.resamples,
            "n": self.n,
            "unit": "frame",
            "seed": self.seed,
            "method": BOOTSTRAP_METHOD,
        }


@dataclass(frozen=True)
class Difference:
    """A paired difference ``a - b`` of one figure on the frames both methods have.

    Attributes:
        a, b: the methods.
        metric: the figure.
        estimate: figure of a minus figure of b, on the shared frames.
        low, high: percentile interval of the resampled differences.
        p: two-sided bootstrap p-value of "no difference" (see the module).
        p_min: the smallest p-value reachable with these resamples, ``2 / (B + 1)``.
        n: shared frames.
        resamples: resamples drawn.
        level: confidence level of the interval.
    """

    a: str
    b: str
    metric: str
    estimate: float
    low: float
    high: float
    p: float
    p_min: float
    n: int
    resamples: int
    level: float

    def as_dict(self) -> dict[str, Any]:
        """The results-file form, seen from ``a``."""
        return {
            "difference": self.estimate,
            "low": self.low,
            "high": self.high,
            "p": self.p,
            "p_min": self.p_min,
            "n": self.n,
            "resamples": self.resamples,
            "level": self.level,
            "test": BOOTSTRAP_METHOD,
        }


@dataclass(frozen=True, eq=False)
class FrameBootstrap:
    """Intervals of every method and differences of every pair (a before b in input order)."""

    intervals: dict[str, dict[str, Interval]]
    differences: dict[tuple[str, str], dict[str, Difference]] = field(default_factory=dict)
    resamples: int = DEFAULT_RESAMPLES
    seed: int = DEFAULT_SEED
    level: float = DEFAULT_LEVEL

    def difference(self, a: str, b: str, metric: str) -> Difference | None:
        """``a - b`` of ``metric`` (either order of the pair), None if not computed."""
        if (a, b) in self.differences:
            return self.differences[(a, b)].get(metric)
        d = self.differences.get((b, a), {}).get(metric)
        if d is None:
            return None
        return Difference(
            a, b, metric, -d.estimate, -d.high, -d.low, d.p, d.p_min, d.n, d.resamples, d.level
        )


def resample_weights(n: int, resamples: int, seed: int) -> np.ndarray:
    """(resamples, n) float64: how often each of ``n`` frames is drawn in each resample.

    Each row draws ``n`` frames uniformly with replacement (rows sum to ``n``);
    the draws depend only on ``seed``, ``n`` and ``resamples``.
    """
    if n < 1 or resamples < 1:
        msg = f"Expected at least one frame and one resample, but got {n} and {resamples}"
        raise EvaluationError(msg)
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, n, size=(resamples, n))
    flat = draws + (np.arange(resamples) * n)[:, None]
    return (
        np.bincount(flat.ravel(), minlength=resamples * n).reshape(resamples, n).astype(np.float64)
    )


def resampled(
    sample: FrameSample, names: Sequence[str], weights: np.ndarray
) -> dict[str, np.ndarray]:
    """Every figure of ``sample`` on each resample: rows of ``weights`` over ``names``."""
    rows = sample.rows(names)
    per_block = max(1, _CHUNK_VALUES // max(1, rows.shape[1]))
    parts: list[dict[str, np.ndarray]] = []
    for start in range(0, weights.shape[0], per_block):
        parts.append(sample.statistic(weights[start : start + per_block] @ rows))
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def percentile_interval(values: np.ndarray, level: float) -> tuple[float, float]:
    """(low, high) percentiles of the finite ``values`` at ``level`` (NaN when none)."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return math.nan, math.nan
    tail = 50.0 * (1.0 - level)
    low, high = np.percentile(finite, [tail, 100.0 - tail])
    return float(low), float(high)


def bootstrap_p(differences: np.ndarray) -> float:
    """Two-sided p-value of "no difference" from resampled differences (see the module)."""
    d = differences[np.isfinite(differences)]
    if d.size == 0:
        return math.nan
    below = 1 + int(np.count_nonzero(d <= 0))
    above = 1 + int(np.count_nonzero(d >= 0))
    return min(1.0, 2.0 * min(below, above) / (d.size + 1))


def frame_bootstrap(
    samples: Mapping[str, FrameSample],
    *,
    resamples: int = DEFAULT_RESAMPLES,
    seed: int = DEFAULT_SEED,
    level: float = DEFAULT_LEVEL,
    pairs: bool = True,
) -> FrameBootstrap:
    """Intervals of every figure of every method, and paired differences of every pair.

    Args:
        samples: method name -> its frames (:func:`saliency_sample`, :func:`boxes_sample`).
        resamples: bootstrap resamples B.
        seed: seed of the resampled frames (the same for every method).
        level: confidence level.
        pairs: also the differences of every pair of methods.

    Raises:
        EvaluationError: ``level`` outside (0, 1), or a method without frames.
    """
    if not 0.0 < level < 1.0:
        msg = f"Expected a confidence level in (0, 1), but got {level}"
        raise EvaluationError(msg)
    cache: dict[tuple[str, ...], np.ndarray] = {}

    def weights_for(names: tuple[str, ...]) -> np.ndarray:
        if names not in cache:
            cache[names] = resample_weights(len(names), resamples, seed)
        return cache[names]

    intervals: dict[str, dict[str, Interval]] = {}
    figures: dict[tuple[str, tuple[str, ...]], dict[str, np.ndarray]] = {}
    for method, sample in samples.items():
        names = tuple(sorted(sample.names))
        if not names:
            msg = f"method {method}: no frame to resample"
            raise EvaluationError(msg)
        values = resampled(sample, names, weights_for(names))
        figures[(method, names)] = values
        point = sample.estimate()
        intervals[method] = {
            k: Interval(
                point[k], *percentile_interval(v, level), level, resamples, len(names), seed
            )
            for k, v in values.items()
        }
    differences: dict[tuple[str, str], dict[str, Difference]] = {}
    methods = list(samples)
    for i, a in enumerate(methods if pairs else ()):
        for b in methods[i + 1 :]:
            shared = tuple(sorted(set(samples[a].names) & set(samples[b].names)))
            if not shared:
                continue
            w = weights_for(shared)
            va = figures.get((a, shared)) or resampled(samples[a], shared, w)
            vb = figures.get((b, shared)) or resampled(samples[b], shared, w)
            pa, pb = samples[a].estimate(shared), samples[b].estimate(shared)
            differences[(a, b)] = {}
            for k in va.keys() & vb.keys():
                d = va[k] - vb[k]
                differences[(a, b)][k] = Difference(
                    a, b, k, pa[k] - pb[k], *percentile_interval(d, level),
                    bootstrap_p(d), 2.0 / (resamples + 1), len(shared), resamples, level,
                )  # fmt: skip
    return FrameBootstrap(intervals, differences, resamples, seed, level)


# -- the benchmark's figures --------------------------------------------------------------


def _saliency_statistic(sums: np.ndarray, *, codes: int, beta2: float) -> dict[str, np.ndarray]:
    hist = sums[:, : 2 * codes].reshape(-1, 2, codes)
    with np.errstate(invalid="ignore", divide="ignore"):
        mae = sums[:, 2 * codes] / sums[:, 2 * codes + 1]
    return {"auc": auc_rows(hist), "max_f": max_f_rows(hist, beta2), "mae": mae}


def saliency_sample(metrics: SaliencyMetrics, beta2: float | None = None) -> FrameSample:
    """The frames of a saliency evaluation: pooled AUC, max-F and MAE (mean over frames).

    Columns: each frame's histogram over the codes some frame holds
    (:meth:`~rliac_eval.metrics.frames.FrameCounts.compact`), its MAE and a 1
    (0 for a frame without pixels), so a resample's MAE is the mean of its
    frames' MAE, as :class:`~rliac_eval.metrics.SaliencyMetrics` computes it.
    """
    state = metrics.frames_state
    names = state.frame_names()
    compact, codes = state.compact()
    # frame by frame on each frame's own bins: no (frames, 2, 65536) stack for 16-bit maps
    maes = np.array([frame_mae(c[None])[0] for c in state.counts])
    valid = np.isfinite(maes)
    columns = np.hstack(
        [
            compact.reshape(len(names), -1).astype(np.float64),
            np.where(valid, maes, 0.0)[:, None],
            valid.astype(np.float64)[:, None],
        ]
    )
    b2 = metrics.beta2 if beta2 is None else beta2
    return FrameSample(tuple(names), columns, "saliency", {"codes": len(codes), "beta2": b2})


def _boxes_statistic(sums: np.ndarray, *, top: int, headline: int) -> dict[str, np.ndarray]:
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = sums[:, :top] / sums[:, top : top + 1]
    n = min(headline, top)
    out = {f"dr_{n}": rate[:, n - 1], "dr_auc": rate[:, :n].mean(axis=1)}
    if top >= 10:
        out["dr_10"] = rate[:, 9]
    return out


def boxes_sample(metrics: ProposalMetrics, headline: int = DEFAULT_MAX_PROPOSALS) -> FrameSample:
    """The frames with ground-truth boxes of a proposal evaluation: DR@N and its area.

    Figures (named as in the boxes results): ``dr_<headline>`` (pooled
    detection rate at N = headline), ``dr_auc`` (mean detection rate over
    N = 1..headline) and ``dr_10``.
    """
    names, detected, boxes = metrics.frame_table()
    columns = np.hstack([detected.astype(np.float64), boxes.astype(np.float64)[:, None]])
    return FrameSample(
        tuple(names), columns, "boxes", {"top": metrics.max_proposals, "headline": headline}
    )


__all__ = [
    "BOOTSTRAP_METHOD",
    "DEFAULT_LEVEL",
    "DEFAULT_RESAMPLES",
    "DEFAULT_SEED",
    "Difference",
    "FrameBootstrap",
    "FrameSample",
    "Interval",
    "bootstrap_p",
    "boxes_sample",
    "frame_bootstrap",
    "percentile_interval",
    "resample_weights",
    "resampled",
    "saliency_sample",
]
