"""Bad files give one clear line naming the file, exit code 1, no traceback."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner
from mcap.writer import Writer

from rliac_data.cli import main
from rliac_data.errors import DatasetError
from rliac_data.mcap.reader import open_dataset


def _bad_files(tmp_path: Path, good: Path) -> dict[str, tuple[Path, str]]:
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    text = tmp_path / "text.mcap"
    text.write_text("hello\n")
    truncated = tmp_path / "truncated.mcap"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    foreign = tmp_path / "foreign.mcap"
    with open(foreign, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2")
        w.finish()
    return {
        "missing": (tmp_path / "nope.mcap", "no such file"),
        "empty": (empty, "empty file"),
        "not mcap": (text, "not an MCAP file"),
        "truncated": (truncated, "truncated"),
        "no metadata": (foreign, "without the 'rliac' metadata"),
    }


def test_reader_errors_name_the_file(tmp_path: Path, write_dataset) -> None:
    good = write_dataset(3)
    for case, (path, expected) in _bad_files(tmp_path, good).items():
        with pytest.raises(DatasetError, match=expected) as info:
            open_dataset(path)
        assert str(path) in str(info.value), case


@pytest.mark.parametrize("command", ["info", "verify"])
def test_cli_prints_one_line_and_exits_1(tmp_path: Path, write_dataset, command: str) -> None:
    good = write_dataset(3)
    runner = CliRunner()
    for case, (path, _) in _bad_files(tmp_path, good).items():
        result = runner.invoke(main, [command, str(path)])
        assert result.exit_code == 1, (case, result.output)
        assert "Traceback" not in result.output
        assert str(path) in result.output


def test_missing_required_topics(tmp_path: Path, small_camera) -> None:
    from rliac_data.mcap.writer import DatasetWriter

    path = tmp_path / "no_rgb.mcap"
    w = DatasetWriter(path, dataset_name="x", camera=small_camera)
    w._register_frame("a/a_0", 1)  # a frame without rgb and depth
    w.close()
    with pytest.raises(DatasetError, match="required topics missing"):
        open_dataset(path)
    result = CliRunner().invoke(main, ["verify", str(path)])
    assert result.exit_code == 1
    assert "no /camera/rgb/image_raw" in result.output


def test_verify_and_info_on_a_good_file(write_dataset) -> None:
    path = write_dataset(4)
    runner = CliRunner()
    result = runner.invoke(main, ["verify", str(path)])
    assert result.exit_code == 0, result.output
    assert "4 frames" in result.output and ": ok" in result.output
    result = runner.invoke(main, ["info", str(path), "--json"])
    assert result.exit_code == 0
    import json

    info = json.loads(result.output)
    assert info["frames"] == 4 and info["image_size"] == [64, 48]
    assert info["topics"]["/camera/rgb/image_raw"]["count"] == 4
    assert info["eval_split"] == 1 and info["gt_coverage"] == 1.0
    assert info["grid"]["cells"] == [30, 20]


def test_verify_finds_a_corrupt_chunk(write_dataset, tmp_path: Path) -> None:
    path = write_dataset(4)
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0xFF  # inside the compressed chunk data
    bad = tmp_path / "flipped.mcap"
    bad.write_bytes(bytes(data))
    result = CliRunner().invoke(main, ["verify", str(bad)])
    assert result.exit_code == 1
    assert "problem" in result.output
