"""Every ENSTA bag variant converts to an MCAP whose frames equal the manifest.

The manifest is the generator's record, read here as the oracle; the
converter never reads it, so a converted bag carries what the bag holds and
nothing more: no ground truth, no areas, no regions, and an eval split only
from ``--eval-split``.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import CachedBuilding
from scipy.spatial.transform import Rotation

from rliac_data.converters import CONVERTERS, ConvertOptions, read_eval_split, write_native
from rliac_data.converters.ensta import load_profile
from rliac_data.converters.ensta.read import BagProfile
from rliac_data.converters.run import recognise, run_conversion
from rliac_data.manifest import array_digest, read_manifest
from rliac_data.mcap.reader import open_dataset
from rliac_data.schema import REGIONS_METADATA_NAME
from rliac_data.synth import generate
from rliac_data.verify import verify

FRAMES = 20


@cache
def office() -> CachedBuilding:
    return CachedBuilding(generate("office", frames=FRAMES, seed=5, size=(160, 120)))


def write_bag(path: Path, **options: Any) -> Path:
    """The office as an ENSTA bag at ``path`` (a file, or a folder with ``ros2=True``)."""
    return write_native("ensta-rosbag", office(), path, **options).path


def rotation_error_rad(a: np.ndarray, b: np.ndarray) -> float:
    return float(Rotation.from_matrix(a[:3, :3].T @ b[:3, :3]).magnitude())


def check_against_manifest(out: Path, bag: Path, *, lossless_rgb: bool = True) -> None:
    man = read_manifest(bag)
    entries = {f["name"]: f for f in man["frames"]}
    with open_dataset(out) as ds:
        assert len(ds) == len(entries)
        assert ds.info.source_format == "ensta-rosbag" and ds.info.poses == "measured"
        # what the bag does not hold stays out: no side file of the generator is read
        assert ds.eval_split == () and man["eval_split"]
        assert set(ds.info.areas) == set()
        assert ds.metadata(REGIONS_METADATA_NAME) is None
        for frame in ds:
            entry = entries[frame.name]
            assert frame.stamp_ns == entry["stamp_ns"]
            if lossless_rgb:
                assert array_digest(frame.rgb) == entry["rgb_sha256"]
            assert array_digest(frame.depth_mm) == entry["depth_sha256"]
            truth = np.array(entry["pose_map_camera"])
            assert frame.pose_map_camera is not None
            assert np.abs(frame.pose_map_camera[:3, 3] - truth[:3, 3]).max() < 1e-6
            assert rotation_error_rad(frame.pose_map_camera, truth) < 1e-6
            assert frame.gt_saliency is None and frame.gt_boxes is None and frame.area is None
        # ... although the generator had ground truth to give
        assert all(e["gt_sha256"] and e["area"] for e in man["frames"])
        assert any(e["boxes"] for e in man["frames"])
        grid = ds.occupancy_grid()
        assert grid is not None
        assert array_digest(grid.data) == man["building"]["grid"]["data_sha256"]
        np.testing.assert_allclose(ds.camera.k, office().camera.k)
    report = verify(out)
    assert report.problems == [], report.problems


VARIANTS: dict[str, dict[str, Any]] = {
    "raw-bgr8": {},
    "raw-rgb8-tfMessage": {"rgb_encoding": "rgb8", "tf_type": "tf/msg/tfMessage"},
    "depth-32FC1": {"depth_encoding": "32FC1"},
    "compressed-png": {"compressed": True},
    "bz2": {"compression": "bz2"},
    "lz4-compressed": {"compression": "lz4", "compressed": True},
}


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_ros1_variants_equal_manifest(tmp_path: Path, variant: str) -> None:
    bag = write_bag(tmp_path / "office.bag", **VARIANTS[variant])
    summary, found = run_conversion(bag, tmp_path / "out.mcap", options=ConvertOptions(quiet=True))
    assert found.name == "ensta" and "ROS 1 bag" in found.description
    assert summary.frames_written == FRAMES and summary.skipped == ()
    check_against_manifest(tmp_path / "out.mcap", bag)


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_ros2_bag_equals_manifest(tmp_path: Path, storage: str) -> None:
    bag = write_bag(tmp_path / "office", ros2=True, storage=storage)
    summary, found = run_conversion(bag, tmp_path / "out.mcap", options=ConvertOptions(quiet=True))
    assert found.name == "ensta" and "ROS 2" in found.description
    assert summary.frames_written == FRAMES
    check_against_manifest(tmp_path / "out.mcap", bag)


def test_jpeg_rgb_is_close_and_depth_exact(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "j.bag", compressed=True, jpeg=True)
    run_conversion(bag, tmp_path / "j.mcap", options=ConvertOptions(quiet=True))
    check_against_manifest(tmp_path / "j.mcap", bag, lossless_rgb=False)
    truth = {v.frame.stamp_ns: v.frame.rgb for v in office().views()}
    with open_dataset(tmp_path / "j.mcap") as ds:
        for frame in ds:
            err = np.abs(frame.rgb.astype(int) - truth[frame.stamp_ns].astype(int))
            assert err.mean() < 4.0


def test_subsampling_keeps_names_and_counts(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "office.bag")
    summary, _ = run_conversion(
        bag, tmp_path / "every.mcap", options=ConvertOptions(every=3, quiet=True)
    )
    assert summary.frames_written == 7 and summary.subsampled == 13
    with open_dataset(tmp_path / "every.mcap") as ds:
        assert ds.names[:3] == ("office/office_0", "office/office_3", "office/office_6")
        assert ds.eval_split == ()  # the bag holds none
    summary, _ = run_conversion(
        bag, tmp_path / "rate.mcap", options=ConvertOptions(rate_hz=1.0, quiet=True)
    )
    # 5 Hz source, 1 Hz kept: one frame in five
    assert summary.frames_written == 4
    split = ("office/office_2", "office/office_4", "office/nothing")
    summary, _ = run_conversion(
        bag, tmp_path / "split.mcap", options=ConvertOptions(eval_split=split, quiet=True)
    )
    with open_dataset(tmp_path / "split.mcap") as ds:
        assert ds.eval_split == ("office/office_2", "office/office_4")
    assert "eval split: 1 names match no written frame" in summary.notes


def test_the_eval_split_beside_the_bag_comes_in_through_the_eval_split_option(
    tmp_path: Path,
) -> None:
    # The writer lays the labelled-frame list beside the bag as the release does; a user
    # hands it to --eval-split, the only door for it.
    bag = write_bag(tmp_path / "office.bag")
    split_file = tmp_path / "office_eval_split.txt"
    split = read_eval_split(split_file)
    assert split and list(split) == read_manifest(bag)["eval_split"]
    options = ConvertOptions(eval_split=split, quiet=True)
    summary, _ = run_conversion(bag, tmp_path / "split.mcap", options=options)
    with open_dataset(tmp_path / "split.mcap") as ds:
        assert ds.eval_split == split
    assert f"eval split: {len(split)} frames" in summary.notes


def test_pairing_tolerance_skips_and_counts_unmatched(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "office.bag")
    man = read_manifest(bag)
    offsets = [abs(f["depth_stamp_ns"] - f["stamp_ns"]) for f in man["frames"]]
    profile = tmp_path / "tight.toml"
    profile.write_text("[pairing]\ntolerance_ms = 4.5\n")
    summary, _ = run_conversion(
        bag, tmp_path / "t.mcap", options=ConvertOptions(profile=profile, quiet=True)
    )
    far = [f["name"] for f, o in zip(man["frames"], offsets, strict=True) if o > 4_500_000]
    assert far, "the seed should give some offsets above 4.5 ms"
    assert summary.frames_written == FRAMES - len(far)
    assert sorted(s.name for s in summary.skipped) == sorted(far)
    assert summary.skipped_by_reason() == {"no depth within 4.5 ms": len(far)}
    assert any(f"without an rgb partner: {len(far)}" in n for n in summary.notes)


@pytest.mark.parametrize(("keep_every_s", "expected"), [(0.0, 1), (10.0, 2), (1.0, None)])
def test_map_grids_kept_periodically_and_the_last(
    tmp_path: Path, keep_every_s: float, expected: int | None
) -> None:
    bag = write_bag(tmp_path / "office.bag")
    profile = tmp_path / "maps.toml"
    profile.write_text(f"[map]\nkeep_every_s = {keep_every_s}\n")
    summary, _ = run_conversion(
        bag, tmp_path / "m.mcap", options=ConvertOptions(profile=profile, quiet=True)
    )
    in_bag = int(next(n for n in summary.notes if n.startswith("/map")).split()[2])
    with open_dataset(tmp_path / "m.mcap") as ds:
        grids = list(ds.occupancy_grids())
    assert len(grids) == (in_bag if expected is None else expected)
    stamps = [g.stamp_ns for g in grids]
    assert stamps == sorted(stamps)
    man = read_manifest(bag)
    assert array_digest(grids[-1].data) == man["building"]["grid"]["data_sha256"]


def test_slam_pose_fallback_without_tf(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "office.bag")
    profile = tmp_path / "no_tf.toml"
    profile.write_text('[topics]\ntf = ["/not_recorded"]\n')
    summary, _ = run_conversion(
        bag, tmp_path / "slam.mcap", options=ConvertOptions(profile=profile, quiet=True)
    )
    assert summary.frames_written == FRAMES
    check_against_manifest(tmp_path / "slam.mcap", bag)


def test_profile_defaults_and_recognition(tmp_path: Path) -> None:
    default = load_profile()
    assert default.rgb[0] == "/camera/rgb/image_color" and default.tolerance_ms == 20.0
    assert isinstance(default, BagProfile) and default.slam_pose == ("/slam_out_pose",)
    bad = tmp_path / "bad.toml"
    bad.write_text("[topics]\ncolour = '/x'\n")
    from rliac_data.errors import ConversionError

    with pytest.raises(ConversionError, match="unknown key 'colour'"):
        load_profile(bad)
    bag = write_bag(tmp_path / "office.bag")
    assert recognise(bag).name == "ensta"
    assert CONVERTERS.get("ensta").detect(tmp_path / "bad.toml") is None


def test_foxglove_typescript_libraries_decode_the_converted_file(tmp_path: Path) -> None:
    import json
    import shutil
    import subprocess

    interop = Path(__file__).resolve().parents[2] / "interop"
    node = shutil.which("node")
    assert node is not None, "node is needed: make test installs the interop packages"
    assert (interop / "node_modules" / "@mcap" / "core").is_dir(), "run scripts/setup.sh"
    bag = write_bag(tmp_path / "office.bag", compressed=True)
    out = tmp_path / "office.mcap"
    run_conversion(bag, out, options=ConvertOptions(quiet=True))
    result = subprocess.run(
        [node, str(interop / "decode_mcap.mjs"), str(out)],
        check=True,
        capture_output=True,
        text=True,
        timeout=120,
    )
    report = json.loads(result.stdout)
    assert report["problems"] == []
    assert report["counts"]["/camera/rgb/image_raw"] == FRAMES
    assert report["counts"]["/map"] >= 1
    assert report["samples"]["/frame"]["text"] == "office/office_0"
