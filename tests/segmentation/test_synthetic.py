"""The segmentation on generated buildings: against their ground truth, and end to end."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from rliac_data.cli import main
from rliac_data.mcap.reader import open_dataset
from rliac_data.schema import GT_NOT_SALIENT, GT_SALIENT, SALIENT
from rliac_data.segmentation import SegmentationParams, Segmenter, up_from_pose
from rliac_data.synth.building import generate

SIZE = (160, 120)


@pytest.mark.parametrize(("building", "profile"), [("room", "tabletop"), ("office", "floor")])
def test_generated_frames_against_ground_truth(building: str, profile: str) -> None:
    b = generate(building, frames=20, seed=0, size=SIZE)
    seq = b.sequences[0]
    seg = Segmenter(b.camera, SegmentationParams.profile(profile))
    tp = fp = 0
    errors = []
    for index in np.linspace(0, len(seq) - 1, 6).round().astype(int):
        view = seq.view(int(index))
        frame = view.frame
        assert frame.pose_map_camera is not None and frame.gt_saliency is not None
        result = seg(frame.depth_mm, up_camera=up_from_pose(frame.pose_map_camera))
        salient = result.mask == SALIENT
        tp += int(np.count_nonzero(salient & (frame.gt_saliency == GT_SALIENT)))
        fp += int(np.count_nonzero(salient & (frame.gt_saliency == GT_NOT_SALIENT)))
        if result.plane_camera is not None:
            a, b_, c, d = result.plane_camera
            ta, tb, tc, td = b.floor_plane_camera(view)
            errors.append(abs(d - td) + abs(1.0 - (a * ta + b_ * tb + c * tc)))
    assert errors and max(errors) < 0.02
    assert tp > 0
    assert tp / (tp + fp) > 0.9


def test_segment_a_synthesised_room_end_to_end(tmp_path: Path) -> None:
    src, out = tmp_path / "room.mcap", tmp_path / "room.seg.mcap"
    runner = CliRunner()
    res = runner.invoke(
        main, ["synth", str(src), "--building", "room", "--frames", "20", "--size", "160x120", "-q"]
    )
    assert res.exit_code == 0, res.output
    res = runner.invoke(main, ["segment", str(src), "-o", str(out), "--json", "-q"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.output)
    assert summary["profile"] == "tabletop"  # the dataset's hint
    assert summary["frames"] == 20
    tp = fp = 0
    with open_dataset([src, out]) as ds:
        assert schema_topics_present(ds.topic_types())
        for frame in ds.iter_frames(("gt_saliency", "segmentation", "seg_boxes")):
            assert frame.segmentation is not None and frame.gt_saliency is not None
            salient = frame.segmentation == SALIENT
            tp += int(np.count_nonzero(salient & (frame.gt_saliency == GT_SALIENT)))
            fp += int(np.count_nonzero(salient & (frame.gt_saliency == GT_NOT_SALIENT)))
            assert all(b.label for b in frame.seg_boxes)
    assert tp / max(tp + fp, 1) > 0.9


def schema_topics_present(types: dict[str, str]) -> bool:
    return {
        "/segmentation/mask": "sensor_msgs/msg/Image",
        "/segmentation/boxes": "vision_msgs/msg/Detection2DArray",
    }.items() <= types.items() and any(
        t.startswith("/segmentation/") and "Annotations" in ty for t, ty in types.items()
    )


def test_the_short_corridor_holds_nothing_to_learn() -> None:
    # issue 22: at least 99 % of corridor frames without a salient cell (the
    # issue's command: 160x120, seed 29); measured 1 of 105 frames
    b = generate("short-corridor", seed=29, size=SIZE)
    params = SegmentationParams.profile(b.profile)
    frames = salient = 0
    for seq in b.sequences:
        if "corridor" not in seq.areas:
            continue
        seg = Segmenter(b.camera, params)
        for index in range(len(seq)):
            frame = seq.view(index).frame
            assert frame.pose_map_camera is not None
            mask = seg(frame.depth_mm, up_camera=up_from_pose(frame.pose_map_camera)).mask
            if seq.areas[index] == "corridor":
                frames += 1
                salient += int((mask == SALIENT).any())
    assert frames >= 100
    assert salient <= 0.01 * frames, (salient, frames)
