"""A generated building is reused only when the generator that made it is the same."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import rliac_data.synth as synth
from rliac_data import open_dataset
from rliac_eval.exploration.experiment import generated_dataset

ARGS = {"frames": 6, "size": (64, 48), "seed": 0, "quiet": True}


def test_same_generator_reuses_the_file(tmp_path: Path) -> None:
    path = generated_dataset("room", tmp_path, **ARGS)
    made = path.stat().st_mtime_ns
    assert generated_dataset("room", tmp_path, **ARGS) == path
    assert path.stat().st_mtime_ns == made
    key = json.loads(path.with_name(path.name + ".key").read_text())
    assert key["generator"] == synth.generator_fingerprint()
    assert key["style"] == synth.DEFAULT_STYLE


def test_another_generator_makes_it_again(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = generated_dataset("room", tmp_path, **ARGS)
    path.write_bytes(b"not the file the generator makes")  # what an old generator left
    monkeypatch.setattr(synth, "generator_fingerprint", lambda: "an edited generator")
    again = generated_dataset("room", tmp_path, **ARGS)
    assert again == path
    with open_dataset(again) as ds:  # a real dataset again, not the stale bytes
        assert ds.info.frame_count == 6
    assert json.loads(path.with_name(path.name + ".key").read_text())["generator"] == (
        "an edited generator"
    )


def test_a_file_without_its_key_is_made_again(tmp_path: Path) -> None:
    path = generated_dataset("room", tmp_path, **ARGS)
    path.with_name(path.name + ".key").unlink()
    path.write_bytes(b"half a file")
    generated_dataset("room", tmp_path, **ARGS)
    with open_dataset(path) as ds:
        assert ds.info.frame_count == 6


def test_the_default_is_the_layouts_own_frame_count(tmp_path: Path) -> None:
    """No --frames: the building's own size (issue 22), named by its count, announced if long."""
    said: list[str] = []
    path = generated_dataset(
        "room", tmp_path, frames=None, size=(16, 12), seed=0, quiet=True, announce=said.append
    )
    assert path.name == "room-f300-s0-16x12.mcap" and said == []  # 300 tiny frames: short
    with open_dataset(path) as ds:
        assert ds.info.frame_count == 300


def test_a_long_generation_is_announced_before_it_starts() -> None:
    from rliac_data.cli.synth import announcement
    from rliac_data.synth import generate

    # the exploration's long corridor at the paper's size: generation and the pixel cache
    frames = generate("long-corridor", size=(160, 120)).frame_count
    text = announcement("mcap", frames, (160, 120), with_pixel_cache=True)
    assert frames == 2780 and text.startswith("2780 frames of 160x120 (mcap): expect about ")
    assert "min of generation, segmentation and features" in text and "--frames" in text
    assert announcement("mcap", 40, (160, 120), with_pixel_cache=True) == ""
    office = announcement("mcap", 4000, (320, 240), hint="--quick is minutes")
    assert office.endswith("min of generation on a quiet 2-core machine (--quick is minutes)")
