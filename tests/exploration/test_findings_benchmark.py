"""benchmarks/exploration.py --findings / --ablation / --sweep end to end at a tiny size (issue 21)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
FACTORS = 7  # benchmarks/_findings.py's FACTORS (defaults + 6 switched back or on)
TINY = ["--frames", "120", "--size", "32x24", "--steps", "5", "--runs", "2", "--jobs", "1"]


def _bench(tmp_path: Path, *args: str) -> tuple[str, dict]:  # type: ignore[type-arg]
    out = tmp_path / "figures.json"
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "exploration.py"), *args, *TINY,
         "--cache", str(tmp_path / "cache"), "--json", str(out)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout, json.loads(out.read_text())


@pytest.mark.slow
def test_findings_prints_every_strategy_with_intervals_and_the_label(tmp_path: Path) -> None:
    text, figures = _bench(tmp_path, "--findings", "--buildings", "short-corridor,long-corridor")
    label = "NOT the paper's sizes: --runs 2 (paper 10); --steps 5 (paper 3000); --frames 120"
    assert text.count(label) >= 3  # the mode's first line and each table's header
    assert "--buildings short-corridor,long-corridor" in text
    for building in ("short-corridor", "long-corridor"):
        rows = {r["strategy"]: r for r in figures["findings"][building]["table"]}
        assert set(rows) == {"rliac", "iac", "uniform", "schmidhuber", "random", "offline"}
        for r in rows.values():
            assert r["runs"] == 2 and r["low"] <= r["area"] <= r["high"]
        assert 0.0 <= rows["uniform"]["share_corridor"] <= 1.0
        assert f"({building}: " in text and "s wall)" in text
        gaps = {g["against"]: g for g in figures["findings"][building]["gaps"]}
        assert set(gaps) == {"iac", "uniform", "schmidhuber", "random"}  # offline: no runs
        for name, g in gaps.items():
            assert g["gap"] == pytest.approx(rows["rliac"]["area"] - rows[name]["area"])
            assert g["p_min"] <= g["p"] <= g["p_holm"] <= 1.0
    assert "RL-IAC - uniform" in text and "95% t interval" in text
    assert "Holm over the 4 pairs" in text


@pytest.mark.slow
def test_ablation_and_sweep_print_the_gap_per_factor_and_share(tmp_path: Path) -> None:
    text, figures = _bench(tmp_path, "--ablation", "--sweep")
    assert "NOT the paper's sizes: --runs 2 (issue 21: 5)" in text
    rows = figures["ablation"]["rows"]
    labels = [r["label"] for r in rows]
    assert labels[0].startswith("defaults")
    assert len(rows) == FACTORS - 1  # the 300-frame row is left out under --frames
    assert any("frames without salient label" in x for x in labels)
    assert any("light forest" in x for x in labels) and any("planner exact" in x for x in labels)
    assert any("lockstep" in x for x in labels)
    assert "not run (--frames 120 given" in text
    for r in rows:
        assert r["low"] <= r["gap"] <= r["high"] and r["p"] <= r["p_holm"] <= 1.0
    # every row but the defaults says how far it moves the defaults' gap
    assert "change" not in rows[0]
    for r in rows[1:]:
        assert r["change"] == pytest.approx(r["gap"] - rows[0]["gap"])
        assert r["change_p"] <= r["change_p_holm"] <= 1.0 or np.isnan(r["change_p"])
    assert "how much each row moves the gap" in text
    shares = [r["label"] for r in figures["sweep"]["rows"]]
    assert [x.split(" ")[0] for x in shares] == ["0%", "25%", "50%", "75%"]
    assert "2 rooms" in shares[1] and "room regions" in shares[1]
    # the folders of rows that keep the building got the defaults' building and pixels
    assert (tmp_path / "cache" / "ablation" / "factor1" / "pixels.key").read_text() == (
        tmp_path / "cache" / "ablation" / "factor0" / "pixels.key"
    ).read_text()


def test_a_bad_strategy_is_one_line(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "exploration.py"), "--findings",
         "--strategies", "rliac,nope", "--cache", str(tmp_path)],
        cwd=ROOT, capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert done.returncode != 0 and "Traceback" not in done.stderr
    assert "unknown strategies ['nope']" in done.stderr
