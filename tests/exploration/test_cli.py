from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from rliac_data.converters import write_native
from rliac_data.synth import generate
from rliac_eval.cli import main


def test_exploration_cli_end_to_end_resumes_and_imports_logs(tmp_path: Path) -> None:
    data = tmp_path / "short.mcap"
    building = generate("short-corridor", frames=50, seed=1, size=(64, 48))
    write_native("mcap", building, data, quiet=True)
    out = tmp_path / "out"
    args = [
        "exploration", str(data), "--strategy", "rliac,random", "-s", "offline",
        "--runs", "2", "--steps", "12", "--out", str(out), "--learner", "sgd",
        "--samples-per-frame", "50", "--log-format", "reference", "-q",
        "--learner-param", "alpha=0.001",
    ]  # fmt: skip
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    assert "| rliac |" in res.output and "results:" in res.output
    for name in ("error_curves.png", "time_allocation.png", "regions.png", "table.md"):
        assert (out / name).exists()
    logs = sorted((out / "runs").glob("*.log"))
    assert len(logs) == 6
    results = json.loads((out / "report" / "exploration_results.json").read_text())
    # <out>/*.json are shared-schema results, one per strategy (the leaderboard's input)
    assert sorted(p.name for p in out.glob("*.json")) == [
        "exploration-offline.json", "exploration-random.json", "exploration-rliac.json"
    ]  # fmt: skip
    assert results["parameters"]["steps"] == 12 and len(results["runs"]) == 6
    assert results["runs"][0]["spec"]["learner"] == {"name": "sgd", "params": {"alpha": 0.001}}
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.csv")}
    # a second call resumes (nothing re-run) and plots an imported reference log beside the runs
    res2 = CliRunner().invoke(main, [*args, "--import-log", str(logs[0])])
    assert res2.exit_code == 0, res2.output
    assert {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.csv")} == stamps
    assert f"| log:{logs[0].stem} |" in res2.output


def test_exploration_cli_errors_are_one_line(tmp_path: Path) -> None:
    res = CliRunner().invoke(
        main, ["exploration", str(tmp_path / "x.mcap"), "--out", str(tmp_path), "-q"]
    )
    assert res.exit_code == 1
    assert res.output.startswith("error: ") and "no such dataset" in res.output
    res = CliRunner().invoke(
        main, ["exploration", "long-corridor", "-s", "nope", "--out", str(tmp_path)]
    )
    assert res.exit_code == 2 and "unknown strategies" in res.output
    res = CliRunner().invoke(
        main, ["exploration", "long-corridor", "--empty-share", "1.5", "--out", str(tmp_path)]
    )
    assert res.exit_code == 2 and "--empty-share" in res.output and "Traceback" not in res.output


def test_runs_are_reused_only_from_the_same_inputs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    base = ["exploration", "short-corridor", "-s", "rliac,random", "--runs", "1", "--steps", "6"]
    base += ["--size", "64x48", "--learner", "sgd", "--samples-per-frame", "20", "--out", str(out)]
    base += ["-q"]

    def run(*extra: str) -> tuple[int, str, dict[str, int]]:
        res = CliRunner().invoke(main, [*base, *extra])
        stamps = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.csv")}
        return res.exit_code, res.output, stamps

    code, output, first = run("--frames", "40")
    assert code == 0, output
    # the same command again: every run reused
    assert run("--frames", "40")[2] == first
    # another --frames is another environment: refused, and nothing in --out is touched
    table = (out / "table.md").read_text()
    code, output, stamps = run("--frames", "50")
    assert code == 1 and output.startswith("error: ") and "another environment" in output
    assert "--force" in output and stamps == first and (out / "table.md").read_text() == table
    code, output, stamps = run("--frames", "50", "--force")
    assert code == 0, output
    assert set(stamps) == set(first) and all(stamps[k] != first[k] for k in first)
    results = json.loads((out / "report" / "exploration_results.json").read_text())
    assert results["parameters"]["frames"] == 50 and results["environment"]["frames"] == 50
    for run_summary in results["runs"]:
        assert run_summary["spec"]["environment"] == results["environment_sha256"]
    # same environment, other learner or pixel cache: recomputed without a question
    code, output, other = run("--frames", "50", "--learner-param", "alpha=0.01")
    assert code == 0 and all(other[k] != stamps[k] for k in stamps)
    code, output, again = run(
        "--frames", "50", "--learner-param", "alpha=0.01", "--max-pixels", "200"
    )
    assert code == 0 and all(again[k] != other[k] for k in other)
    keys = {r["spec"]["pixels"] for r in json.loads(
        (out / "report" / "exploration_results.json").read_text())["runs"]}  # fmt: skip
    assert keys == {(out / "pixels.key").read_text()}
    # edited feature or segmentation code: another pixel cache, so the runs are made again
    import rliac_eval.exploration.experiment as experiment

    made = {(out / "pixels.key").read_text()}
    real = experiment.code_hash
    monkeypatch.setattr(
        experiment, "code_hash",
        lambda *m: "edited" if m == experiment.PIXEL_CODE_MODULES else real(*m),
    )  # fmt: skip
    code, output, edited = run(
        "--frames", "50", "--learner-param", "alpha=0.01", "--max-pixels", "200"
    )
    assert code == 0 and all(edited[k] != again[k] for k in again)
    assert {(out / "pixels.key").read_text()} != made


def test_cnn_features_need_weights_and_a_library_call_without_them_says_so(
    tmp_path: Path,
) -> None:
    from rliac_data.errors import RliacWarning
    from rliac_eval.exploration.experiment import ExperimentOptions, run_experiment

    res = CliRunner().invoke(
        main, ["exploration", "short-corridor", "--features", "cnn", "--out", str(tmp_path), "-q"]
    )
    assert res.exit_code == 1 and res.output.startswith("error: ") and "--weights" in res.output
    assert not any(tmp_path.iterdir())  # refused before anything was generated
    room = tmp_path / "room.mcap"  # 10 frames: GoogLeNet is slow on one core
    write_native("mcap", generate("room", frames=10, seed=0, size=(64, 48)), room, quiet=True)
    options = ExperimentOptions(
        env=str(room), out=tmp_path / "lib", strategies=("random",), runs=1, steps=3,
        learner="sgd", features="cnn", samples_per_frame=10, quiet=True,
        score_empty_frames=True,  # 4x3 CNN cells at 64x48: the held-out frame has no salient one
    )  # fmt: skip
    with pytest.warns(RliacWarning, match="random initialisation"):
        run_experiment(options)
    results = json.loads((tmp_path / "lib" / "report" / "exploration_results.json").read_text())
    assert any("random initialisation" in w for w in results["warnings"])
    assert "warning: CNN features" in (tmp_path / "lib" / "table.md").read_text()
    # a second call reuses the cache, and still says it
    with pytest.warns(RliacWarning, match="random initialisation"):
        run_experiment(options)


def test_a_generated_building_at_its_own_size_is_announced_first(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No --frames: the office's own 4000 frames; the cost is said before anything is written."""
    import rliac_data.converters as converters

    def stop(*_args: object, **_kwargs: object) -> None:
        raise SystemExit(3)  # the generation would start here

    monkeypatch.setattr(converters, "write_native", stop)
    res = CliRunner().invoke(
        main, ["exploration", "office", "--size", "640x480", "--out", str(tmp_path), "-q"]
    )
    assert res.exit_code == 3
    assert res.output.startswith("exploration: office: 4000 frames of 640x480 (mcap): expect ")
    assert "min of generation, segmentation and features" in res.output
    assert not list(tmp_path.glob("*.mcap"))
