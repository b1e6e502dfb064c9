"""Frame intervals and Holm-corrected pairwise marks in the leaderboard tables."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rliac_eval.leaderboard import build_entries, load_all, render, task_tables
from rliac_eval.leaderboard.pairwise import table_tests
from rliac_eval.metrics import SaliencyMetrics
from rliac_eval.results import Provenance, Results
from rliac_eval.stats import holm, saliency_sample, with_frame_statistics


def _scored(shift: float, seed: int, frames: int = 25) -> SaliencyMetrics:
    rng = np.random.default_rng(seed)
    truth = np.random.default_rng(99)
    m = SaliencyMetrics()
    for k in range(frames):
        target = truth.random((6, 8)) < 0.4
        score = np.clip(rng.normal(0.4, 0.2, target.shape) + shift * target, 0, 1)
        m.update((score * 255).astype(np.uint8), target, frame=f"f{k}")
    return m


def _record(method: str, metric: SaliencyMetrics, seed: int | None = None) -> Results:
    s = metric.compute()
    return Results(
        task="saliency",
        dataset="office",
        method=method,
        metrics={"auc": s.auc, "max_f": s.f_measure.value, "mae": s.mae, "frames_used": s.frames},
        curves={},
        provenance=Provenance(dataset_content_hash="abc", seed=seed),
    )


def test_single_runs_show_frame_intervals_and_significant_pairs(tmp_path: Path) -> None:
    scored = {"strong": _scored(0.5, 1), "weak": _scored(0.05, 2), "weak2": _scored(0.05, 3)}
    records = {m: _record(m, s) for m, s in scored.items()}
    records = with_frame_statistics(records, {m: saliency_sample(s) for m, s in scored.items()})
    paths = [r.save(tmp_path / f"{m}.json") for m, r in records.items()]
    entries = build_entries(load_all(paths))
    [grid] = task_tables(entries)
    assert "better than" in grid.header
    md = render(entries, "md")
    assert "One run per cell: no spread" not in md
    assert (
        "intervals over frames: paired frame bootstrap, percentile, 1000 resamples of n = 25" in md
    )
    assert "3 tests (paired frame bootstrap), Holm-corrected over this table" in md
    rows = {r[0].text: r for r in grid.rows}
    col = grid.header.index("better than")
    assert set(rows["strong"][col].text.split(", ")) == {"weak", "weak2"}
    assert rows["weak"][col].text == "-"  # two equally weak maps: no significant difference
    ci = rows["strong"][grid.header.index("95% CI of auc")].value
    iv = records["strong"].intervals["auc"]
    assert ci is not None and (ci.ci_low, ci.ci_high) == (iv["low"], iv["high"])
    tests = table_tests(sorted(entries, key=lambda e: e.method), "auc")
    np.testing.assert_allclose([t.p_holm for t in tests], holm([t.p for t in tests]))
    csv = render(entries, "csv")
    assert "frame bootstrap" in csv


def test_seeds_are_compared_by_an_exact_permutation_test(tmp_path: Path) -> None:
    paths = []
    for method, base in (("a", 0.80), ("b", 0.70), ("c", 0.699)):
        for seed in range(5):
            r = _record(method, _scored(0.3, seed, frames=3), seed=seed)
            value = base + 0.001 * seed
            r = dataclasses.replace(r, metrics={**r.metrics, "auc": value})
            paths.append(r.save(tmp_path / f"{method}{seed}.json"))
    entries = build_entries(load_all(paths))
    tests = table_tests(entries, "auc")
    by_pair = {(t.a, t.b): t for t in tests}
    ab = by_pair[("a", "b")]
    assert ab.test == "exact permutation" and ab.n == "5"
    assert ab.p == pytest.approx(2 / 252) and ab.p_holm == pytest.approx(3 * 2 / 252)
    assert ab.significant and not by_pair[("b", "c")].significant
    md = render(entries, "md")
    assert "Student's t" in md and "exact permutation" in md


def test_runs_scored_apart_are_paired_through_their_frames_files(tmp_path: Path) -> None:
    strong, weak = _scored(0.5, 1), _scored(0.05, 2, frames=20)  # weak misses 5 frames
    paths = []
    for method, metric in (("strong", strong), ("weak", weak)):
        [rec] = with_frame_statistics(
            {method: _record(method, metric)}, {method: saliency_sample(metric)}
        ).values()
        assert not rec.comparisons  # scored alone
        paths.append(rec.save(tmp_path / f"{method}.json"))
        assert (tmp_path / f"{method}.frames.npz").is_file()
    entries = build_entries(load_all(paths))
    [t] = table_tests(entries, "auc")
    assert t.test == "paired frame bootstrap" and t.n == "20" and t.significant
    assert t.winner(True) == "strong"


def test_seeds_against_one_run_need_every_seed(tmp_path: Path) -> None:
    fixed = _scored(0.05, 2)
    paths = [
        next(
            iter(
                with_frame_statistics(
                    {"bms": _record("bms", fixed)}, {"bms": saliency_sample(fixed)}
                ).values()
            )
        ).save(tmp_path / "bms.json")
    ]
    for seed in range(3):
        m = _scored(0.5, 10 + seed)
        rec = with_frame_statistics(
            {"isl": _record("isl", m, seed=seed)}, {"isl": saliency_sample(m)}
        )
        paths.append(rec["isl"].save(tmp_path / f"isl{seed}.json"))
    entries = build_entries(load_all(paths))
    [t] = table_tests(entries, "auc")
    assert t.test == "paired frame bootstrap, every seed" and t.n == "3 seeds x 25 frames"
    assert t.a == "bms" and t.difference < 0 and t.significant
