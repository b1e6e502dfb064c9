"""Whether RL-IAC leads, and since when, on hand-made curves."""

from __future__ import annotations

import numpy as np

from rliac_eval.exploration.curves import error_curves, lead
from rliac_eval.exploration.simulator import StepRecord


def run(errors: list[float], dt: float = 10.0) -> tuple[StepRecord, ...]:
    return tuple(StepRecord(k, k * dt, 0, "a", "", e) for k, e in enumerate(errors))


def test_lead_from_the_last_crossing_on() -> None:
    # rliac is worse until step 4 (t = 40 s), equal at 5, strictly better from step 6 on
    runs = {
        "rliac": [run([0.9, 0.9, 0.8, 0.7, 0.65, 0.5, 0.3, 0.2, 0.1, 0.1, 0.1])],
        "uniform": [run([0.9, 0.8, 0.7, 0.6, 0.55, 0.5, 0.45, 0.4, 0.4, 0.4, 0.4])],
        "random": [run([0.9, 0.85, 0.8, 0.75, 0.7, 0.65, 0.6, 0.55, 0.5, 0.5, 0.5])],
        "offline": [run([0.2, 0.2])],  # a constant line is no rival
    }
    curves = error_curves(runs, constant={"offline"}, points=101)
    found = lead(curves, runs)
    assert found is not None and found.leads
    assert found.rival == "uniform"
    assert found.final == 0.1 and found.rival_final == 0.4
    assert 50.0 < found.since_s <= 51.0  # just after the tie at t = 50 s
    assert found.since_step == 6  # the first record at or after that time
    assert found.line() == (
        "rliac leads at the end (0.1000 against 0.4000 for uniform) and from step 6 on (t = 51 s)."
    )


def test_no_lead_at_the_end_says_who_is_lower() -> None:
    runs = {
        "rliac": [run([0.9, 0.5, 0.4]), run([0.9, 0.6, 0.5])],
        "uniform": [run([0.9, 0.5, 0.3]), run([0.9, 0.4, 0.3])],
    }
    found = lead(error_curves(runs), runs)
    assert found is not None and not found.leads and found.since_step is None
    assert (
        found.line() == "rliac does not lead at the end: uniform is lower (0.3000 against 0.4500)."
    )


def test_no_line_without_rliac_or_rivals() -> None:
    runs = {"uniform": [run([0.9, 0.5])], "random": [run([0.9, 0.6])]}
    assert lead(error_curves(runs), runs) is None
    only = {"rliac": [run([0.9, 0.5])]}
    assert lead(error_curves(only), only) is None
    assert np.isfinite(error_curves(only)["rliac"].mean).all()
