from __future__ import annotations

import json
import subprocess
import sys

import distributed
import pytest

from rliac_eval.exploration.learners import LearnerSpec
from rliac_eval.exploration.logs import read_csv
from rliac_eval.exploration.runner import (
    RESULTS_FILE,
    RUNS_DIR,
    execute,
    is_finished,
    make_specs,
    prepare_output,
    report,
)
from rliac_eval.results import load_results


def specs(**kw):  # type: ignore[no-untyped-def]
    return make_specs(
        kw.pop("strategies", ["rliac", "random"]),
        runs=kw.pop("runs", 2),
        seed=7,
        learner=LearnerSpec("sgd"),
        steps=kw.pop("steps", 15),
        samples_per_frame=10,
        **kw,
    )


def same_log(a, b, key: str) -> bool:  # type: ignore[no-untyped-def]
    """Identical CSV logs (text, so NaN fields compare equal) with more than the initial row."""
    ta, tb = ((d / RUNS_DIR / f"{key}.csv").read_text() for d in (a, b))
    return ta == tb and len(read_csv(a / RUNS_DIR / f"{key}.csv")) > 1


def test_resumable_runner_skips_finished_runs(tmp_path, env, pixels) -> None:  # type: ignore[no-untyped-def]
    prepare_output(tmp_path, env, pixels)
    sp = specs()
    first = execute(sp[:2], tmp_path)
    assert all(is_finished(tmp_path, s) for s in sp[:2])
    assert not is_finished(tmp_path, sp[2])
    stamp = {s.key: (tmp_path / RUNS_DIR / f"{s.key}.csv").stat().st_mtime_ns for s in sp[:2]}
    done_now = []
    all_runs = execute(sp, tmp_path, on_done=lambda summary: done_now.append(summary["key"]))
    assert sorted(done_now) == sorted(s.key for s in sp[2:])  # only the missing ones ran
    for s in sp[:2]:
        assert (tmp_path / RUNS_DIR / f"{s.key}.csv").stat().st_mtime_ns == stamp[s.key]
    assert [r["key"] for r in all_runs] == [s.key for s in sp]
    assert all_runs[:2] == first
    # other parameters are another run: not reused
    longer = specs(steps=16)
    assert not is_finished(tmp_path, longer[0])


def test_process_pool_gives_the_serial_result(tmp_path, env, pixels) -> None:  # type: ignore[no-untyped-def]
    sp = specs(strategies=["uniform"], runs=2)
    a, b = tmp_path / "serial", tmp_path / "pool"
    for out in (a, b):
        prepare_output(out, env, pixels)
    execute(sp, a)
    execute(sp, b, jobs=2)
    for s in sp:
        assert same_log(a, b, s.key)


def test_dask_local_cluster_matches_the_process_pool(tmp_path, env, pixels) -> None:  # type: ignore[no-untyped-def]
    sp = specs(strategies=["rliac"], runs=1)
    a, b = tmp_path / "pool", tmp_path / "dask"
    for out in (a, b):
        prepare_output(out, env, pixels)
    execute(sp, a, jobs=2)
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, dashboard_address=None, processes=True
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        execute(sp, b, scheduler=client)
    assert same_log(a, b, sp[0].key)


def test_report_writes_curves_table_and_results(tmp_path, env, pixels) -> None:  # type: ignore[no-untyped-def]
    prepare_output(tmp_path, env, pixels)
    sp = specs(strategies=["rliac", "random", "offline"], runs=2)
    summaries = execute(sp, tmp_path)
    rep = report(tmp_path, env, sp, summaries, provenance={"command": "test"})
    for name in (
        "error_curves.png",
        "time_allocation.png",
        "regions.png",
        "table.md",
        RESULTS_FILE,
    ):
        assert (tmp_path / name).stat().st_size > 0
    # the table names its learner (reproduce --quick runs a lighter one than the paper's)
    assert (
        "learner: sgd (defaults), 10 pixels learnt a frame\n" in (tmp_path / "table.md").read_text()
    )
    results = json.loads((tmp_path / RESULTS_FILE).read_text())
    assert results["task"] == "exploration" and results["command"] == "test"
    assert results["environment_sha256"] == env.fingerprint
    assert {row["strategy"] for row in results["table"]} == {"rliac", "random", "offline"}
    assert len(results["runs"]) == 6
    # the checks of issue 21 items 3-4, in the results and under the table (15 steps: not measured)
    assert results["checks"]["memory"].startswith("memory: mean error at step 3000")
    assert "not measured (rliac, random: runs end before step 3000)" in results["checks"]["memory"]
    assert results["checks"]["memory"] + "\n" in (tmp_path / "table.md").read_text()
    assert rep.curves["offline"].constant
    # one shared-schema results file per strategy, readable by the leaderboard
    shared = load_results(tmp_path / "exploration-rliac.json")
    assert shared.task == "exploration" and shared.method == "rliac" and not shared.higher_is_better
    assert shared.metrics["auc_mean"] == pytest.approx(rep.curves["rliac"].areas().mean())
    assert len(shared.curves["error"]["time_s"]) == len(shared.curves["error"]["mean"])
    row = next(r for r in rep.table if r["strategy"] == "random")
    assert 0.0 <= row["share_corridor"] <= 1.0


