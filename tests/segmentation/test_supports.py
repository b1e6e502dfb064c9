"""``support_planes = "all"``: objects above every support plane (floor and table tops)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from segmentation.seg_scenes import FIRST_BOX, FLOOR, Scene

from rliac_data.camera import Camera
from rliac_data.cli import main
from rliac_data.errors import SegmentationError
from rliac_data.mcap.reader import open_dataset
from rliac_data.schema import GT_NOT_SALIENT, GT_SALIENT, SALIENT
from rliac_data.segmentation import SegmentationParams, Segmenter, segment, up_from_pose
from rliac_data.segmentation.dataset import METADATA_NAME
from rliac_data.synth.building import generate

CAMERA = Camera.kinect(320, 240)
TABLE, ON_TABLE, ON_FLOOR = FIRST_BOX, FIRST_BOX + 1, FIRST_BOX + 2
#: A 1.2 x 0.8 m table (top 0.75 m), a box on it and a bag-sized box on the
#: floor beside it, lower than the table top; camera 1.3 m up, 30 degrees down.
ROOM = Scene(
    height_m=1.3,
    tilt_deg=30.0,
    boxes=(
        (-0.8, 1.2, 0.0, 0.3, 2.0, 0.75),
        (-0.4, 1.5, 0.75, -0.25, 1.65, 0.95),
        (0.5, 1.45, 0.0, 0.75, 1.65, 0.35),
    ),
)


def params(support_planes: str) -> SegmentationParams:
    return dataclasses.replace(
        SegmentationParams.profile("tabletop"),
        support_planes=support_planes,
        up_camera=tuple(ROOM.floor_plane_camera()[:3]),
    )


def test_the_paper_default_is_the_one_major_plane() -> None:
    for name in ("floor", "tabletop"):
        assert SegmentationParams.profile(name).support_planes == "major"
    depth, labels = ROOM.render(CAMERA)
    result = segment(depth, CAMERA, params("major"))
    salient = result.mask == SALIENT
    assert result.support_planes_camera == (result.plane_camera,)
    assert result.plane_camera is not None
    assert result.plane_camera[3] == pytest.approx(1.3 - 0.75, abs=0.02)  # the table top
    assert salient[labels == ON_TABLE].mean() > 0.5
    assert not salient[labels == ON_FLOOR].any()  # below the table top: never clustered


def test_all_supports_find_the_floor_object_too() -> None:
    depth, labels = ROOM.render(CAMERA)
    result = segment(depth, CAMERA, params("all"))
    salient = result.mask == SALIENT
    # the table top first (nearest the camera), then the floor
    offsets = [plane[3] for plane in result.support_planes_camera]
    assert offsets == pytest.approx([1.3 - 0.75, 1.3], abs=0.02)
    assert result.plane_camera is not None and result.plane_camera[3] == pytest.approx(
        0.55, abs=0.02
    )
    assert salient[labels == ON_TABLE].mean() > 0.5
    assert salient[labels == ON_FLOOR].mean() > 0.5
    # nothing else: neither the table (top, sides) nor the floor
    assert not salient[(labels == TABLE) | (labels == FLOOR)].any()


def test_an_object_top_is_never_a_support() -> None:
    # a 0.45 x 0.35 m box top (a chair seat, a crate) is larger than the
    # plane needs in pixels but smaller than the tabletop profile's largest
    # object (0.8 m across): it stays an object, not a support
    scene = dataclasses.replace(ROOM, boxes=((-0.2, 1.5, 0.0, 0.25, 1.85, 0.15),))
    depth, labels = scene.render(CAMERA)
    result = segment(depth, CAMERA, params("all"))
    assert len(result.support_planes_camera) == 1
    assert (result.mask == SALIENT)[labels == FIRST_BOX].mean() > 0.5


def test_unknown_support_planes_is_a_clear_error() -> None:
    with pytest.raises(SegmentationError, match="support_planes"):
        dataclasses.replace(SegmentationParams(), support_planes="every")
    with pytest.raises(SegmentationError, match="support_planes"):
        SegmentationParams.from_mapping({"support_planes": 2})


def test_a_generated_room_gains_recall_without_losing_precision() -> None:
    # the lab look's bags and stools on the floor around the table
    b = generate("room", frames=24, seed=0, size=(160, 120))
    counts: dict[str, tuple[int, int]] = {}
    for mode in ("major", "all"):
        tp = fp = 0
        for seq in b.sequences:
            seg = Segmenter(b.camera, params(mode))
            for index in range(0, len(seq), 2):
                frame = seq.view(index).frame
                assert frame.pose_map_camera is not None and frame.gt_saliency is not None
                result = seg(frame.depth_mm, up_camera=up_from_pose(frame.pose_map_camera))
                salient = result.mask == SALIENT
                tp += int(np.count_nonzero(salient & (frame.gt_saliency == GT_SALIENT)))
                fp += int(np.count_nonzero(salient & (frame.gt_saliency == GT_NOT_SALIENT)))
        counts[mode] = (tp, fp)
    (tp0, fp0), (tp1, fp1) = counts["major"], counts["all"]
    assert tp1 > 1.4 * tp0, counts  # the objects on the floor are found
    # measured 0.9997 and 0.998
    assert tp1 / (tp1 + fp1) >= min(0.99, tp0 / (tp0 + fp0)), counts


def test_segment_cli_takes_support_planes(tmp_path: Path) -> None:
    src = tmp_path / "room.mcap"
    runner = CliRunner()
    res = runner.invoke(
        main, ["synth", str(src), "--building", "room", "--frames", "12", "--size", "160x120", "-q"]
    )
    assert res.exit_code == 0, res.output
    found = {}
    for mode in ("major", "all"):
        out = tmp_path / f"room.{mode}.mcap"
        args = ["segment", str(src), "-o", str(out), "-q"]
        res = runner.invoke(main, args + ([] if mode == "major" else ["--support-planes", mode]))
        assert res.exit_code == 0, res.output
        salient = 0
        with open_dataset([src, out]) as ds:
            record = ds.metadata(METADATA_NAME)
            assert record is not None
            assert json.loads(record["params"])["support_planes"] == mode
            for frame in ds.iter_frames(("segmentation",)):
                assert frame.segmentation is not None
                salient += int(np.count_nonzero(frame.segmentation == SALIENT))
        found[mode] = salient
    assert found["all"] > found["major"], found
    res = runner.invoke(
        main, ["segment", str(src), "-o", str(tmp_path / "x.mcap"), "--support-planes", "every"]
    )
    assert res.exit_code == 2 and "every" in res.output
