"""Ciptadi / GIT converter: pairing by stem, metric or normalised depth, GT binarised at 128."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from rliac_data.converters import ConvertOptions, write_native
from rliac_data.converters.ciptadi.read import binarise
from rliac_data.converters.run import recognise, run_conversion
from rliac_data.errors import ConversionError
from rliac_data.manifest import array_digest, read_manifest
from rliac_data.mcap.reader import open_dataset
from rliac_data.synth import generate
from rliac_data.verify import verify


@pytest.fixture(scope="module")
def building() -> Any:
    return generate("room", frames=8, seed=4, size=(160, 120))


@pytest.fixture(scope="module")
def metric(building: Any, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_native("ciptadi", building, tmp_path_factory.mktemp("c") / "git", quiet=True).path


@pytest.mark.parametrize("normalised", [False, True])
def test_frames_equal_the_manifest(building: Any, tmp_path: Path, normalised: bool) -> None:
    src = write_native(
        "ciptadi", building, tmp_path / "git", quiet=True, normalised_depth=normalised
    ).path
    found = recognise(src)
    assert found.name == "ciptadi" and "8 RGB frames, 8 GT masks" in found.description
    summary, _ = run_conversion(src, tmp_path / "c.mcap")
    assert summary.frames_written == 8
    assert verify(tmp_path / "c.mcap").problems == []
    assert ("depth is 8-bit normalised: stored as not metric" in summary.notes) is normalised
    manifest = read_manifest(src)
    with open_dataset(tmp_path / "c.mcap") as ds:
        assert ds.info.depth_metric is (not normalised)
        assert ds.info.segmentation_profile == ("" if normalised else "tabletop")
        assert ds.names == tuple(rec["name"] for rec in manifest["frames"])
        for rec in manifest["frames"]:
            frame = ds[rec["name"]]
            assert array_digest(frame.rgb) == rec["rgb_sha256"]
            assert array_digest(frame.depth_mm) == rec["depth_sha256"]
            assert array_digest(frame.gt_saliency) == rec["gt_sha256"]
            assert frame.pose_map_camera is None


def test_its_own_profile_sets_camera_and_depth_scale(metric: Path, tmp_path: Path) -> None:
    from rliac_data.camera import Camera

    run_conversion(metric, tmp_path / "default.mcap")
    profile = tmp_path / "p.toml"
    profile.write_text("[camera]\ncx = 300\n[depth]\nscale_m = 0.0005\n")
    run_conversion(metric, tmp_path / "half.mcap", options=ConvertOptions(profile=profile))
    with open_dataset(tmp_path / "default.mcap") as a, open_dataset(tmp_path / "half.mcap") as b:
        kinect = Camera.kinect(160, 120)  # the default profile: Kinect intrinsics, scaled
        np.testing.assert_allclose(a.camera.k, kinect.k)
        assert b.camera.fx == pytest.approx(kinect.fx)
        assert b.camera.cx == pytest.approx((300 + 0.5) / 4 - 0.5)
        for fa, fb in zip(a, b, strict=True):
            # counts of 0.5 mm: half the millimetres, rounded half to even
            expected = np.rint(fa.depth_mm.astype(np.float64) * 0.5).astype(np.uint16)
            np.testing.assert_array_equal(fb.depth_mm, expected)
    washington = Path(__file__).parents[3] / "converters/washington/profile.toml"
    with pytest.raises(ConversionError, match=r"unknown section \[stamps\]"):
        run_conversion(metric, tmp_path / "w.mcap", options=ConvertOptions(profile=washington))


def test_gt_is_binarised_at_128(metric: Path, tmp_path: Path) -> None:
    src = Path(shutil.copytree(metric, tmp_path / "src"))
    soft = np.zeros((120, 160), np.uint8)
    soft[:, :40], soft[:, 40:80], soft[:, 80:120], soft[:, 120:] = 127, 128, 200, 30
    cv2.imwrite(str(src / "GT" / "0001.png"), soft)
    np.testing.assert_array_equal(binarise(np.array([0, 127, 128, 255])), [0, 0, 255, 255])
    split = ConvertOptions(eval_split=("0001", "0003", "missing"))
    summary, _ = run_conversion(src, tmp_path / "o.mcap", options=split)
    assert "eval split: 1 names match no written frame" in summary.notes
    with open_dataset(tmp_path / "o.mcap") as ds:
        gt = ds["0001"].gt_saliency
        assert ds.eval_split == ("0001", "0003")
    expected = np.zeros_like(soft)
    expected[:, 40:120] = 255
    np.testing.assert_array_equal(gt, expected)


def test_bad_frames_are_skipped_named_and_fail_with_strict(metric: Path, tmp_path: Path) -> None:
    src = Path(shutil.copytree(metric, tmp_path / "src"))
    (src / "depth" / "0002.png").unlink()
    (src / "RGB" / "0003.png").write_bytes(b"garbage")
    rgb = cv2.imread(str(src / "RGB" / "0004.png"))
    cv2.imwrite(str(src / "RGB" / "0004.png"), rgb[:100, :100])
    (src / "GT" / "0005.png").unlink()
    summary, _ = run_conversion(src, tmp_path / "o.mcap", source_format="ciptadi")
    assert summary.frames_written == 5
    assert {(s.name, s.reason) for s in summary.skipped} == {
        ("0002", "missing depth"),
        ("0003", "unreadable image"),
        ("0004", "rgb/depth size mismatch"),
    }
    assert "1 frames have no GT mask" in summary.notes
    assert any("0003.png: cannot decode" in s.detail for s in summary.skipped)
    with open_dataset(tmp_path / "o.mcap") as ds:
        assert ds["0005"].gt_saliency is None
    with pytest.raises(ConversionError, match="frame 0002: missing depth"):
        run_conversion(src, tmp_path / "s.mcap", options=ConvertOptions(strict=True))
    assert not (tmp_path / "s.mcap").exists()


def test_empty_and_wrong_folders_are_errors(tmp_path: Path) -> None:
    for name in ("RGB", "depth", "GT"):
        (tmp_path / "git" / name).mkdir(parents=True)
    with pytest.raises(ConversionError, match="RGB/ and depth/ hold no images"):
        run_conversion(tmp_path / "git", tmp_path / "o.mcap", source_format="ciptadi")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "x.txt").write_text("x")
    with pytest.raises(ConversionError, match="expected RGB/, depth/ and GT/"):
        run_conversion(tmp_path / "other", tmp_path / "o.mcap", source_format="ciptadi")
