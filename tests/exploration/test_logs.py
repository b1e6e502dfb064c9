from __future__ import annotations

import math

import numpy as np
import pytest

from rliac_data.errors import EvaluationError
from rliac_eval.exploration.learners import LearnerSpec
from rliac_eval.exploration.logs import (
    format_reference_log,
    parse_reference_log,
    read_csv,
    read_reference_log,
    write_csv,
    write_reference_log,
)
from rliac_eval.exploration.simulator import SimulationConfig, simulate


def test_csv_round_trip(tmp_path, env, pixels) -> None:  # type: ignore[no-untyped-def]
    r = simulate(
        env,
        pixels,
        LearnerSpec("sgd").build(0),
        SimulationConfig("random", steps=12, samples_per_frame=10),
    )
    write_csv(tmp_path / "run.csv", r.records)
    back = read_csv(tmp_path / "run.csv")
    assert len(back) == len(r.records)
    for a, b in zip(back, r.records, strict=True):
        for name in ("step", "region", "area", "frame", "time_s", "error", "move_s", "learn_s"):
            assert getattr(a, name) == getattr(b, name)
        assert (
            math.isnan(a.region_error) and math.isnan(b.region_error)
        ) or a.region_error == b.region_error


def test_reference_log_round_trip(tmp_path, env, pixels) -> None:  # type: ignore[no-untyped-def]
    r = simulate(
        env,
        pixels,
        LearnerSpec("sgd").build(0),
        SimulationConfig("rliac", steps=8, samples_per_frame=10),
    )
    path = tmp_path / "run.log"
    write_reference_log(path, r.records, r.region_scores)
    text = path.read_text()
    assert text.count("Region scores") == 9
    assert "Current region = " in text and "Time = " in text
    back = read_reference_log(path)
    assert [b.region for b in back] == [a.region for a in r.records]
    assert np.allclose([b.time_s for b in back], [a.time_s for a in r.records], atol=5e-4)
    expected = [1.0 - np.nanmean(row) for row in r.region_scores]
    assert np.allclose([b.error for b in back], expected, atol=1e-5)


def test_reads_the_reference_programs_text_with_its_preamble() -> None:
    text = (
        "%YAML:1.0\nuse_backward: 1\n"  # the parameter files the reference writes first
        "Region scores\n0.5 nan 0.7 \nCurrent region = 3\nTime = 12\n"
        "Region scores\n-nan -nan \nCurrent region = 0\nTime = 20\n"
    )
    recs = parse_reference_log(text)
    assert [r.time_s for r in recs] == [12.0, 20.0]
    assert [r.region for r in recs] == [3, 0]
    assert recs[0].error == pytest.approx(1 - 0.6)
    assert math.isnan(recs[1].error)


def test_malformed_reference_logs_name_the_line() -> None:
    with pytest.raises(EvaluationError, match="line 2"):
        parse_reference_log("Region scores\n0.5 abc\nTime = 1\n", source="x.log")
    with pytest.raises(EvaluationError, match="no 'Region scores'"):
        parse_reference_log("hello\n")
    with pytest.raises(EvaluationError, match="one row of region scores"):
        format_reference_log([], np.zeros((1, 2)))
