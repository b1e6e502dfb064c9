"""``rliac-data synth`` end to end (tiny buildings)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from click.testing import CliRunner

from rliac_data.cli import main
from rliac_data.cli import synth as synth_cli
from rliac_data.converters import WRITERS
from rliac_data.synth import BUILDINGS, generate


def test_cli_choices_match_the_library() -> None:
    assert synth_cli._BUILDINGS == BUILDINGS
    fmt = next(p for p in synth_cli.synth.params if p.name == "fmt")
    assert tuple(fmt.type.choices) == WRITERS.names()  # type: ignore[attr-defined]


def test_help_has_an_example() -> None:
    result = CliRunner().invoke(main, ["synth", "--help"])
    assert result.exit_code == 0
    assert "Example:" in result.output and "rliac-data synth demo.mcap" in result.output


def test_synth_mcap_reads_back(tmp_path: Path) -> None:
    from rliac_data.mcap.reader import open_dataset

    out = tmp_path / "room.mcap"
    args = ["synth", str(out), "--building", "room", "--frames", "8", "--size", "64x48", "-q"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    assert "8 frames in 1 sequences of room" in result.output and str(out) in result.output
    ds = open_dataset(out)
    b = generate("room", frames=8, size=(64, 48))
    assert len(ds) == 8
    assert ds.names == tuple(n for s in b.sequences for n in s.frame_names)
    first = ds[0]
    v = next(iter(b.views()))
    assert np.array_equal(first.rgb, v.frame.rgb)
    assert np.array_equal(first.depth_mm, v.frame.depth_mm)
    assert np.array_equal(first.gt_saliency, v.frame.gt_saliency)
    assert tuple(ds.eval_split) == b.eval_split

    again = CliRunner().invoke(main, args)
    assert again.exit_code == 1 and "error:" in again.output
    forced = CliRunner().invoke(main, [*args, "--force"])
    assert forced.exit_code == 0, forced.output


def test_bad_arguments_give_one_line_errors(tmp_path: Path) -> None:
    r = CliRunner().invoke(main, ["synth", str(tmp_path / "x.mcap"), "--size", "big"])
    assert r.exit_code == 2 and "WIDTHxHEIGHT" in r.output
    r = CliRunner().invoke(
        main, ["synth", str(tmp_path / "x.mcap"), "--building", "long-corridor", "--frames", "5"]
    )
    assert r.exit_code == 1
    lines = r.output.strip().splitlines()
    assert len(lines) == 1
    assert re.fullmatch(
        r"error: Expected at least \d+ frames for this building, but got 5", lines[0]
    )
    assert not (tmp_path / "x.mcap").exists()