def test_an_output_folder_of_another_environment_is_refused_unless_forced(
    tmp_path, env, pixels
) -> None:  # type: ignore[no-untyped-def]
    from dataclasses import replace

    from rliac_data.errors import EvaluationError
    from rliac_eval.exploration.runner import claim_output

    sp = specs(strategies=["random"], runs=2, environment=env.fingerprint, pixels="p1")
    prepare_output(tmp_path, env, pixels)
    execute(sp, tmp_path)
    report(
        tmp_path,
        env,
        sp,
        [json.loads((tmp_path / RUNS_DIR / f"{s.key}.json").read_text()) for s in sp],
    )
    claim_output(tmp_path, env)  # its own runs: nothing to say
    other = replace(env, eval_frames=env.eval_frames[:-1])  # another split: another environment
    assert other.fingerprint != env.fingerprint
    before = sorted(p.name for p in tmp_path.rglob("*"))
    with pytest.raises(EvaluationError, match="another environment"):
        claim_output(tmp_path, other)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before  # nothing touched
    claim_output(tmp_path, other, force=True)
    assert not list((tmp_path / RUNS_DIR).iterdir())
    assert not list(tmp_path.glob("exploration-*.json")) and not (tmp_path / RESULTS_FILE).exists()
    # a run of the same environment with another pixel cache is not reused
    assert all(is_finished(tmp_path, s) is False for s in sp)
    execute(sp, tmp_path)
    assert is_finished(tmp_path, sp[0])
    assert not is_finished(tmp_path, replace(sp[0], pixels="p2"))
    assert not is_finished(tmp_path, replace(sp[0], environment="another"))


