from __future__ import annotations

import itertools

import numpy as np
import pytest

from rliac_data.errors import EvaluationError
from rliac_eval.exploration.learners import LearnerSpec
from rliac_eval.exploration.simulator import CostModel, SimulationConfig, simulate


def run(env, pixels, strategy: str, **kw):  # type: ignore[no-untyped-def]
    config = SimulationConfig(
        strategy, seed=kw.pop("seed", 1), steps=kw.pop("steps", 40), samples_per_frame=20, **kw
    )
    return simulate(env, pixels, LearnerSpec("sgd").build(0), config)


def test_loop_logs_every_step_with_time_region_area(env, pixels) -> None:  # type: ignore[no-untyped-def]
    r = run(env, pixels, "random")
    steps = r.column("step")
    assert steps.tolist() == list(range(41))
    t = r.column("time_s")
    assert t[0] == 0 and (np.diff(t) > 0).all()
    regions = r.column("region")[1:]
    areas = r.column("area")[1:]
    for reg, area, frame in zip(regions, areas, r.column("frame")[1:], strict=True):
        assert area == env.region_area[reg]
        assert env.frame_region[env.frame_names.index(frame)] == reg
        assert env.frame_names.index(frame) not in env.eval_frames
    # random moves follow edges
    for a, b in itertools.pairwise(regions):
        assert env.graph.has_edge(int(a), int(b))
    # learning happens: the overall error falls from the untrained model's
    assert r.records[-1].error < r.records[0].error
    assert r.region_scores.shape == (41, env.n_regions)


def test_fixed_cost_model_is_the_documented_sum(env, pixels) -> None:  # type: ignore[no-untyped-def]
    costs = CostModel()
    r = run(env, pixels, "rliac", steps=10)
    dt = np.diff(r.column("time_s"))
    move = r.column("move_s")[1:]
    learn = r.column("learn_s")[1:]
    expected = costs.metalearner_s + costs.planning_s + np.maximum(move, learn)
    assert np.allclose(dt, expected)
    assert np.allclose(learn, [costs.learner_update_s(20 * (k + 1)) for k in range(10)])
    # moves at 0.5 m/s between frame positions
    frames = [env.frame_names.index(f) for f in r.column("frame")[1:]]
    dist = np.hypot(*(env.positions_m[frames[1]] - env.positions_m[frames[0]]))
    assert move[0] == pytest.approx(dist / 0.5)
    # non-planning strategies are not charged the planning time
    r2 = run(env, pixels, "random", steps=5)
    dt2 = np.diff(r2.column("time_s"))
    assert np.allclose(
        dt2, costs.metalearner_s + np.maximum(r2.column("move_s")[1:], r2.column("learn_s")[1:])
    )


def test_same_seed_same_run_and_measured_differs(env, pixels) -> None:  # type: ignore[no-untyped-def]
    a, b = run(env, pixels, "rliac", steps=15), run(env, pixels, "rliac", steps=15)
    assert a.records == b.records
    c = run(env, pixels, "rliac", steps=15, seed=2)
    assert a.column("frame").tolist() != c.column("frame").tolist()
    m = run(env, pixels, "rliac", steps=15, cost_model="measured")
    assert m.column("frame").tolist() == a.column("frame").tolist()  # same choices, other clock
    assert not np.allclose(m.column("time_s"), a.column("time_s"))


def test_offline_is_a_constant_line(env, pixels) -> None:  # type: ignore[no-untyped-def]
    r = run(env, pixels, "offline")
    assert len(r.records) == 2
    assert r.records[0].error == r.records[1].error < 0.5


def test_backward_evaluation_runs(env, pixels) -> None:  # type: ignore[no-untyped-def]
    r = run(env, pixels, "rliac", steps=10, variant="reference", evaluation="backward")
    corridor = r.column("area")[1:] == "corridor"  # the toy's corridors hold no salient cell
    assert np.isfinite(r.column("region_error")[1:][~corridor]).all()
    assert np.isnan(r.column("region_error")[1:][corridor]).all()


class AllSalient:
    """A learner that predicts every pixel salient once it has seen one frame."""

    def partial_fit(self, x: np.ndarray, y: np.ndarray) -> None:
        pass

    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        return np.ones(len(x))


