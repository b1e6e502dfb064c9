"""Washington RGB-D Scenes v2 converter: poses from .pose, boxes and masks from the labelled cloud."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from rliac_data.converters import ConvertOptions, write_native
from rliac_data.converters.run import recognise, run_conversion
from rliac_data.converters.washington.read import read_pose_file
from rliac_data.converters.washington.write_v2 import pose_line
from rliac_data.errors import ConversionError
from rliac_data.manifest import array_digest, read_manifest
from rliac_data.mcap.reader import open_dataset
from rliac_data.synth import generate
from rliac_data.verify import verify


def iou(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    w = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    h = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = w * h
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union


@pytest.fixture(scope="module")
def building() -> Any:
    return generate("room", frames=24, seed=0, size=(160, 120))


@pytest.fixture(scope="module")
def source(building: Any, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("v2src") / "rgbd-scenes-v2"
    return write_native("washington-v2", building, out, quiet=True, point_spacing_m=0.02).path


@pytest.fixture(scope="module")
def converted(
    building: Any, source: Path, tmp_path_factory: pytest.TempPathFactory, profile_for: Any
) -> tuple[Path, Any]:
    tmp = tmp_path_factory.mktemp("v2out")
    options = ConvertOptions(profile=profile_for(building.camera, tmp / "p.toml"))
    summary, found = run_conversion(source, tmp / "v2.mcap", options=options)
    assert found.name == "washington"
    return tmp / "v2.mcap", summary


def test_auto_detects_v2(source: Path) -> None:
    assert "v2: 1 scenes, 24 frames" in recognise(source).description


def test_images_and_poses_equal_the_manifest(source: Path, converted: tuple[Path, Any]) -> None:
    out, summary = converted
    assert summary.frames_written == 24 and not summary.skipped
    assert verify(out).problems == []
    manifest = read_manifest(source)
    with open_dataset(out) as ds:
        assert ds.info.source_format == "washington-v2" and ds.info.poses == "measured"
        assert ds.names == tuple(rec["name"] for rec in manifest["frames"])
        assert ds.names[0] == "scene_01/scene_01_0"
        for rec in manifest["frames"]:
            frame = ds[rec["name"]]
            assert array_digest(frame.rgb) == rec["rgb_sha256"]
            assert array_digest(frame.depth_mm) == rec["depth_sha256"]
            np.testing.assert_allclose(frame.pose_map_camera, rec["pose_map_camera"], atol=1e-6)


def test_boxes_and_masks_from_the_labelled_cloud(
    building: Any, source: Path, converted: tuple[Path, Any]
) -> None:
    manifest = read_manifest(source)
    no_depth = {str(o.instance) for o in building.objects if o.no_depth}
    truth = {v.frame.name: v.frame for v in building.views()}
    ious, agreement = [], []
    with open_dataset(converted[0]) as ds:
        for rec in manifest["frames"]:
            frame = ds[rec["name"]]
            for box in rec["boxes"]:
                if box["instance"] in no_depth:  # no depth, nothing to project onto
                    continue
                ref = (box["x_min"], box["y_min"], box["x_max"], box["y_max"])
                same = [iou(ref, b.as_xyxy()) for b in frame.gt_boxes if b.label == box["label"]]
                ious.append(max(same, default=0.0))
            gt = truth[rec["source_name"]].gt_saliency
            valid = frame.depth_mm > 0
            assert frame.gt_saliency is not None
            assert np.all(frame.gt_saliency[~valid] == 128)
            agreement.append(np.mean((gt[valid] == 255) == (frame.gt_saliency[valid] == 255)))
    ious_a = np.array(ious)
    assert len(ious_a) > 100
    assert np.median(ious_a) > 0.8
    assert np.mean(ious_a > 0.5) > 0.85
    assert min(agreement) > 0.99


def break_copy(source: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(source, tmp_path / "src"))


def test_malformed_pose_line_names_the_file_and_line(source: Path, tmp_path: Path) -> None:
    src = break_copy(source, tmp_path)
    pose = src / "pc" / "01.pose"
    lines = pose.read_text().splitlines()
    lines[3] = "1 0 0 0 0.5 x 2"
    pose.write_text("\n".join(lines) + "\n")
    with pytest.raises(ConversionError, match=rf"{pose}, line 4: expected 7 numbers"):
        run_conversion(src, tmp_path / "o.mcap")
    pose.write_text("\n".join(lines[:2]) + "\n")
    with pytest.raises(ConversionError, match=r"2 poses, but .* has frame 00023"):
        run_conversion(src, tmp_path / "o.mcap")
    pose.unlink()
    with pytest.raises(ConversionError, match=r"expected the poses in .*01\.pose"):
        run_conversion(src, tmp_path / "o.mcap")
    assert not (tmp_path / "o.mcap").exists()


def test_label_count_must_match_the_cloud(source: Path, tmp_path: Path) -> None:
    src = break_copy(source, tmp_path)
    label = src / "pc" / "01.label"
    lines = label.read_text().splitlines()
    label.write_text("\n".join(lines[:-5]) + "\n")
    with pytest.raises(ConversionError, match=rf"{label}: expected {int(lines[0])} labels"):
        run_conversion(src, tmp_path / "o.mcap")
    lines[7] = "cup"
    label.write_text("\n".join(lines) + "\n")
    with pytest.raises(ConversionError, match=rf"{label}, line 8: expected an integer label"):
        run_conversion(src, tmp_path / "o.mcap")


def test_missing_depth_is_skipped_and_named(source: Path, tmp_path: Path) -> None:
    src = break_copy(source, tmp_path)
    (src / "imgs" / "scene_01" / "00004-depth.png").unlink()
    summary, _ = run_conversion(src, tmp_path / "o.mcap", options=ConvertOptions(every=2))
    assert summary.frames_written == 11 and summary.subsampled == 12
    assert [(s.name, s.reason) for s in summary.skipped] == [
        ("scene_01/scene_01_4", "missing depth")
    ]


@settings(max_examples=30, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.lists(st.floats(-1, 1, allow_nan=False), min_size=4, max_size=4).filter(
                lambda q: np.linalg.norm(q) > 0.1
            ),
            st.lists(st.floats(-50, 50, allow_nan=False), min_size=3, max_size=3),
        ),
        min_size=1,
        max_size=5,
    )
)
def test_pose_file_round_trips(poses: list[tuple[list[float], list[float]]]) -> None:
    matrices = []
    for quat, translation in poses:
        m = np.eye(4)
        m[:3, :3] = Rotation.from_quat(np.array(quat) / np.linalg.norm(quat)).as_matrix()
        m[:3, 3] = translation
        matrices.append(m)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "01.pose"
        path.write_text("".join(pose_line(m) + "\n" for m in matrices))
        np.testing.assert_allclose(read_pose_file(path), np.array(matrices), atol=1e-12)
