"""Washington RGB-D Scenes v1 converter: generated folders in, frames equal to the manifest out."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.io
from hypothesis import given, settings
from hypothesis import strategies as st

from rliac_data.converters import ConvertOptions, write_native
from rliac_data.converters.pose_estimation import translation_drift
from rliac_data.converters.run import recognise, run_conversion
from rliac_data.converters.washington.read import load_profile, read_bboxes
from rliac_data.converters.washington.write_v1 import bboxes_cell
from rliac_data.errors import ConversionError
from rliac_data.frame import Box
from rliac_data.manifest import array_digest, read_manifest
from rliac_data.mcap.reader import open_dataset
from rliac_data.synth import generate
from rliac_data.verify import verify


@pytest.fixture(scope="module")
def building() -> Any:
    return generate("room", frames=40, seed=0, size=(160, 120))


@pytest.fixture(scope="module")
def source(building: Any, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("v1src") / "rgbd-scenes"
    return write_native("washington-v1", building, out, quiet=True).path


def copy_of(source: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(source, tmp_path / "src"))


def test_auto_detects_v1(source: Path) -> None:
    found = recognise(source)
    assert found.name == "washington"
    assert "v1: 8 scenes, 40 frames, 8 .mat files" in found.description


def test_frames_equal_the_manifest(source: Path, tmp_path: Path) -> None:
    out = tmp_path / "v1.mcap"
    summary, _ = run_conversion(source, out, source_format="washington")
    assert summary.frames_written == 40 and not summary.skipped
    assert verify(out).problems == []
    manifest = read_manifest(source)
    with open_dataset(out) as ds:
        assert ds.info.source_format == "washington-v1"
        assert ds.info.poses == "none"
        assert ds.camera.size == (160, 120)
        assert ds.camera.fx == pytest.approx(570.3 / 4)  # profile intrinsics, scaled
        assert set(ds.names) == {rec["name"] for rec in manifest["frames"]}
        assert ds.names[:2] == ("desk_1/desk_1_1", "desk_1/desk_1_2")
        for rec in manifest["frames"]:
            frame = ds[rec["name"]]
            assert array_digest(frame.rgb) == rec["rgb_sha256"]
            assert array_digest(frame.depth_mm) == rec["depth_sha256"]
            assert frame.pose_map_camera is None
            assert frame.gt_boxes == tuple(Box.from_json(b) for b in rec["boxes"])
        assert ds.eval_split == ()


def test_eval_split_option_and_estimated_poses_drift_under_two_percent(
    tmp_path: Path, profile_for: Any
) -> None:
    # A 24-frame room stays one scene: one odometry run along the whole path. The plain
    # look: the 2 % drift bound was measured on it (the lab look's noise, blur and
    # clutter give 3.5 % on these 24 frames spread over a 10 m orbit).
    building = generate("room", frames=24, seed=2, size=(160, 120), style="plain")
    source = write_native("washington-v1", building, tmp_path / "scenes", quiet=True).path
    manifest = read_manifest(source)
    split = tuple(manifest["eval_split"])
    assert split
    options = ConvertOptions(
        profile=profile_for(building.camera, tmp_path / "p.toml"),
        estimate_poses=True,
        eval_split=split,
    )
    out = tmp_path / "est.mcap"
    summary, _ = run_conversion(source, out, source_format="washington", options=options)
    assert any("poses estimated" in n for n in summary.notes)
    with open_dataset(out) as ds:
        assert ds.info.poses == "estimated"
        assert ds.eval_split == split
        estimated = np.array([ds[rec["name"]].pose_map_camera for rec in manifest["frames"]])
        grid = ds.occupancy_grid()
    truth = np.array([rec["pose_map_camera"] for rec in manifest["frames"]])
    median_error, path = translation_drift(estimated, truth)
    assert path > 1.0
    assert median_error < 0.02 * path
    # The first pose stands on the largest horizontal plane: the floor (z = 0) or the table.
    height = estimated[0][2, 3]
    support = building.sequences[0].support_z_m
    assert min(abs(height - truth[0][2, 3]), abs(height - truth[0][2, 3] + support)) < 0.03
    assert grid is not None and (grid.data == 0).sum() > 50 and (grid.data == 100).sum() > 10


def test_missing_depth_and_size_mismatch_and_unreadable_image_are_skipped(
    source: Path, tmp_path: Path
) -> None:
    src = copy_of(source, tmp_path)
    (src / "desk_1" / "desk_1_2_depth.png").unlink()
    (src / "desk_2" / "desk_2_1.png").write_bytes(b"\x89PNG\r\n\x1a\n truncated")
    import cv2

    small = cv2.imread(str(src / "desk_3" / "desk_3_1_depth.png"), cv2.IMREAD_UNCHANGED)[:60]
    cv2.imwrite(str(src / "desk_3" / "desk_3_1_depth.png"), small)
    summary, _ = run_conversion(src, tmp_path / "o.mcap", source_format="washington")
    assert summary.frames_written == 37
    assert summary.skipped_by_reason() == {
        "missing depth": 1,
        "unreadable image": 1,
        "rgb/depth size mismatch": 1,
    }
    names = {s.name for s in summary.skipped}
    assert names == {"desk_1/desk_1_2", "desk_2/desk_2_1", "desk_3/desk_3_1"}
    text = "\n".join(summary.lines())
    assert "desk_2/desk_2_1" in text
    with pytest.raises(ConversionError, match=r"frame desk_1/desk_1_2: missing depth"):
        run_conversion(
            src,
            tmp_path / "s.mcap",
            source_format="washington",
            options=ConvertOptions(strict=True),
        )
    assert not (tmp_path / "s.mcap").exists()
    assert not list(tmp_path.glob(".s.mcap*"))


def test_empty_folder_is_an_error(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConversionError, match="no Washington scene found"):
        run_conversion(tmp_path / "empty", tmp_path / "o.mcap", source_format="washington")
    with pytest.raises(ConversionError, match="empty"):
        run_conversion(tmp_path / "empty", tmp_path / "o.mcap")


def test_malformed_mat_files_name_the_file_and_frame(source: Path, tmp_path: Path) -> None:
    src = copy_of(source, tmp_path)
    mat = src / "desk_1" / "desk_1.mat"
    mat.write_bytes(b"not a mat file at all")
    with pytest.raises(ConversionError, match=rf"{mat}: cannot read it as a Matlab"):
        run_conversion(src, tmp_path / "o.mcap", source_format="washington")
    scipy.io.savemat(mat, {"boxes": np.zeros(3)})
    with pytest.raises(ConversionError, match="expected a variable 'bboxes', but found: boxes"):
        read_bboxes(mat)
    cell = np.empty((1, 2), dtype=object)
    cell[0, 0] = np.zeros((0, 0))
    bad = np.zeros((1, 1), dtype=[("category", "O"), ("top", "O")])
    bad[0, 0] = ("bowl", 1.0)
    cell[0, 1] = bad
    scipy.io.savemat(mat, {"bboxes": cell})
    with pytest.raises(ConversionError, match=r"bboxes\{2\} \(frame 2\).*missing instance, bottom"):
        read_bboxes(mat)


def test_release_nesting_and_mat_beside_the_scene_are_found(source: Path, tmp_path: Path) -> None:
    nested = tmp_path / "rgbd-scenes" / "desk"
    nested.mkdir(parents=True)
    shutil.copytree(source / "desk_1", nested / "desk_1")
    (nested / "desk_1" / "desk_1.mat").rename(nested / "desk_1.mat")
    summary, _ = run_conversion(tmp_path / "rgbd-scenes", tmp_path / "o.mcap")
    manifest = read_manifest(source)
    with open_dataset(tmp_path / "o.mcap") as ds:
        assert len(ds) == summary.frames_written == 5
        rec = next(r for r in manifest["frames"] if r["name"] == "desk_1/desk_1_3")
        assert ds["desk_1/desk_1_3"].gt_boxes == tuple(Box.from_json(b) for b in rec["boxes"])


def test_profile_keys_override_the_default_and_errors_name_the_file(tmp_path: Path) -> None:
    own = tmp_path / "own.toml"
    own.write_text("[camera]\nfx = 600\n[stamps]\nframe_rate_hz = 15\n")
    profile, default = load_profile(own), load_profile()
    assert profile.fx == 600.0 and profile.frame_rate_hz == 15.0
    assert (profile.fy, profile.depth_scale_m) == (default.fy, default.depth_scale_m)
    bad = tmp_path / "bad.toml"
    bad.write_text('[camera]\nwidth = "wide"\n')
    with pytest.raises(ConversionError, match=rf"Profile {bad}: expected \[camera\] width"):
        load_profile(bad)
    bad.write_text("[camera]\nfocal = 570\n")
    with pytest.raises(ConversionError, match=r"unknown key 'focal' in \[camera\]"):
        load_profile(bad)
    bad.write_text("[camera\n")
    with pytest.raises(ConversionError, match="Cannot read the profile"):
        load_profile(bad)


@st.composite
def frame_boxes(draw: st.DrawFn) -> list[tuple[Box, ...]]:
    frames = []
    for _ in range(draw(st.integers(1, 4))):
        boxes = []
        for _ in range(draw(st.integers(0, 3))):
            x0, y0 = draw(st.integers(0, 600)), draw(st.integers(0, 440))
            w, h = draw(st.integers(1, 40)), draw(st.integers(1, 40))
            label = draw(st.sampled_from(["bowl", "cap", "soda_can", "coffee_mug"]))
            instance = str(draw(st.integers(1, 9)))
            boxes.append(Box(x0, y0, x0 + w, y0 + h, label=label, instance=instance))
        frames.append(tuple(boxes))
    return frames


@settings(max_examples=25, deadline=None)
@given(frame_boxes())
def test_bboxes_round_trip_through_a_mat_file(boxes: list[tuple[Box, ...]]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        mat = Path(tmp) / "scene.mat"
        scipy.io.savemat(mat, {"bboxes": bboxes_cell(boxes)})
        assert read_bboxes(mat) == boxes
