"""The semi-simulated exploration loop (PAPER.md 9).

Per iteration, with the robot in region s at frame f:

1. grab f: predict its labelled pixels with the current model and give the
   error (1 - F1 against the segmentation) to the meta-learner;
2. the strategy picks the next region s' from the learning progress;
3. a random training frame f' of s' is the next position;
4. the robot moves there (euclidean distance at ``speed_m_s``);
5. meanwhile the learner is updated with ``samples_per_frame`` random
   labelled pixels of f (the reference variant: the labelled cells of a
   fixed 20x20 grid of f, as the reference code);
6. the clock advances by the compute time of 1-3 plus the longer of 4 and 5.

After every iteration the overall error (mean over the held-out frames of
1 - F1 against the ground truth) is logged with the time, the region and its
area. The clock follows a fixed :class:`CostModel` by default (reproducible
curves); ``cost_model="measured"`` charges the measured CPU time of the
meta-learner, the planning and the learner update instead (moves stay
simulated; CPU time, not wall time, so other jobs on a shared host do not
slow the simulated robot).
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, Protocol

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_eval.exploration.environment import Environment
from rliac_eval.exploration.metalearner import MetaLearner
from rliac_eval.exploration.pixels import PixelCache
from rliac_eval.exploration.strategies import STRATEGIES, StrategyOptions, make_strategy
from rliac_eval.metrics.f1 import f1_error


class PixelLearner(Protocol):
    """What the loop needs of a saliency learner (sklearn-style, on pixel samples).

    The offline strategy also uses ``fit(x, y)`` (train once on a whole
    dataset) where the learner has one.
    """

    def partial_fit(self, x: np.ndarray, y: np.ndarray) -> Any:
        """Add NxD samples with N boolean labels (salient) and update the model."""

    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        """Nx2 class probabilities (column 1 = salient) or N saliencies in [0, 1]."""


@dataclass(frozen=True)
class CostModel:
    """Fixed compute times of one iteration (s) and the robot speed (m/s).

    Defaults are the middle of the paper's measured ranges (Table of
    section V-B): meta-learner 100-150 ms, Q-learning 250-300 ms; the learner
    update grows linearly with the learner's dataset, from 23 ms (empty) to
    13.5 s at ``learner_full_samples`` (100,000, the paper's cap); moves at
    0.5 m/s. ``perception_s`` (features and segmentation of a frame) is not
    in the paper's table and defaults to 0.

    Attributes:
        perception_s: features + segmentation of the grabbed frame (s).
        metalearner_s: meta-learner update (s).
        planning_s: Q-learning planning, charged to planning strategies (s).
        learner_base_s: learner update with an empty dataset (s).
        learner_full_s: learner update at ``learner_full_samples`` (s).
        learner_full_samples: dataset size of ``learner_full_s`` (samples).
        speed_m_s: robot speed (m/s).
    """

    perception_s: float = 0.0
    metalearner_s: float = 0.125
    planning_s: float = 0.275
    learner_base_s: float = 0.023
    learner_full_s: float = 13.5
    learner_full_samples: int = 100_000
    speed_m_s: float = 0.5

    def learner_update_s(self, n_samples: int) -> float:
        """Learner update time (s) for a dataset of ``n_samples``."""
        share = min(n_samples, self.learner_full_samples) / self.learner_full_samples
        return self.learner_base_s + (self.learner_full_s - self.learner_base_s) * share


@dataclass(frozen=True)
class SimulationConfig:
    """Parameters of one run.

    Attributes:
        strategy: registered strategy name.
        seed: seed of every random choice of the run.
        steps: iterations (3000 in the paper).
        variant: ``"paper"`` or ``"reference"`` (strategy and meta-learner).
        cost_model: ``"fixed"`` or ``"measured"``.
        samples_per_frame: pixels given to the learner per frame (paper 500;
            the reference variant learns its 20x20 grid's labelled cells instead).
        eval_every: overall error every this many iterations (1 = always).
        evaluation: ``"forward"`` (predict a frame before training on it) or
            ``"backward"`` (reference option: the mean error of up to
            ``backward_frames`` stored frames of the region, re-predicted).
        backward_frames: frames kept per region for backward evaluation.
        meta_pixels: labelled pixels of the grabbed frame predicted for its
            error (0 = all of the cache).
        eval_pixels: labelled pixels per held-out frame used for the overall
            error (0 = all of the cache; the cache's pixels are a random subset,
            so the first ones are too).
        planner: RL-IAC's planner, ``"episodes"`` (paper), ``"exact"`` or ``"lockstep"``
            (:class:`~rliac_eval.exploration.strategies.StrategyOptions`).
        random_jumps: random decisions jump to a random reachable region
            (the reference's ``select_random``); False: one random edge.
        score_empty_frames: False (the reference's rule, ``Evaluation.h``
            ``getF1measure``): a frame with no salient label has no error (the
            meta-learner repeats the region's last one) and held-out frames
            without a salient cell are left out of the overall error. True:
            such a frame scores 0 when nothing is predicted salient, else 1
            (this code before issue 21).
    """

    strategy: str
    seed: int = 0
    steps: int = 3000
    variant: str = "paper"
    cost_model: str = "fixed"
    samples_per_frame: int = 500
    eval_every: int = 1
    evaluation: str = "forward"
    backward_frames: int = 11
    eval_pixels: int = 0
    meta_pixels: int = 500
    planner: str = "episodes"
    random_jumps: bool = True
    score_empty_frames: bool = False

    def __post_init__(self) -> None:
        StrategyOptions(self.planner, self.random_jumps)  # validates the planner
        if self.strategy not in STRATEGIES:
            msg = f"Unknown strategy {self.strategy!r}; expected one of {', '.join(STRATEGIES)}"
            raise EvaluationError(msg)
        if self.cost_model not in ("fixed", "measured"):
            msg = f"Expected cost model 'fixed' or 'measured', but got {self.cost_model!r}"
            raise EvaluationError(msg)
        if self.evaluation not in ("forward", "backward"):
            msg = f"Expected evaluation 'forward' or 'backward', but got {self.evaluation!r}"
            raise EvaluationError(msg)
        if self.steps < 1 or self.eval_every < 1 or self.samples_per_frame < 1:
            msg = "Expected steps, eval_every and samples_per_frame to be positive"
            raise EvaluationError(msg)


@dataclass(frozen=True)
class StepRecord:
    """One logged iteration.

    Attributes:
        step: iteration (0 = before the first one).
        time_s: simulated time at the end of the iteration (s).
        region: region where the frame was grabbed (-1 at step 0).
        area: its area name.
        frame: the grabbed frame ("" at step 0).
        error: overall error on the held-out frames (mean of 1 - F1).
        region_error: error of the grabbed frame against its segmentation.
        progress: learning progress of the region after the update.
        move_s: move time of the iteration (s).
        learn_s: learner update time of the iteration (s).
    """

    step: int
    time_s: float
    region: int
    area: str
    frame: str
    error: float
    region_error: float = math.nan
    progress: float = math.nan
    move_s: float = 0.0
    learn_s: float = 0.0


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """The log of one run.

    Attributes:
        config: the run's parameters.
        records: one record per logged iteration (step 0 first).
        region_scores: one row per record: mean F1 of the held-out frames of
            each region (NaN where a region has none), the reference log's
            "Region scores".
        wall_s: wall-clock duration of the run (s).
    """

    config: SimulationConfig
    records: tuple[StepRecord, ...]
    region_scores: np.ndarray
    wall_s: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    def column(self, name: str) -> np.ndarray:
        """One field of every record as an array."""
        return np.array([getattr(r, name) for r in self.records])

    def summary(self) -> dict[str, Any]:
        """JSON-able summary of the run."""
        err = self.column("error")
        t = self.column("time_s")
        return {
            "config": asdict(self.config),
            "steps": len(self.records) - 1,
            "final_error": float(err[-1]),
            "final_time_s": float(t[-1]),
            "wall_s": self.wall_s,
            **self.extra,
        }


#: Steps at which a run's summary keeps the error on the held-out room frames (when
#: evaluated there): the benchmark's discrimination check compares uniform's at 1000 and 3000.
ROOM_ERROR_STEPS = (300, 1000, 3000)


class _Evaluator:
    """Overall error on the held-out frames with one prediction call.

    ``salient_only``: only frames with a salient cell among their scored cells
    count (the reference's ``update_log_file`` skips NaN scores, and
    ``getF1measure`` is NaN without a positive label); ``left_out`` counts
    the others.
    """

    def __init__(
        self, env: Environment, pixels: PixelCache, limit: int = 0, *, salient_only: bool = True
    ) -> None:
        xs, ys, frame_of = [], [], []
        self.frames: list[int] = []
        self.left_out = 0
        for f in env.eval_frames:
            if not (pixels.labels[f] >= 0).any():
                continue
            x, y = pixels.samples(f)
            if limit > 0:
                x, y = x[:limit], y[:limit]
            if salient_only and not y.any():
                self.left_out += 1
                continue
            xs.append(x)
            ys.append(y)
            frame_of.append(np.full(y.size, len(self.frames)))
            self.frames.append(f)
        self.n = len(self.frames)
        if self.n == 0:
            what = "a salient cell" if salient_only else "a labelled cell"
            msg = (
                f"{env.name}: no held-out frame has {what} "
                f"(reference: {env.reference}), so no overall error"
            )
            raise EvaluationError(msg)
        self.x = np.concatenate(xs)
        self.y = np.concatenate(ys)
        self.frame_of = np.concatenate(frame_of)
        self.region_of = env.frame_region[np.array(self.frames)]
        self.n_regions = env.n_regions
        valid = self.region_of >= 0
        counted = np.bincount(self.region_of[valid], minlength=self.n_regions)
        room = np.array([a != "corridor" for a in env.region_area], dtype=bool)
        #: Held-out frames of each room region (0 for corridors): weights of the room error.
        self.room_frames = np.where(room, counted, 0).astype(np.float64)

    def room_error(self, per_region: np.ndarray) -> float:
        """Mean 1 - F1 over the held-out frames taken in rooms (not corridors); NaN without any."""
        total = self.room_frames.sum()
        if total == 0:
            return math.nan
        f1 = np.where(self.room_frames > 0, per_region, 0.0)
        return float(1.0 - (self.room_frames * f1).sum() / total)

    def scores(self, proba: np.ndarray) -> tuple[float, np.ndarray]:
        """(overall error, per-region mean F1) for salient probabilities of all pixels."""
        est = proba >= 0.5
        tp = np.bincount(self.frame_of, weights=(self.y & est).astype(np.float64), minlength=self.n)
        wrong = np.bincount(
            self.frame_of, weights=(self.y ^ est).astype(np.float64), minlength=self.n
        )
        denom = 2 * tp + wrong
        f1 = np.where(denom > 0, 2 * tp / np.maximum(denom, 1), 1.0)
        per_region = np.full(self.n_regions, np.nan)
        valid = self.region_of >= 0
        if valid.any():
            sums = np.bincount(self.region_of[valid], weights=f1[valid], minlength=self.n_regions)
            counts = np.bincount(self.region_of[valid], minlength=self.n_regions)
            np.divide(sums, counts, out=per_region, where=counts > 0)
        return float(np.mean(1.0 - f1)), per_region


def _salient_proba(learner: PixelLearner, x: np.ndarray, trained: bool) -> np.ndarray:
    if not trained or x.shape[0] == 0:
        return np.zeros(x.shape[0])
    p = np.asarray(learner.predict_proba(x), dtype=np.float64)
    return p[:, -1] if p.ndim == 2 else p


def simulate(
    env: Environment,
    pixels: PixelCache,
    learner: PixelLearner,
    config: SimulationConfig,
    *,
    costs: CostModel | None = None,
    on_step: Callable[[int], None] | None = None,
) -> SimulationResult:
    """Run one exploration (see the module docstring).

    Args:
        env: the environment.
        pixels: labelled pixels of its frames (same frame order).
        learner: a fresh saliency learner.
        config: the run's parameters.
        costs: the cost model (defaults to :class:`CostModel`).
        on_step: called with each finished iteration (progress).
    """
    if pixels.frame_names != env.frame_names:
        msg = f"{env.name}: the pixel cache holds other frames than the environment"
        raise EvaluationError(msg)
    costs = costs or CostModel()
    wall0 = time.perf_counter()
    rng = np.random.default_rng(config.seed)
    options = StrategyOptions(config.planner, config.random_jumps)
    strategy = make_strategy(config.strategy, env.table, rng, config.variant, options)
    evaluator = _Evaluator(
        env, pixels, config.eval_pixels, salient_only=not config.score_empty_frames
    )
    no_error = not config.score_empty_frames  # a frame without a salient label has none
    evaluated = {"eval_frames": evaluator.n, "eval_frames_left_out": evaluator.left_out}
    measured = config.cost_model == "measured"
    reference = config.variant == "reference"
    clock = time.process_time  # CPU time: what the compute costs, whatever else loads the host
    positions = env.positions_m.copy()
    centroids = env.centroids_m
    missing = ~np.isfinite(positions).all(axis=1) & (env.frame_region >= 0)
    positions[missing] = centroids[env.frame_region[missing]]
    trained = False
    n_samples = 0

    # The held-out pixels are predicted after every update: a learner that caches fixed
    # rows (the ISL forest's cached_rows) re-runs only what the update changed.
    cached_rows = getattr(learner, "cached_rows", None)
    held_out = cached_rows(evaluator.x) if callable(cached_rows) else None

    def overall() -> tuple[float, np.ndarray]:
        if held_out is not None and trained:
            return evaluator.scores(held_out.predict_salient())
        return evaluator.scores(_salient_proba(learner, evaluator.x, trained))

    def frame_samples(frame: int) -> tuple[np.ndarray, np.ndarray]:
        # The reference code learns the labelled cells of a fixed 20x20 grid of the frame.
        x, y = pixels.grid_samples(frame) if reference else pixels.samples(frame)
        if not reference and y.size > config.samples_per_frame:
            pick = rng.choice(y.size, size=config.samples_per_frame, replace=False)
            x, y = x[pick], y[pick]
        return x, y

    def train(frame: int) -> None:
        nonlocal trained, n_samples
        x, y = frame_samples(frame)
        if y.size == 0:
            return
        learner.partial_fit(x, y)
        trained = True
        n_samples = min(n_samples + y.size, costs.learner_full_samples)

    error, scores = overall()
    records = [StepRecord(0, 0.0, -1, "", "", error)]
    room_errors: dict[str, float] = {}  # step -> error on the room frames (issue 21 item 4)
    score_rows = [scores]

    if strategy.offline:
        # The offline model (the reference's run_offline_learning): every training frame in
        # recording order gives the samples an exploring run's update would take of it, and
        # the learner is trained once on all of them (its ``fit``: the ISL forest keeps a
        # uniform random share within its cap and grows every tree). A learner without
        # ``fit`` is updated frame by frame in recording order. Constant in time.
        order = sorted(f for frames in env.region_frames for f in frames)
        fit = getattr(learner, "fit", None)
        if callable(fit):
            batches = [(x, y) for x, y in map(frame_samples, order) if y.size]
            if batches:
                fit(
                    np.concatenate([x for x, _ in batches]), np.concatenate([y for _, y in batches])
                )
                trained = True
        else:
            for f in order:
                train(f)
        error, scores = overall()
        horizon = config.steps * 10.0  # the paper's average iteration (s)
        records = [
            StepRecord(0, 0.0, -1, "", "", error),
            StepRecord(config.steps, horizon, -1, "", "", error),
        ]
        return SimulationResult(
            config,
            tuple(records),
            np.stack([scores, scores]),
            time.perf_counter() - wall0,
            evaluated,
        )

    with_frames = [r for r in range(env.n_regions) if env.region_frames[r]]
    if not with_frames:
        msg = f"{env.name}: no region holds a training frame"
        raise EvaluationError(msg)
    meta = MetaLearner(env.n_regions, variant=config.variant)
    region = int(rng.choice(with_frames))
    frame = int(rng.choice(env.region_frames[region]))
    stored: list[deque[int]] = [deque(maxlen=config.backward_frames) for _ in range(env.n_regions)]
    # Coverage: the first step after which every region with training frames has had
    # min_samples frames taken in it (history entries, repeated errors included).
    taken = np.zeros(env.n_regions, dtype=np.int64)
    uncovered = len(with_frames)
    covered_step: int | None = None
    now = 0.0
    for step in range(1, config.steps + 1):
        # 1. grab the frame, evaluate it, update the meta-learner
        t0 = clock()
        region_error = math.nan
        if frame >= 0:
            if config.evaluation == "backward":
                stored[region].append(frame)
                errs = []
                for f in stored[region]:
                    x, y = pixels.samples(f)
                    if config.meta_pixels > 0:
                        x, y = x[: config.meta_pixels], y[: config.meta_pixels]
                    est = _salient_proba(learner, x, trained) >= 0.5
                    errs.append(f1_error(y, est, nan_without_positive=no_error))
                scored = [e for e in errs if math.isfinite(e)]
                region_error = float(np.mean(scored)) if scored else math.nan
            else:
                x, y = pixels.samples(frame)
                if config.meta_pixels > 0:
                    x, y = x[: config.meta_pixels], y[: config.meta_pixels]
                est = _salient_proba(learner, x, trained) >= 0.5
                region_error = f1_error(y, est, nan_without_positive=no_error)
            meta.update(region, region_error)  # NaN: the region's last error is repeated
            taken[region] += 1
            if taken[region] == meta.min_samples:
                uncovered -= 1
                if uncovered == 0:
                    covered_step = step
        # 2-3. next region and position
        target = strategy.next_region(region, meta.progress())
        target_frames = env.region_frames[target]
        next_frame = int(rng.choice(target_frames)) if target_frames else -1
        t2 = clock()
        # 4. move (simulated)
        here = positions[frame] if frame >= 0 else centroids[region]
        there = positions[next_frame] if next_frame >= 0 else centroids[target]
        move_s = float(np.hypot(*(there - here))) / costs.speed_m_s
        # 5. learner update with the grabbed frame
        t3 = clock()
        if frame >= 0:
            train(frame)
        t4 = clock()
        if measured:
            compute = t2 - t0
            learn_s = t4 - t3
        else:
            compute = costs.perception_s + costs.metalearner_s
            compute += costs.planning_s if strategy.plans else 0.0
            learn_s = costs.learner_update_s(n_samples) if frame >= 0 else 0.0
        now += compute + max(move_s, learn_s)
        if step % config.eval_every == 0 or step == config.steps:
            error, scores = overall()
            if step in ROOM_ERROR_STEPS:
                room_errors[str(step)] = evaluator.room_error(scores)
        records.append(
            StepRecord(
                step=step,
                time_s=now,
                region=region,
                area=env.region_area[region],
                frame=env.frame_names[frame] if frame >= 0 else "",
                error=error,
                region_error=region_error,
                progress=float(meta.progress_[region]),
                move_s=move_s,
                learn_s=learn_s,
            )
        )
        score_rows.append(scores)
        region, frame = target, next_frame
        if on_step is not None:
            on_step(step)
    extra = {
        **evaluated,
        "coverage_step": covered_step,
        "room_error": room_errors,
        **strategy.summary(),
    }
    return SimulationResult(
        config, tuple(records), np.stack(score_rows), time.perf_counter() - wall0, extra
    )


__all__ = [
    "CostModel",
    "PixelLearner",
    "SimulationConfig",
    "SimulationResult",
    "StepRecord",
    "simulate",
]
