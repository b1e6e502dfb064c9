"""Frame selection: seeded, stratified, spread in time, faithful to an existing eval split."""

from __future__ import annotations

import itertools
from collections import Counter
from dataclasses import replace
from pathlib import Path

import pytest
from conftest import make_frames

from rliac_data import Camera, DatasetWriter, open_dataset
from rliac_data.annotations.select import select_frames
from rliac_data.errors import DatasetError
from rliac_data.segmentation import sequence_of


def _two_areas(path: Path, *, split: bool = False) -> Path:
    """40 frames at 5 Hz: 30 in the corridor, 10 in the lab, two sequences."""
    with DatasetWriter(path, dataset_name="two", camera=Camera.kinect(64, 48), force=True) as w:
        for i, f in enumerate(make_frames(40)):
            seq = "a" if i < 20 else "b"
            w.write_frame(
                replace(f, name=f"{seq}/{seq}_{i}", area="lab" if i % 4 == 0 else "corridor")
            )
        if split:
            w.set_eval_split(["a/a_3", "b/b_30"])
    return path


def test_strata_get_their_share_and_the_seed_decides(tmp_path: Path) -> None:
    with open_dataset(_two_areas(tmp_path / "d.mcap")) as ds:
        first = select_frames(ds, 8, seed=3)
        areas = Counter(ds.read(n, fields=("area",)).area for n in first.names)
        assert areas == {"corridor": 6, "lab": 2}  # 30:10 of 40
        assert first.record["stratify"] == "area" and first.record["strata"] == dict(areas)
        assert select_frames(ds, 8, seed=3).names == first.names
        assert select_frames(ds, 8, seed=4).names != first.names
        stamps = [ds.stamp_ns(n) for n in first.names]
        assert stamps == sorted(stamps)
        by_seq = select_frames(ds, 10, seed=0, stratify="sequence")
        assert Counter(sequence_of(n) for n in by_seq.names) == {"a": 5, "b": 5}


def test_min_gap_spreads_frames_and_says_when_short(tmp_path: Path) -> None:
    with open_dataset(_two_areas(tmp_path / "d.mcap")) as ds:
        sel = select_frames(ds, 40, seed=0, min_gap_s=1.0, stratify="none")
        for seq in ("a", "b"):
            stamps = sorted(ds.stamp_ns(n) for n in sel.names if sequence_of(n) == seq)
            gaps = [b - a for a, b in itertools.pairwise(stamps)]
            assert min(gaps) >= 1_000_000_000
        # 20 frames of 0.2 s per sequence: 4 s fits at most 4 frames 1 s apart
        assert len(sel.names) <= 8 and sel.record["short"]
        assert "no more frames fit --min-gap-s" in sel.line()


def test_an_existing_eval_split_is_kept(tmp_path: Path) -> None:
    with open_dataset(_two_areas(tmp_path / "d.mcap", split=True)) as ds:
        sel = select_frames(ds, 6, seed=1)
        assert {"a/a_3", "b/b_30"} <= set(sel.names) and len(sel.names) == 6
        assert sel.record["eval_split_kept"] == 2
        only = select_frames(ds, 1, seed=1)
        assert set(only.names) == {"a/a_3", "b/b_30"} and only.record["method"] == "eval-split"


def test_bad_requests_are_clear(tmp_path: Path) -> None:
    path = tmp_path / "noarea.mcap"
    with DatasetWriter(path, dataset_name="x", camera=Camera.kinect(64, 48)) as w:
        for f in make_frames(4):
            w.write_frame(replace(f, area=None))
    with open_dataset(path) as ds:
        assert select_frames(ds, 2).record["stratify"] == "sequence"  # auto falls back
        with pytest.raises(DatasetError, match="no frame has an area"):
            select_frames(ds, 2, stratify="area")
        with pytest.raises(DatasetError, match="at least 1"):
            select_frames(ds, 0)
        with pytest.raises(DatasetError, match="min-gap-s"):
            select_frames(ds, 2, min_gap_s=-1)
