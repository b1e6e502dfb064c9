"""The annotation file: masks, boxes, statuses and history round-trip; bad input is refused."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rliac_data.annotations.file import AnnotationFile, DatasetRef, FrameAnnotation
from rliac_data.errors import DatasetError
from rliac_data.frame import Box


def _mask(h: int = 48, w: int = 64) -> np.ndarray:
    mask = np.zeros((h, w), np.uint8)
    mask[10:30, 5:40] = 255
    mask[15:20, 10:20] = 0  # a hole
    mask[0:3, :] = 128  # an ignore band
    mask[25:28, 30:35] = 128  # ignore inside the object
    return mask


def test_round_trip_pixel_for_pixel_with_history(tmp_path: Path) -> None:
    ann = AnnotationFile(DatasetRef("small", 64, 48), selection={"method": "random", "seed": 3})
    frame = FrameAnnotation("seq/seq_1", 1_200_000_000).with_mask(
        _mask(),
        status="done",
        who="ana",
        seconds=12.5,
        boxes=[Box(5, 10, 40, 30, "mug", instance="mug_1")],
        area="lab",
    )
    ann.put(frame)
    ann.put(FrameAnnotation("seq/seq_2", 1_400_000_000))
    path = ann.save(tmp_path / "ANN.json")
    back = AnnotationFile.load(path)
    assert back.counts() == {"todo": 1, "bootstrapped": 0, "done": 1, "reviewed": 0}
    got = back["seq/seq_1"]
    assert np.array_equal(got.mask(), _mask())
    assert got.boxes == (Box(5, 10, 40, 30, "mug", instance="mug_1"),)
    assert got.area == "lab" and got.history[0].who == "ana" and got.history[0].seconds == 12.5
    assert back["seq/seq_2"].mask() is None and back["seq/seq_2"].boxes is None
    assert back.held_out() == ("seq/seq_1", "seq/seq_2")
    assert back.selection == {"method": "random", "seed": 3}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ANN.json"]  # no temporary file


def test_no_object_is_an_empty_box_list_not_none() -> None:
    frame = FrameAnnotation("a/a_0").with_mask(
        np.zeros((4, 4), np.uint8), status="done", who="x", boxes=[]
    )
    assert frame.boxes == () and FrameAnnotation.from_json(frame.to_json()).boxes == ()


def test_bad_masks_and_files_are_clear_errors(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match=r"found \[7\]"):
        FrameAnnotation("a/a_0").with_mask(np.full((4, 4), 7, np.uint8), status="done", who="x")
    ann = AnnotationFile(DatasetRef("small", 64, 48))
    with pytest.raises(DatasetError, match="mask of 4x4, but the dataset small has 64x48"):
        ann.put(
            FrameAnnotation("a/a_0").with_mask(np.zeros((4, 4), np.uint8), status="done", who="x")
        )
    with pytest.raises(DatasetError, match="status"):
        FrameAnnotation("a/a_0", status="finished")
    good = ann.save(tmp_path / "ANN.json")
    truncated = tmp_path / "cut.json"
    truncated.write_text(good.read_text()[:-5])
    with pytest.raises(DatasetError, match="truncated"):
        AnnotationFile.load(truncated)
    foreign = tmp_path / "coco.json"
    foreign.write_text(json.dumps({"images": [], "annotations": []}))
    with pytest.raises(DatasetError, match="not an rliac annotation file"):
        AnnotationFile.load(foreign)
    with pytest.raises(DatasetError, match="cannot read"):
        AnnotationFile.load(tmp_path / "missing.json")
