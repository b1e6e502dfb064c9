"""Bootstrap masks against the generator's truth, GrabCut on crops, superpixels."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from rliac_data import open_dataset
from rliac_data.annotations.bootstrap import (
    Bootstrapper,
    bootstrap_file,
    bootstrap_mask,
    boxes_from_mask,
    grabcut_box,
    superpixel_counts,
    superpixel_scales,
)
from rliac_data.annotations.file import AnnotationFile
from rliac_data.errors import DatasetError
from rliac_data.frame import Box


def _iou(mask: np.ndarray, truth: np.ndarray) -> float:
    scored = truth != 128
    a, b = (mask == 255) & scored, (truth == 255) & scored
    return float((a & b).sum() / max(1, (a | b).sum()))


def test_modes_against_the_truth_of_the_room(room: Path) -> None:
    with open_dataset(room) as ds:
        frames = list(ds.iter_frames(fields=(*Bootstrapper.FIELDS, "gt_saliency")))[::6]
        scores = {}
        for mode in ("seg", "grabcut", "seg+grabcut"):
            boot = Bootstrapper(ds, mode)
            scores[mode] = np.mean([_iou(boot(f).mask, f.gt_saliency) for f in frames])
            alone = [replace(f, gt_boxes=None) for f in frames]
            scores[f"{mode} alone"] = np.mean([_iou(boot(f).mask, f.gt_saliency) for f in alone])
    # GrabCut in the true boxes comes close to the truth (it loses the grey
    # cereal box against the grey table in the later views); the segmentation
    # alone finds about half of it; seeded by it, GrabCut in the boxes keeps the box
    assert scores["grabcut"] > 0.7 and scores["seg+grabcut"] > 0.85
    assert 0.3 < scores["seg"] < scores["grabcut"] - 0.1
    assert scores["grabcut alone"] == 0.0  # no box, no GrabCut: an empty mask
    assert scores["seg+grabcut alone"] >= scores["seg alone"] - 0.02


def test_grabcut_stays_in_its_box_and_works_on_a_crop() -> None:
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 60, (120, 160, 3), dtype=np.uint8)
    rgb[40:80, 50:100] = (220, 40, 40)  # a red object on a dark background
    fg = grabcut_box(rgb, Box(40, 30, 110, 90))
    truth = np.zeros((120, 160), bool)
    truth[40:80, 50:100] = True
    assert (fg & truth).sum() / (fg | truth).sum() > 0.95
    assert not fg[:30].any() and not fg[:, 110:].any()
    # a segmentation that calls the object's core salient gives the same object
    seg = np.zeros((120, 160), np.uint8)
    seg[50:70, 60:90] = 255
    seeded = grabcut_box(rgb, Box(40, 30, 110, 90), segmentation=seg)
    assert (seeded & truth).sum() / (seeded | truth).sum() > 0.95
    assert not grabcut_box(rgb, Box(5, 5, 6, 6)).any()  # a box too small for GrabCut
    whole = grabcut_box(rgb, Box(0, 0, 160, 120))  # no background to learn: nothing found
    assert whole.dtype == bool and whole.shape == (120, 160)


def test_boxes_follow_connected_components() -> None:
    mask = np.zeros((48, 64), np.uint8)
    mask[5:15, 10:20] = 255
    mask[30:40, 40:60] = 255
    mask[0, 0] = 255  # a speck: no box
    assert boxes_from_mask(mask) == (Box(10, 5, 20, 15, "object"), Box(40, 30, 60, 40, "object"))


def test_superpixels_two_scales_cover_the_image() -> None:
    rgb = np.random.default_rng(1).integers(0, 255, (240, 320, 3), dtype=np.uint8)
    coarse, fine = superpixel_scales(rgb)
    assert coarse.shape == fine.shape == (240, 320) and coarse.dtype == np.uint16
    assert superpixel_counts(640, 480) == (300, 1200) and superpixel_counts(320, 240) == (75, 300)
    assert len(np.unique(coarse)) < len(np.unique(fine)) <= 300
    assert np.array_equal(superpixel_scales(rgb)[1], fine)  # deterministic


def test_bad_modes_and_inputs() -> None:
    rgb = np.zeros((8, 8, 3), np.uint8)
    with pytest.raises(DatasetError, match="--bootstrap in"):
        bootstrap_mask(rgb, "magic")
    with pytest.raises(DatasetError, match="needs the depth segmentation"):
        bootstrap_mask(rgb, "seg")
    with pytest.raises(DatasetError, match="8x8 segmentation"):
        bootstrap_mask(rgb, "seg", segmentation=np.zeros((4, 4), np.uint8))
    assert not bootstrap_mask(rgb, "none").any()


def test_bootstrap_file_saves_each_frame_and_resumes(bare_room: Path, tmp_path: Path) -> None:
    with open_dataset(bare_room) as ds:
        ann = AnnotationFile.new(ds, ds.names[:3])
        ann.save(tmp_path / "ANN.json")
        assert bootstrap_file(ann, ds, "seg+grabcut") == 3
        back = AnnotationFile.load(tmp_path / "ANN.json")
        assert back.counts()["bootstrapped"] == 3
        frame = back[ds.names[0]]
        assert frame.history[-1].action == "bootstrap seg+grabcut" and frame.boxes is not None
        assert bootstrap_file(back, ds, "seg+grabcut") == 0  # nothing left to do
        assert bootstrap_file(AnnotationFile.new(ds, ds.names[:2]), ds, "none", save=False) == 0


def test_a_stored_segmentation_layer_is_used_and_recorded(bare_room: Path, tmp_path: Path) -> None:
    from rliac_data.segmentation.dataset import segment_dataset

    layer = tmp_path / "bare.seg.mcap"
    segment_dataset(bare_room, layer, quiet=True)
    with open_dataset([bare_room, layer]) as ds:
        ann = AnnotationFile.new(ds, ds.names[10:12])
        assert ann.dataset.segmentation_hash == ds.file_records[1].content_hash != ""
        bootstrap_file(ann, ds, "seg", save=False)
        for name in ann.frames:
            stored = ds.read(name, fields=("segmentation",)).segmentation
            assert np.array_equal(ann[name].mask() == 255, stored == 255)
    with open_dataset(bare_room) as alone:
        assert AnnotationFile.new(alone, alone.names[:1]).dataset.segmentation_hash == ""
