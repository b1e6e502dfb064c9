"""``rliac-data convert`` end to end: recognition, summary, flags, errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from click.testing import CliRunner

from rliac_data.cli import main
from rliac_data.converters import write_native
from rliac_data.mcap.reader import open_dataset
from rliac_data.synth import generate


def make_bag(tmp_path: Path) -> Path:
    building = generate("office", frames=20, seed=2, size=(80, 60))
    return write_native("ensta-rosbag", building, tmp_path / "robot.bag", quiet=True).path


def test_convert_auto_prints_what_it_found_and_a_summary(tmp_path: Path) -> None:
    bag = make_bag(tmp_path)
    split = tmp_path / "split.txt"
    split.write_text("# held out\nrobot/robot_4\n\nrobot/robot_9\n")
    out = tmp_path / "robot.mcap"
    result = CliRunner().invoke(
        main, ["convert", str(bag), str(out), "--every", "2", "--eval-split", str(split), "-q"]
    )
    assert result.exit_code == 0, result.output
    assert "recognised: ROS 1 bag robot.bag" in result.output and "(--from ensta)" in result.output
    assert "frames written: 10" in result.output
    assert "frames subsampled away: 10" in result.output
    assert "frames skipped: 0" in result.output
    assert "frames/s" in result.output and "output size:" in result.output
    with open_dataset(out) as ds:
        assert len(ds) == 10 and ds.eval_split == ("robot/robot_4",)
    # existing output: one-line error, exit 1, file untouched; --force replaces it
    before = out.read_bytes()
    again = CliRunner().invoke(main, ["convert", str(bag), str(out), "--from", "ensta", "-q"])
    assert again.exit_code == 1 and again.output.startswith("error: ")
    assert "--force" in again.output and "Traceback" not in again.output
    assert out.read_bytes() == before
    forced = CliRunner().invoke(main, ["convert", str(bag), str(out), "--force", "-q"])
    assert forced.exit_code == 0 and "frames written: 20" in forced.output


def test_bad_flags_and_sources_are_one_line_errors(tmp_path: Path) -> None:
    bag = make_bag(tmp_path)
    runner = CliRunner()
    both = runner.invoke(
        main, ["convert", str(bag), str(tmp_path / "o.mcap"), "--every", "2", "--rate", "1"]
    )
    assert both.exit_code == 1 and "at most one of --every and --rate" in both.output
    wrong = runner.invoke(main, ["convert", str(bag), str(tmp_path / "o.txt")])
    assert wrong.exit_code == 1 and "ending in .mcap" in wrong.output
    empty = tmp_path / "empty"
    empty.mkdir()
    res = runner.invoke(main, ["convert", str(empty), str(tmp_path / "o.mcap")])
    assert res.exit_code == 1 and "empty" in res.output
    assert not (tmp_path / "o.mcap").exists()


def test_help_has_an_example_and_is_fast() -> None:
    result = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "rliac_data.cli", "convert", "--help"],
        capture_output=True,
        text=True,
        check=False,
    )
    if result.returncode != 0:  # no __main__: call through click instead
        result = subprocess.run(
            [
                sys.executable,
                "-X",
                "importtime",
                "-c",
                "from rliac_data.cli import main; main()",
                "convert",
                "--help",
            ],
            capture_output=True,
            text=True,
            check=False,
        )
    assert result.returncode == 0, result.stderr[-2000:]
    assert (
        "Example:" in result.stdout and "rliac-data convert office.bag office.mcap" in result.stdout
    )
    imported = {
        line.rsplit("|", 1)[-1].strip()
        for line in result.stderr.splitlines()
        if line.startswith("import time:")
    }
    assert "click" in imported  # the parse works
    for heavy in ("rosbags", "cv2", "open3d", "torch"):
        assert heavy not in imported, heavy


def test_subsampler_and_options_validation(tmp_path: Path) -> None:
    import pytest

    from rliac_data.converters import (
        ConversionSummary,
        ConvertOptions,
        Skipped,
        read_eval_split,
    )
    from rliac_data.errors import ConversionError

    every = ConvertOptions(every=3).subsampler()
    assert [every.keep(i * 10) for i in range(7)] == [True, False, False, True, False, False, True]
    ms = 1_000_000
    rate = ConvertOptions(rate_hz=2.0).subsampler()  # one frame per 500 ms of source time
    stamps = [0, 200, 400, 500, 700, 1100, 1200]
    assert [rate.keep(t * ms) for t in stamps] == [True, False, False, True, False, True, False]
    for bad in ({"every": 0}, {"rate_hz": -1.0}, {"every": 2, "rate_hz": 1.0}):
        with pytest.raises(ConversionError):
            ConvertOptions(**bad)  # type: ignore[arg-type]
    split = tmp_path / "s.txt"
    split.write_text("a/a_1  # first\n\n# comment\nb/b_2\n")
    assert read_eval_split(split) == ("a/a_1", "b/b_2")
    with pytest.raises(ConversionError, match="Cannot read the eval split"):
        read_eval_split(tmp_path / "missing.txt")
    summary = ConversionSummary(
        source=tmp_path,
        source_format="ensta",
        frames_written=3,
        skipped=(Skipped("x/x_1", "unreadable rgb"), Skipped("x/x_4", "unreadable rgb")),
    ).timed(2.0, 3 * 2**20)
    lines = summary.lines()
    assert "frames skipped: 2" in lines and "  2 x unreadable rgb: x/x_1, x/x_4" in lines
    assert "duration: 2.0 s (1.5 frames/s)" in lines and "output size: 3.0 MiB" in lines
