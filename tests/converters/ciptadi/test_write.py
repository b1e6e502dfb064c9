"""Ciptadi / GIT writer: RGB/, depth/, GT/ by stem, metric or normalised depth."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from rliac_data.converters import write_native
from rliac_data.converters.ciptadi.write import binary_gt, normalise_depth
from rliac_data.manifest import array_digest, read_manifest
from rliac_data.synth import generate


@pytest.fixture(scope="module")
def building() -> Any:
    return generate("room", frames=6, seed=3, size=(160, 120))


@pytest.mark.parametrize("normalised", [False, True])
def test_layout_and_manifest(building: Any, tmp_path: Path, normalised: bool) -> None:
    out = write_native(
        "ciptadi", building, tmp_path / "git", quiet=True, normalised_depth=normalised
    ).path
    stems = ["0001", "0002", "0003", "0004", "0005", "0006"]
    for folder in ("RGB", "depth", "GT"):
        assert sorted(p.stem for p in (out / folder).iterdir()) == stems
    manifest = read_manifest(out)
    assert manifest["depth_metric"] is (not normalised)
    truth = {v.frame.name: v.frame for v in building.views()}
    for rec in manifest["frames"]:
        stem = rec["name"]
        rgb = cv2.imread(str(out / "RGB" / f"{stem}.png"))[:, :, ::-1]
        depth = cv2.imread(str(out / "depth" / f"{stem}.png"), cv2.IMREAD_UNCHANGED)
        gt = cv2.imread(str(out / "GT" / f"{stem}.png"), cv2.IMREAD_UNCHANGED)
        assert depth.dtype == (np.uint8 if normalised else np.uint16)
        assert set(np.unique(gt).tolist()) <= {0, 255}
        assert array_digest(np.ascontiguousarray(rgb)) == rec["rgb_sha256"]
        assert array_digest(depth.astype(np.uint16)) == rec["depth_sha256"]
        assert array_digest(gt) == rec["gt_sha256"]
        source = truth[rec["source_name"]]
        np.testing.assert_array_equal(gt == 255, source.gt_saliency == 255)
        if normalised:
            valid = source.depth_mm > 0
            assert depth[valid].max() == 255 and depth[valid].min() >= 1
            assert np.all(depth[~valid] == 0)


def test_normalise_depth_and_binary_gt_by_hand() -> None:
    depth = np.array([[0, 1000, 2000, 4000]], dtype=np.uint16)
    np.testing.assert_array_equal(normalise_depth(depth), [[0, 64, 128, 255]])
    np.testing.assert_array_equal(normalise_depth(np.zeros((2, 2), np.uint16)), np.zeros((2, 2)))
    gt = np.array([[0, 128, 255, 7]], dtype=np.uint8)
    np.testing.assert_array_equal(binary_gt(gt), [[0, 0, 255, 0]])


def test_same_seed_gives_byte_identical_files(building: Any, tmp_path: Path) -> None:
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    first = write_native("ciptadi", building, tmp_path / "a" / "git", quiet=True).path
    again = write_native("ciptadi", building, tmp_path / "b" / "git", quiet=True).path
    files = sorted(p.relative_to(first) for p in first.rglob("*") if p.is_file())
    assert len(files) == 20  # 6 frames x 3 images, the manifest and the annotation file
    for rel in files:
        assert (first / rel).read_bytes() == (again / rel).read_bytes(), rel
