"""Damage made on purpose: truncation at random offsets, bits flipped in random chunks.

Files come from our DatasetWriter and from the mcap library's own Writer,
with zstd, lz4 and no compression. Every command gives one line or works;
``recover`` keeps exactly the frames whose records are intact, checked
frame by frame against the original (read by the mcap library), and its
output passes ``verify`` and opens in rosbags, in the mcap library and in
Foxglove's TypeScript readers.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import warnings
from pathlib import Path

import pytest
from click.testing import CliRunner
from core.damage_files import (
    COMPRESSIONS,
    FRAMES,
    chunk_indexes,
    flip,
    frames_of,
    library_damaged,
    rewrite_with_library,
    write_ours,
)
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from rliac_data.cli import main
from rliac_data.errors import DamagedFileError, DatasetError
from rliac_data.mcap.reader import open_dataset
from rliac_data.mcap.recover import recover
from rliac_data.verify import verify

WRITERS = ("ours", "mcap")
INTEROP = Path(__file__).parents[1] / "interop"
SETTINGS = settings(
    max_examples=25,
    deadline=None,
    phases=[Phase.explicit, Phase.reuse, Phase.generate],  # no shrinking: CI keeps its time
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


@pytest.fixture(scope="module")
def originals(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str], Path]:
    root = tmp_path_factory.mktemp("originals")
    out = {}
    for compression in COMPRESSIONS:
        ours = write_ours(root / f"ours-{compression}.mcap", compression)
        out["ours", compression] = ours
        out["mcap", compression] = rewrite_with_library(
            ours, root / f"mcap-{compression}.mcap", compression
        )
    return out


def _commands_give_one_line(path: Path, tmp: Path) -> None:
    """info, verify and export either work or print one error line and exit 1."""
    runner = CliRunner()
    for args in (
        ["info", str(path)],
        ["verify", str(path)],
        ["export", str(path), str(tmp / "png"), "--force"],
    ):
        result = runner.invoke(main, args)
        assert result.exit_code in (0, 1), (args, result.output, result.exception)
        assert not isinstance(result.exception, Exception) or isinstance(
            result.exception, SystemExit
        ), (args, result.exception)
        assert "Traceback" not in result.output
        if result.exit_code == 1 and args[0] != "verify":
            errors = [line for line in result.output.splitlines() if line.startswith("error:")]
            assert len(errors) == 1, result.output
            assert "rliac-data recover" in errors[0]


def _reader_raises_only_damage(path: Path) -> None:
    try:
        with open_dataset(path) as ds:
            for _ in ds:
                pass
    except DamagedFileError:
        return


def _check_recovered(
    original: Path, recovered: Path, *, exactly: set[int] | None, at_least: set[int]
) -> None:
    """The recovered frames: each equal to the original's, and the expected set of stamps."""
    before = frames_of(original)
    after = frames_of(recovered)
    for stamp, frame in after.items():
        assert frame == before[stamp], f"frame at {stamp} differs from the original"
    if exactly is not None:
        assert set(after) == exactly
    assert at_least <= set(after)
    report = verify(recovered)
    assert report.ok, report.problems
    assert report.frames == len(after)
    with AnyReader([recovered]) as reader:
        assert sum(1 for _ in reader.messages()) == report.messages
    with open(recovered, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert sum(1 for _ in reader.iter_messages()) == report.messages
    assert int(meta["rliac"]["frame_count"]) == len(after)
    assert "recovered" in meta["rliac"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with open_dataset(recovered) as ds:
            assert [ds.stamp_ns(n) for n in ds.names] == sorted(after)


@SETTINGS
@given(
    writer=st.sampled_from(WRITERS),
    compression=st.sampled_from(COMPRESSIONS),
    position=st.floats(0.0, 1.0),
    at=st.floats(0.0, 1.0),
    bits=st.integers(1, 255),
)
def test_flipped_bits_lose_exactly_the_frames_of_the_damaged_chunk(
    originals: dict[tuple[str, str], Path],
    tmp_path: Path,
    writer: str,
    compression: str,
    position: float,
    at: float,
    bits: int,
) -> None:
    original = originals[writer, compression]
    data = original.read_bytes()
    indexes = chunk_indexes(original)
    target = indexes[min(int(position * len(indexes)), len(indexes) - 1)]
    damaged = tmp_path / "flipped.mcap"
    damaged.write_bytes(flip(data, target, at, bits))
    _reader_raises_only_damage(damaged)
    _commands_give_one_line(damaged, tmp_path)

    bad = library_damaged(damaged.read_bytes(), indexes)
    lost = [(c.message_start_time, c.message_end_time) for c in bad]
    expected = {s for s in frames_of(original) if not any(a <= s <= b for a, b in lost)}
    out = tmp_path / "recovered.mcap"
    report = recover(damaged, out, force=True)
    assert report.frames_kept == len(expected)
    assert report.frames_lost == FRAMES - len(expected)
    _check_recovered(original, out, exactly=expected, at_least=expected)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with open_dataset(damaged, skip_damaged=True) as ds:  # the same frames, skipped
            assert {ds.stamp_ns(n) for n in ds.names} == expected


@SETTINGS
@given(
    writer=st.sampled_from(WRITERS),
    compression=st.sampled_from(COMPRESSIONS),
    cut=st.floats(0.0, 1.0),
)
def test_a_cut_file_keeps_its_whole_records(
    originals: dict[tuple[str, str], Path],
    tmp_path: Path,
    writer: str,
    compression: str,
    cut: float,
) -> None:
    original = originals[writer, compression]
    data = original.read_bytes()
    length = max(9, int(cut * (len(data) - 1)))
    damaged = tmp_path / "cut.mcap"
    damaged.write_bytes(data[:length])
    with pytest.raises(DamagedFileError, match=r"cut short|damaged"):
        open_dataset(damaged)
    _commands_give_one_line(damaged, tmp_path)

    # Reference: the frames of the chunks wholly before the cut, but the last stamp
    # read (its frame may go on in the next chunk) and any stamp a cut chunk shares.
    indexes = chunk_indexes(original)
    whole = [c for c in indexes if c.chunk_start_offset + c.chunk_length <= length]
    rest = [c for c in indexes if c not in whole]
    stamps = set(frames_of(original))
    inside = {
        s for s in stamps if any(c.message_start_time <= s <= c.message_end_time for c in whole)
    }
    last = max(inside, default=None)
    shared = {
        s for s in inside if any(c.message_start_time <= s <= c.message_end_time for c in rest)
    }
    at_least = inside - shared - {last}
    out = tmp_path / "recovered.mcap"
    out.unlink(missing_ok=True)
    try:
        report = recover(damaged, out)
    except DatasetError as err:  # allowed only when no frame is whole
        assert "nothing to recover" in str(err)
        assert not at_least
        assert not out.exists()
        return
    assert report.damage and report.damage[-1].what == "truncated"
    _check_recovered(original, out, exactly=None, at_least=at_least)
    meta = json.loads(json.loads(_rliac(out))["recovered"])
    assert meta["frames_kept"] == report.frames_kept


def _rliac(path: Path) -> str:
    with open(path, "rb") as f:
        for m in make_reader(f).iter_metadata():
            if m.name == "rliac":
                return json.dumps(m.metadata)
    raise AssertionError("no rliac record")


def test_recover_cli_prints_kept_and_lost_per_topic(
    originals: dict[tuple[str, str], Path], tmp_path: Path
) -> None:
    original = originals["ours", "zstd"]
    target = chunk_indexes(original)[1]
    damaged = tmp_path / "hit.mcap"
    damaged.write_bytes(flip(original.read_bytes(), target, 0.3, 0x40))
    out = tmp_path / "fixed.mcap"
    result = CliRunner().invoke(main, ["recover", str(damaged), str(out)])
    assert result.exit_code == 0, result.output
    lost = FRAMES - len(frames_of(out))
    assert lost > 0
    assert f"{FRAMES - lost} frames kept, {lost} lost" in result.output
    assert any(
        line.split()[:3] == ["/frame", str(FRAMES - lost), str(lost)]
        for line in result.output.splitlines()
    )
    result = CliRunner().invoke(main, ["verify", str(out)])
    assert result.exit_code == 0, result.output
    # Foxglove's own readers (@mcap/core's indexed reader, as the app opens a file)
    node = shutil.which("node")
    assert node is not None, "node is needed: make test installs the interop packages"
    assert (INTEROP / "node_modules" / "@mcap" / "core").is_dir(), "run scripts/setup.sh"
    decoded = subprocess.run(
        [node, str(INTEROP / "decode_mcap.mjs"), str(out)],
        check=True,
        capture_output=True,
        text=True,
        timeout=120,
    )
    foxglove = json.loads(decoded.stdout)
    assert foxglove["problems"] == []
    assert foxglove["counts"]["/frame"] == FRAMES - lost
    assert sum(foxglove["counts"].values()) == verify(out).messages
    assert "rliac" in foxglove["metadata"]
    # a new content hash: nothing computed on the damaged file is taken for the recovered one
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with open_dataset(original) as a, open_dataset(out) as b:
            assert a.info.content_hash != b.info.content_hash
    again = CliRunner().invoke(main, ["recover", str(damaged), str(out)])
    assert again.exit_code == 1 and "exists" in again.output
