"""Damage is named: one line naming the file, the chunk and ``rliac-data recover``; never a traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner
from core.damage_files import chunk_indexes, flip, write_ours

from rliac_data.cli import main as data_main
from rliac_data.errors import DamagedFileError
from rliac_data.mcap import reader
from rliac_data.mcap.reader import open_dataset
from rliac_data.verify import verify
from rliac_eval.cli import main as eval_main


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A sound file, one with a bit flipped in its third chunk, one cut short, one with its summary hit."""
    root = tmp_path_factory.mktemp("damage")
    good = write_ours(root / "good.mcap", "zstd")
    data = good.read_bytes()
    third = chunk_indexes(good)[2]
    out = {"good": good}
    out["flipped"] = root / "flipped.mcap"
    out["flipped"].write_bytes(flip(data, third, 0.5, 0x10))
    out["cut"] = root / "cut.mcap"
    out["cut"].write_bytes(data[: len(data) * 2 // 3])
    summary_hit = bytearray(data)
    summary_hit[-200] ^= 0x01  # inside the summary section (chunk indexes)
    out["summary"] = root / "summary.mcap"
    out["summary"].write_bytes(bytes(summary_hit))
    return out


@pytest.fixture(autouse=True)
def warn_afresh() -> None:
    """Damage is warned of once a process; each test here stands for its own run."""
    reader._WARNED.clear()


def _one_error_line(output: str) -> str:
    assert "Traceback" not in output
    errors = [line for line in output.splitlines() if line.startswith("error:")]
    assert len(errors) == 1, output
    return errors[0]


def test_a_flipped_bit_is_named_with_its_chunk(files: dict[str, Path]) -> None:
    with open_dataset(files["flipped"]) as ds, pytest.raises(DamagedFileError) as err:
        for _ in ds:
            pass
    text = str(err.value)
    index = chunk_indexes(files["good"])[2]
    assert str(files["flipped"]) in text
    assert f"chunk 3 of {len(chunk_indexes(files['good']))}" in text
    assert f"stamps {index.message_start_time}-{index.message_end_time} ns" in text
    assert "fails its CRC" in text or "does not decompress" in text
    assert "rliac-data recover" in text
    assert "\n" not in text


def test_cut_and_summary_damage_are_named_at_open(files: dict[str, Path]) -> None:
    with pytest.raises(DamagedFileError, match=r"cut short.*rliac-data recover"):
        open_dataset(files["cut"])
    with pytest.raises(DamagedFileError, match=r"summary is damaged.*CRC.*rliac-data recover"):
        open_dataset(files["summary"])


@pytest.mark.parametrize("case", ["flipped", "cut", "summary"])
def test_data_commands_print_one_line_and_exit_1(
    files: dict[str, Path], tmp_path: Path, case: str
) -> None:
    path = str(files[case])
    runner = CliRunner()
    for args in (
        ["info", path],
        ["export", path, str(tmp_path / "png")],
        ["segment", path, "-o", str(tmp_path / "seg.mcap"), "-q"],
    ):
        result = runner.invoke(data_main, args)
        assert result.exit_code == 1, (args, result.output)
        line = _one_error_line(result.output)
        assert path in line and "rliac-data recover" in line


@pytest.mark.parametrize("case", ["flipped", "cut"])
def test_every_command_that_reads_a_dataset_names_the_damage_in_one_line(
    files: dict[str, Path], tmp_path: Path, case: str
) -> None:
    path = str(files[case])
    runner = CliRunner()
    good = runner.invoke(
        eval_main,
        [
            "saliency",
            str(files["good"]),
            "--builtin",
            "bms",
            "--split",
            "all",
            "-q",
            "--out",
            str(tmp_path / "results"),
        ],
    )
    assert good.exit_code == 0, good.output
    out = str(tmp_path / "out")
    for main, args in (
        (data_main, ["annotate", path, "--out", f"{out}.json", "--no-serve", "-q"]),
        (eval_main, ["isl", path, "-o", out, "-q"]),
        (eval_main, ["predict", path, "-m", "bms", "--split", "all", "-o", out, "-q"]),
        (eval_main, ["boxes", path, "--proposals", "eb", "-o", out, "-q"]),
        (
            eval_main,
            [
                "exploration",
                path,
                "-s",
                "random",
                "--runs",
                "1",
                "--steps",
                "5",
                "--out",
                out,
                "-q",
            ],
        ),
        (
            eval_main,
            [
                "report",
                str(tmp_path / "results"),
                "-o",
                f"{out}.html",
                "--gallery-dataset",
                path,
                "--gallery-map",
                "bms",
            ],
        ),
    ):
        result = runner.invoke(main, args)
        assert result.exit_code == 1, (args, result.output)
        line = _one_error_line(result.output)
        assert path in line and "rliac-data recover" in line, (args, line)
    result = runner.invoke(data_main, ["verify", path])
    assert result.exit_code == 1 and "Traceback" not in result.output
    assert result.output.startswith(f"{path}: damaged: "), result.output


def test_skip_damaged_commands_count_the_lost_frames(
    files: dict[str, Path], tmp_path: Path
) -> None:
    path = str(files["flipped"])
    runner = CliRunner()
    for main, args in (
        (data_main, ["export", path, str(tmp_path / "png")]),
        (data_main, ["segment", path, "-o", str(tmp_path / "seg.mcap"), "-q"]),
        (eval_main, ["isl", path, "-o", str(tmp_path / "isl"), "-q"]),
        (
            eval_main,
            ["predict", path, "-m", "bms", "--split", "all", "-q", "-o", str(tmp_path / "bms")],
        ),
        (eval_main, ["boxes", path, "--proposals", "eb", "-o", str(tmp_path / "boxes"), "-q"]),
    ):
        reader._WARNED.clear()  # warned once a process: each command here is its own run
        result = runner.invoke(main, [*args, "--skip-damaged"])
        assert result.exit_code == 0, (args, result.output)
        assert f"{path}: skipping damaged data: 2 of 10 frames lost" in result.output, args
        # and its summary ends with the count
        assert result.output.rstrip().endswith(
            f"skipped damaged data: 2 of 10 frames of {path} left out; "
            "results record it (content hash ...~lost2)"
        ), (args, result.output)
    assert len(list((tmp_path / "bms").rglob("*.png"))) == 8
    (saved,) = (tmp_path / "boxes").glob("*.json")
    prov = json.loads(saved.read_text())["provenance"]
    assert prov["dataset_content_hash"].endswith("~lost2")


def test_workers_leave_the_warning_to_the_command(files: dict[str, Path], tmp_path: Path) -> None:
    path = str(files["flipped"])
    args = ["predict", path, "-m", "bms", "--split", "all", "-q", "-j", "2", "--skip-damaged"]
    result = subprocess.run(
        [
            sys.executable,
            "-c",
            "from rliac_eval.cli import main; main()",
            *args,
            "-o",
            str(tmp_path / "bms"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    lines = [line for line in result.stderr.splitlines() if "skipping damaged data" in line]
    assert len(lines) == 1, result.stderr  # not once more per worker process
    assert result.stderr.rstrip().endswith(
        f"2 of 10 frames of {path} left out; results record it (content hash ...~lost2)"
    )
    assert len(list((tmp_path / "bms").rglob("*.png"))) == 8


def test_eval_saliency_fails_on_damage_and_skips_with_the_option(
    files: dict[str, Path], tmp_path: Path
) -> None:
    path = str(files["flipped"])
    runner = CliRunner()
    args = ["saliency", path, "--builtin", "bms", "--split", "all", "-q"]
    result = runner.invoke(eval_main, [*args, "--out", str(tmp_path / "a")])
    assert result.exit_code == 1
    assert "rliac-data recover" in _one_error_line(result.output)

    result = runner.invoke(eval_main, [*args, "--out", str(tmp_path / "b"), "--skip-damaged"])
    assert result.exit_code == 0, result.output
    with open_dataset(files["flipped"], skip_damaged=True) as ds:
        lost = ds.lost_frames
        kept = len(ds)
    assert lost and kept + len(lost) == 10
    assert f"{len(lost)} of 10 frames lost" in result.output
    (saved,) = (tmp_path / "b").glob("*.json")
    prov = json.loads(saved.read_text())["provenance"]
    assert prov["dataset_content_hash"].endswith(f"~lost{len(lost)}")
    # the choice belonged to that command only
    result = runner.invoke(data_main, ["info", path])
    assert result.exit_code == 1


def test_skip_damaged_drops_exactly_the_frames_in_the_damaged_chunk(files: dict[str, Path]) -> None:
    index = chunk_indexes(files["good"])[2]
    with open_dataset(files["good"]) as ds:
        every = {n: ds.stamp_ns(n) for n in ds.names}
    with open_dataset(files["flipped"], skip_damaged=True) as ds:
        expected = [
            n for n, s in every.items() if index.message_start_time <= s <= index.message_end_time
        ]
        assert list(ds.lost_frames) == expected
        assert [f.name for f in ds] == [n for n in every if n not in expected]
        assert ds.info.content_hash.endswith(f"~lost{len(expected)}")


def test_verify_puts_damage_first(files: dict[str, Path]) -> None:
    for case in ("flipped", "cut", "summary"):
        report = verify(files[case])
        assert report.problems[0].startswith("damaged:"), (case, report.problems)
        assert not any("not a unified dataset" in p for p in report.problems), case
    assert verify(files["good"]).ok
    # verify names the chunk, and the frames it loses, as the commands do
    with open_dataset(files["flipped"]) as ds, pytest.raises(DamagedFileError) as err:
        for _ in ds:
            pass
    chunk = str(err.value).split(": damaged: ")[1].split("; `rliac-data recover")[0]
    assert "2 frames seq/seq_0..seq/seq_1" in chunk
    assert verify(files["flipped"]).problems[0] == f"damaged: {chunk}"