def test_a_run_made_by_other_code_is_computed_again(tmp_path, env, pixels, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    import rliac_eval.exploration.runner as runner

    prepare_output(tmp_path, env, pixels)
    sp = specs(strategies=["uniform"], runs=1)
    execute(sp, tmp_path)
    stored = json.loads((tmp_path / RUNS_DIR / f"{sp[0].key}.json").read_text())
    assert stored["spec"]["code"] == runner.run_code_fingerprint()
    assert is_finished(tmp_path, sp[0])
    monkeypatch.setattr(runner, "run_code_fingerprint", lambda: "an edited simulator")
    assert not is_finished(tmp_path, sp[0])
    done_now: list[str] = []
    execute(sp, tmp_path, on_done=lambda summary: done_now.append(summary["key"]))
    assert done_now == [sp[0].key]  # computed again, and stamped with the code that made it
    again = json.loads((tmp_path / RUNS_DIR / f"{sp[0].key}.json").read_text())
    assert again["spec"]["code"] == "an edited simulator"


def test_the_run_code_fingerprint_covers_every_module_the_loop_runs() -> None:
    """Every rliac module that the loop and its learners load is hashed, or is said not to decide a run."""
    from rliac_eval.exploration.runner import RUN_CODE_MODULES

    # read by the loop only through files made and keyed before it (the environment, whose
    # fingerprint is its content, and the pixel cache), or loaded by a package's __init__
    # without the loop calling them
    not_deciding = (
        "rliac_data",
        "rliac_eval.isl.features",
        "rliac_eval.isl.superpixels",
        "rliac_eval.metrics",
    )
    code = (
        "import sys; import rliac_eval.exploration.simulator, rliac_eval.exploration.learners;"
        " print(' '.join(m for m in sys.modules if m.startswith('rliac')))"
    )
    loaded = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.split()
    packages = {m.rpartition(".")[0] for m in loaded}
    modules = [m for m in loaded if m not in packages and m != "rliac_eval.metrics.f1"]
    missing = [
        m for m in modules
        if m not in RUN_CODE_MODULES and not m.startswith(not_deciding)
    ]  # fmt: skip
    assert "rliac_eval.exploration.simulator" in modules and not missing
    assert "rliac_eval.metrics.f1" in RUN_CODE_MODULES  # the error score is the loop's


def test_discrimination_says_when_the_benchmark_cannot_tell_strategies_apart() -> None:
    from rliac_eval.exploration.runner import discrimination

    def uniform(at_1000: float, at_3000: float) -> dict:  # type: ignore[type-arg]
        return {"config": {"strategy": "uniform"}, "room_error": {"1000": at_1000, "3000": at_3000}}

    table = [
        {"strategy": "rliac", "runs": 5, "auc_mean": 0.40, "auc_std": 0.02},
        {"strategy": "uniform", "runs": 5, "auc_mean": 0.42, "auc_std": 0.02},
        {"strategy": "offline", "runs": 1, "auc_mean": 0.10, "auc_std": 0.0},
    ]
    flat = discrimination([uniform(0.50, 0.48), uniform(0.52, 0.50)], table)
    assert "falls 0.020 from step 1000 to 3000 (n=2; expected >= 0.05: FAILS" in flat
    # se = 0.02 / sqrt(4) each; gap 0.02 / sqrt(2 x 0.01^2) = 1.4 standard errors; offline left out
    assert "gap 0.0200 = 1.4 standard errors (rliac against uniform)" in flat
    falling = discrimination([uniform(0.60, 0.50)], table)
    assert "falls 0.100" in falling and "holds" in falling
    short = discrimination(
        [{"config": {"strategy": "uniform"}, "room_error": {"300": 0.5}}], table[:1]
    )
    assert "not measured" in short and "fewer than two" in short


def test_memory_check_compares_each_strategy_at_step_300_and_3000() -> None:
    from rliac_eval.exploration.runner import memory_check
    from rliac_eval.exploration.simulator import StepRecord

    def run(at_300: float, at_3000: float, steps: int = 3000) -> tuple[StepRecord, ...]:
        # the error is logged every step, carried between evaluations
        return tuple(
            StepRecord(
                k, 10.0 * k, 0, "room", "f", 0.9 if k < 300 else at_300 if k < 3000 else at_3000
            )
            for k in range(steps + 1)
        )

    # uniform: differences -0.10 and -0.20: mean -0.15, t interval -0.15 +- 12.706 x 0.05
    keeps = memory_check({"uniform": [run(0.6, 0.5), run(0.6, 0.4)], "offline": [run(0.1, 0.9)]})
    assert "uniform 0.600 -> 0.450 (-0.150 [-0.785, +0.485], n=2)" in keeps
    assert keeps.endswith("holds (not above)") and "offline" not in keeps
    forgets = memory_check({"rliac": [run(0.5, 0.6)], "uniform": [run(0.6, 0.5)]})
    assert "rliac 0.500 -> 0.600 (+0.100, n=1)" in forgets  # one run: no interval
    assert "FAILS: error above for rliac, interval includes 0" in forgets  # n = 1: no interval
    rises = memory_check({"rliac": [run(0.5, 0.6), run(0.5, 0.62)]})
    assert "(+0.110 [-0.017, +0.237], n=2)" in rises and "interval includes 0" in rises
    clear = memory_check({"rliac": [run(0.5, 0.6), run(0.5, 0.61), run(0.5, 0.6)]})
    assert clear.endswith("FAILS: error above for rliac, significant")
    short = memory_check({"rliac": [run(0.5, 0.5, steps=400)], "uniform": [run(0.6, 0.5)]})
    assert "holds" in short and short.endswith("not measured: rliac")
    assert "not measured (rliac: runs end before step 3000)" in memory_check(
        {"rliac": [run(0.5, 0.5, steps=400)]}
    )
