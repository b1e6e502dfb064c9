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
