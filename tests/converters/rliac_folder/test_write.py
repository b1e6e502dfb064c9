"""rliac-folder writer: the reference program's image_data/ and .dat files."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from rliac_data.converters import write_native
from rliac_data.manifest import array_digest, read_manifest
from rliac_data.regions import read_input_region_map, read_region_map
from rliac_data.synth import generate


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[Any, Path]:
    building = generate("short-corridor", frames=40, seed=0, size=(160, 120))
    out = tmp_path_factory.mktemp("ref") / "dataset"
    return building, write_native(
        "rliac-folder", building, out, quiet=True, segmentation="depth"
    ).path


def test_images_masks_and_manifest(written: tuple[Any, Path]) -> None:
    building, out = written
    manifest = read_manifest(out)
    assert len(manifest["frames"]) == building.frame_count == 40
    names = sorted(p.name for p in (out / "image_data").iterdir())
    assert names[:3] == ["img000.png", "img000_GT.png", "img000_depth.png"]
    assert len(names) == 120
    truth = {v.frame.name: v.frame for v in building.views()}
    hits, salient = [], []
    for k, rec in enumerate(manifest["frames"]):
        assert rec["files"]["rgb"] == f"image_data/img{k:03d}.png"
        rgb = cv2.imread(str(out / rec["files"]["rgb"]))[:, :, ::-1]
        depth = cv2.imread(str(out / rec["files"]["depth"]), cv2.IMREAD_UNCHANGED)
        seg = cv2.imread(str(out / rec["files"]["segmentation"]), cv2.IMREAD_UNCHANGED)
        assert array_digest(np.ascontiguousarray(rgb)) == rec["rgb_sha256"]
        assert array_digest(depth) == rec["depth_sha256"]
        assert array_digest(seg) == rec["segmentation_sha256"]
        gt = truth[rec["name"]].gt_saliency
        assert set(np.unique(seg).tolist()) <= {0, 75, 125, 255}
        hits.append(int(((seg == 255) & (gt == 255)).sum()))
        salient.append(int((seg == 255).sum()))
    # Depth segmentation, not a copy of the ground truth: mostly on true objects.
    assert manifest["segmentation"] == "depth"
    assert sum(salient) > 0 and sum(hits) / sum(salient) > 0.6


def test_gt_mode_re_encodes_the_ground_truth(tmp_path: Path) -> None:
    building = generate("room", frames=6, seed=0, size=(160, 120))
    out = write_native("rliac-folder", building, tmp_path / "d", quiet=True, segmentation="gt").path
    truth = {v.frame.name: v.frame for v in building.views()}
    for rec in read_manifest(out)["frames"]:
        seg = cv2.imread(str(out / rec["files"]["segmentation"]), cv2.IMREAD_UNCHANGED)
        gt = truth[rec["name"]].gt_saliency
        np.testing.assert_array_equal(seg == 255, gt == 255)
        np.testing.assert_array_equal(seg == 125, gt == 128)
        np.testing.assert_array_equal(seg == 0, (gt != 255) & (gt != 128))


def test_region_files_follow_the_building_layout(written: tuple[Any, Path]) -> None:
    building, out = written
    layout = json.loads(building.regions.to_json())
    ids = sorted(int(k) for k in layout["region_area"])
    index = {r: k for k, r in enumerate(ids)}
    regions = read_input_region_map(out / "input_region_map.dat")
    manifest = read_manifest(out)
    assert list(regions) == [f"image_data/img{k:03d}.png" for k in range(40)]
    for k, rec in enumerate(manifest["frames"]):
        assert regions[f"image_data/img{k:03d}.png"] == index[layout["frame_region"][rec["name"]]]
    nodes = read_region_map(out / "region_map.dat")
    assert list(nodes) == list(range(len(ids)))
    for a, b, direction in layout["edges"]:
        node = nodes[index[a]]
        assert node.neighbour(direction) == index[b]
        ca, cb = np.array(layout["centroids_m"][str(a)]), np.array(layout["centroids_m"][str(b)])
        assert node.cost(direction) == pytest.approx(np.linalg.norm(ca - cb) / 0.5)
    wired = {(index[a], d) for a, _, d in layout["edges"]}
    for node in nodes.values():
        for d in ("up", "down", "left", "right"):
            if (node.index, d) not in wired:
                assert node.neighbour(d) is None


def test_default_is_the_ground_truth_and_byte_identical(tmp_path: Path) -> None:
    building = generate("room", frames=6, seed=0, size=(160, 120))
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    first = write_native("rliac-folder", building, tmp_path / "a" / "d", quiet=True).path
    again = write_native("rliac-folder", building, tmp_path / "b" / "d", quiet=True).path
    assert read_manifest(first)["segmentation"] == "gt"
    files = sorted(p.relative_to(first) for p in first.rglob("*") if p.is_file())
    for rel in files:
        assert (first / rel).read_bytes() == (again / rel).read_bytes(), rel