def test_frames_without_a_salient_label_have_no_error(env, pixels) -> None:  # type: ignore[no-untyped-def]
    from sklearn.metrics import f1_score

    config = SimulationConfig("uniform", seed=4, steps=30, samples_per_frame=20)
    r = simulate(env, pixels, AllSalient(), config)
    corridor = r.column("area")[1:] == "corridor"
    errors = r.column("region_error")[1:]
    assert (
        corridor.any() and np.isnan(errors[corridor]).all() and np.isfinite(errors[~corridor]).all()
    )
    # a corridor's history is its first error repeated (1, nothing seen): flat, zero progress
    progress = r.column("progress")[1:]
    regions = r.column("region")[1:]
    for k in np.flatnonzero(corridor):
        if (regions[: k + 1] == regions[k]).sum() >= 3:
            assert progress[k] == 0.0
    # the overall error: the mean over the held-out frames with a salient cell (sklearn's F1)
    salient = [f for f in env.eval_frames if pixels.samples(f)[1].any()]
    expected = np.mean(
        [
            1 - f1_score(pixels.samples(f)[1], np.ones(pixels.samples(f)[1].size, bool))
            for f in salient
        ]
    )
    assert r.records[-1].error == pytest.approx(expected)
    summary = r.summary()
    assert summary["eval_frames"] == len(salient)
    assert summary["eval_frames_left_out"] == len(env.eval_frames) - len(salient) > 0
    # this code before issue 21: scored 1 (false positives everywhere), none left out
    old = simulate(
        env,
        pixels,
        AllSalient(),
        SimulationConfig("uniform", seed=4, steps=30, score_empty_frames=True),
    )
    assert np.isfinite(old.column("region_error")[1:]).all()
    assert (old.column("region_error")[1:][corridor] == 1.0).all()
    assert old.summary()["eval_frames_left_out"] == 0
    expected_old = (expected * len(salient) + len(env.eval_frames) - len(salient)) / len(
        env.eval_frames
    )
    assert old.records[-1].error == pytest.approx(expected_old)


def test_coverage_step_is_when_every_region_had_three_frames(env, pixels) -> None:  # type: ignore[no-untyped-def]
    for strategy in ("uniform", "rliac"):
        r = run(env, pixels, strategy, steps=60, planner="exact")
        regions = r.column("region")[1:]
        counts = np.zeros(env.n_regions, int)
        expected = None
        for step, region in enumerate(regions, start=1):
            counts[region] += 1
            if expected is None and (counts >= 3).all():
                expected = step
        assert expected is not None and r.summary()["coverage_step"] == expected
    assert run(env, pixels, "rliac", steps=2).summary()["coverage_step"] is None
    assert run(env, pixels, "rliac", steps=2).summary()["planner"] == "episodes"
    with pytest.raises(EvaluationError, match="planner"):
        SimulationConfig("rliac", planner="sampled")


class Spy:
    """A learner that keeps what it was given (and predicts nothing salient)."""

    def __init__(self) -> None:
        self.given: list[np.ndarray] = []

    def partial_fit(self, x: np.ndarray, y: np.ndarray) -> None:
        self.given.append(np.asarray(x).copy())

    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        return np.zeros(len(x))


def test_reference_variant_learns_the_fixed_grid_the_paper_random_cells(env, pixels) -> None:  # type: ignore[no-untyped-def]
    for variant in ("reference", "paper"):
        spy = Spy()
        config = SimulationConfig("random", seed=3, steps=6, samples_per_frame=7, variant=variant)
        r = simulate(env, pixels, spy, config)
        grabbed = [env.frame_names.index(f) for f in r.column("frame")[1:]]
        assert len(spy.given) == len(grabbed)
        for x, f in zip(spy.given, grabbed, strict=True):
            if variant == "reference":  # every labelled grid cell, in grid order
                assert np.array_equal(x, pixels.grid_samples(f)[0])
            else:  # samples_per_frame of the frame's labelled cells
                cells = pixels.samples(f)[0]
                assert len(x) == 7 and all((cells == row).all(axis=1).any() for row in x)


def test_rejects_bad_config_and_mismatched_cache(env, pixels) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(EvaluationError):
        SimulationConfig("nope")
    with pytest.raises(EvaluationError):
        SimulationConfig("rliac", cost_model="wall")
    other = type(pixels)(pixels.frame_names[::-1], pixels.features, pixels.labels)
    with pytest.raises(EvaluationError, match="other frames"):
        simulate(env, other, LearnerSpec("sgd").build(0), SimulationConfig("random", steps=2))


