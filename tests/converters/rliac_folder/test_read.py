"""The reference folder format: the converter and the export round trip."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rliac_data.converters import ConvertOptions, export, write_native
from rliac_data.converters.rliac_folder import load_profile
from rliac_data.converters.rliac_folder.write import segmentation_from_gt
from rliac_data.converters.run import recognise, run_conversion
from rliac_data.errors import ConversionError, DatasetError
from rliac_data.manifest import array_digest, read_manifest
from rliac_data.mcap.reader import open_dataset
from rliac_data.schema import REGIONS_METADATA_NAME
from rliac_data.synth import generate
from rliac_data.verify import verify

# -- the converter and the export round trip --------------------------------------------


@pytest.fixture(scope="module")
def building() -> Any:
    return generate("short-corridor", frames=40, seed=1, size=(160, 120))


@pytest.fixture(scope="module")
def source(building: Any, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("ref") / "dataset"
    return write_native("rliac-folder", building, out, quiet=True).path


def test_frames_segmentation_and_regions_equal_the_manifest(
    building: Any, source: Path, tmp_path: Path
) -> None:
    found = recognise(source)
    assert found.name == "rliac-folder" and "40 frames, 40 _GT masks" in found.description
    summary, _ = run_conversion(source, tmp_path / "r.mcap")
    assert summary.frames_written == 40 and not summary.skipped
    assert verify(tmp_path / "r.mcap").problems == []
    manifest = read_manifest(source)
    with open_dataset(tmp_path / "r.mcap") as ds:
        assert ds.info.source_format == "rliac-folder" and ds.info.poses == "none"
        assert ds.names == tuple(rec["name"] for rec in manifest["frames"])
        assert ds.eval_split == tuple(building.eval_split)
        for rec in manifest["frames"]:
            frame = ds[rec["name"]]
            assert frame.stamp_ns == rec["stamp_ns"]
            assert array_digest(frame.rgb) == rec["rgb_sha256"]
            assert array_digest(frame.depth_mm) == rec["depth_sha256"]
            assert array_digest(frame.segmentation) == rec["segmentation_sha256"]
        record = ds.metadata(REGIONS_METADATA_NAME)
    assert record is not None
    assert record["region_map"] == (source / "region_map.dat").read_text()
    layout = json.loads(record["json"])
    assert layout["frame_region"] == {rec["name"]: rec["region"] for rec in manifest["frames"]}
    truth = json.loads(building.regions.to_json())
    index = {int(k): v for k, v in manifest["region_index"].items()}
    expected = sorted((index[a], index[b], d) for a, b, d in truth["edges"])
    assert sorted(map(tuple, layout["edges"])) == expected


def test_export_then_convert_round_trips(source: Path, tmp_path: Path) -> None:
    run_conversion(source, tmp_path / "a.mcap")
    export(tmp_path / "a.mcap", tmp_path / "exported", format="rliac-folder", quiet=True)
    for name in ("input_region_map.dat", "region_map.dat", "rliac_frames.txt"):
        assert (tmp_path / "exported" / name).read_text() == (source / name).read_text()
    run_conversion(tmp_path / "exported", tmp_path / "b.mcap")
    with open_dataset(tmp_path / "a.mcap") as a, open_dataset(tmp_path / "b.mcap") as b:
        assert a.names == b.names and a.eval_split == b.eval_split
        assert a.metadata(REGIONS_METADATA_NAME) == b.metadata(REGIONS_METADATA_NAME)
        for fa, fb in zip(a, b, strict=True):
            assert fa.stamp_ns == fb.stamp_ns
            for field in ("rgb", "depth_mm", "segmentation"):
                np.testing.assert_array_equal(getattr(fa, field), getattr(fb, field))


def test_generated_mcap_exports_ground_truth_as_segmentation(tmp_path: Path) -> None:
    building = generate("room", frames=6, seed=0, size=(160, 120))
    mcap = write_native("mcap", building, tmp_path / "room.mcap", quiet=True).path
    export(mcap, tmp_path / "ref", format="rliac-folder", quiet=True)
    run_conversion(tmp_path / "ref", tmp_path / "back.mcap")
    with open_dataset(mcap) as a, open_dataset(tmp_path / "back.mcap") as b:
        assert a.names == b.names
        for fa, fb in zip(a, b, strict=True):
            np.testing.assert_array_equal(fb.segmentation, segmentation_from_gt(fa.gt_saliency))
            np.testing.assert_array_equal(fa.rgb, fb.rgb)


def test_plain_reference_folder_gets_default_names_and_stamps(source: Path, tmp_path: Path) -> None:
    src = Path(shutil.copytree(source, tmp_path / "src"))
    (src / "rliac_frames.txt").unlink()
    (src / "manifest.json").unlink()
    run_conversion(src, tmp_path / "r.mcap", source_format="rliac-folder")
    with open_dataset(tmp_path / "r.mcap") as ds:
        assert ds.names[:2] == ("image_data/img000", "image_data/img001")
        assert ds[1].stamp_ns - ds[0].stamp_ns == 200_000_000
        assert ds.eval_split == ()
        layout = json.loads(ds.metadata(REGIONS_METADATA_NAME)["json"])
        assert layout["frame_region"]["image_data/img000"] == 0


def test_its_own_profile_sets_camera_and_frame_rate(source: Path, tmp_path: Path) -> None:
    src = Path(shutil.copytree(source, tmp_path / "src"))
    (src / "rliac_frames.txt").unlink()
    profile = tmp_path / "p.toml"
    profile.write_text("[camera]\nfx = 300\n[stamps]\nframe_rate_hz = 2\n")
    run_conversion(src, tmp_path / "r.mcap", options=ConvertOptions(profile=profile, quiet=True))
    default = load_profile()
    with open_dataset(tmp_path / "r.mcap") as ds:
        assert ds[1].stamp_ns - ds[0].stamp_ns == 500_000_000
        # 160x120 images: the profile's 640x480 camera scaled by 1/4, unset keys the default's
        assert ds.camera.fx == pytest.approx(300 / 4)
        assert ds.camera.fy == pytest.approx(default.fy / 4)
    # the Washington profile is not this format's: its sections are refused, not half-used
    washington = Path(__file__).parents[3] / "converters/washington/profile.toml"
    with pytest.raises(ConversionError, match=r"unknown section \[depth\]"):
        run_conversion(src, tmp_path / "w.mcap", options=ConvertOptions(profile=washington))


def test_bad_reference_folders(source: Path, tmp_path: Path) -> None:
    src = Path(shutil.copytree(source, tmp_path / "src"))
    dat = src / "input_region_map.dat"
    lines = dat.read_text().splitlines()
    lines[4] = "image_data/img004.png = 1"
    dat.write_text("\n".join(lines) + "\n")
    with pytest.raises(DatasetError, match=rf"{dat}, line 5: expected"):
        run_conversion(src, tmp_path / "o.mcap")
    dat.write_text("\n".join(lines[:4]) + "\n")
    (src / "region_map.dat").write_text("0 = [0,0,0,0,0],[0,0,0,0,0];\n")
    with pytest.raises(DatasetError, match=r"region_map\.dat, line 1: expected"):
        run_conversion(src, tmp_path / "o.mcap")
    (src / "region_map.dat").unlink()
    (src / "image_data" / "img003_depth.png").unlink()
    (src / "image_data" / "img006.png").write_bytes(b"broken")
    summary, _ = run_conversion(src, tmp_path / "o.mcap")
    names = [rec["name"] for rec in read_manifest(source)["frames"]]
    assert {(s.name, s.reason) for s in summary.skipped} == {
        (names[3], "missing depth"),
        (names[6], "unreadable image"),
    }
    with pytest.raises(ConversionError, match="missing depth"):
        run_conversion(src, tmp_path / "s.mcap", options=ConvertOptions(strict=True))
    empty = tmp_path / "empty"
    (empty / "image_data").mkdir(parents=True)
    (empty / "region_map.dat").write_text("")
    with pytest.raises(ConversionError, match=r"expected image_data/imgNNN\.png images"):
        run_conversion(empty, tmp_path / "e.mcap", source_format="rliac-folder")