def test_room_error_is_kept_at_the_benchmarks_steps(env, pixels, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    from rliac_eval.exploration import simulator

    monkeypatch.setattr(simulator, "ROOM_ERROR_STEPS", (5, 10, 99))
    r = run(env, pixels, "uniform", steps=10)
    room = r.summary()["room_error"]
    assert set(room) == {"5", "10"}  # step 99 never reached
    # the corridors' held-out frames have no salient cell and are left out, so the
    # overall error is the room frames' error
    by_step = {rec.step: rec.error for rec in r.records}
    assert room["5"] == pytest.approx(by_step[5]) and room["10"] == pytest.approx(by_step[10])
    scored = run(env, pixels, "uniform", steps=10, score_empty_frames=True)
    assert scored.summary()["room_error"]["10"] == pytest.approx(room["10"])


class Recorder:
    """A learner that keeps what it is given; with ``fits`` it also has ``fit``."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, np.ndarray, np.ndarray]] = []

    def partial_fit(self, x: np.ndarray, y: np.ndarray) -> None:
        self.calls.append(("partial_fit", x.copy(), y.copy()))

    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        return np.zeros(len(x))


class FitRecorder(Recorder):
    def fit(self, x: np.ndarray, y: np.ndarray) -> None:
        self.calls.append(("fit", x.copy(), y.copy()))


def recording_order(env, pixels):  # type: ignore[no-untyped-def]
    """Every training frame's labelled samples, frames in recording order (the frame index)."""
    frames = sorted(f for fs in env.region_frames for f in fs)
    pairs = [pixels.samples(f) for f in frames]
    return [p for p in pairs if p[1].size]


@pytest.fixture
def revisited():  # type: ignore[no-untyped-def]
    """The toy recorded as a robot passing each region four times: region order is not time order."""
    from rliac_eval.exploration.environment import environment_from_layout

    from .conftest import grid_layout, toy_pixels

    layout = grid_layout(2, 3)
    names = sorted(layout["frame_region"], key=lambda n: (n.split("/")[1], n))  # f0s, f1s, ...
    pos = np.array([layout["centroids_m"][layout["frame_region"][n]] for n in names], float)
    env = environment_from_layout(
        "toy", layout=layout, frame_names=names, positions_m=pos,
        eval_names=[n for n in names if n.endswith("/f0")],
    )  # fmt: skip
    by_region = [f for fs in env.region_frames for f in fs]
    assert sorted(by_region) != by_region
    return env, toy_pixels(env)


def test_offline_fits_once_on_every_training_frame_in_recording_order(revisited) -> None:  # type: ignore[no-untyped-def]
    env, pixels = revisited
    # samples_per_frame above a frame's labelled pixels: each frame gives all of them
    config = SimulationConfig("offline", seed=1, steps=10, samples_per_frame=1000)
    learner = FitRecorder()
    simulate(env, pixels, learner, config)
    assert [c[0] for c in learner.calls] == ["fit"]
    pairs = recording_order(env, pixels)
    assert np.array_equal(learner.calls[0][1], np.concatenate([x for x, _ in pairs]))
    assert np.array_equal(learner.calls[0][2], np.concatenate([y for _, y in pairs]))
    # without fit: one update a frame, same frames, same order
    plain = Recorder()
    simulate(env, pixels, plain, config)
    assert [c[0] for c in plain.calls] == ["partial_fit"] * len(pairs)
    for (_, x, y), (ex, ey) in zip(plain.calls, pairs, strict=True):
        assert np.array_equal(x, ex) and np.array_equal(y, ey)


def test_offline_error_is_that_of_a_forest_fitted_by_hand(revisited) -> None:  # type: ignore[no-untyped-def]
    from sklearn.metrics import f1_score

    from rliac_eval.isl.forest import OnlineForest

    env, pixels = revisited
    config = SimulationConfig("offline", seed=1, steps=10, samples_per_frame=1000)
    r = simulate(env, pixels, OnlineForest(n_trees=5, random_state=7), config)
    pairs = recording_order(env, pixels)
    hand = OnlineForest(n_trees=5, random_state=7).fit(
        np.concatenate([x for x, _ in pairs]), np.concatenate([y for _, y in pairs])
    )
    errors = []
    for f in env.eval_frames:
        x, y = pixels.samples(f)
        if y.any():
            errors.append(1 - f1_score(y, hand.predict_proba(x)[:, 1] >= 0.5))
    assert r.records[0].error == r.records[-1].error < 0.5  # one trained model, constant
    assert r.records[-1].error == pytest.approx(np.mean(errors))


def test_sklearn_fit_takes_a_dataset_of_one_class() -> None:
    # sklearn's SGD fit refuses one class; the offline model of a building without a
    # salient training pixel must still be a model (it says "not salient" everywhere)
    x = np.random.default_rng(0).normal(size=(50, 3))
    learner = LearnerSpec("sgd").build(0)
    learner.fit(x, np.zeros(50, bool))
    assert (learner.predict_proba(x)[:, 1] < 0.5).all()
    learner.fit(x, x[:, 0] > 0)  # two classes: sklearn's own fit, on this dataset only
    assert ((learner.predict_proba(x)[:, 1] >= 0.5) == (x[:, 0] > 0)).mean() > 0.9
