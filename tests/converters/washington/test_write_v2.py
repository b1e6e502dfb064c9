"""Washington RGB-D Scenes v2 writer: images, .pose, .ply and .label as the release."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np
import open3d as o3d
import pytest
from scipy.spatial.transform import Rotation

from rliac_data.converters import write_native
from rliac_data.converters.washington.write_v2 import categories, pose_line
from rliac_data.manifest import array_digest, read_manifest
from rliac_data.synth import generate


@pytest.fixture(scope="module")
def building() -> Any:
    return generate("room", frames=12, seed=1, size=(160, 120))


@pytest.fixture(scope="module")
def written(building: Any, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("v2") / "rgbd-scenes-v2"
    return write_native("washington-v2", building, out, quiet=True, point_spacing_m=0.03).path


def test_layout_of_the_release(written: Path) -> None:
    assert sorted(p.name for p in (written / "imgs").iterdir()) == ["scene_01"]
    assert sorted(p.name for p in (written / "pc").iterdir()) == ["01.label", "01.ply", "01.pose"]
    frames = sorted((written / "imgs" / "scene_01").iterdir())
    assert frames[0].name == "00000-color.png" and frames[1].name == "00000-depth.png"
    assert len(frames) == 24


def test_images_and_poses_match_the_manifest(written: Path) -> None:
    manifest = read_manifest(written)
    lines = (written / "pc" / "01.pose").read_text().splitlines()
    assert len(lines) == len(manifest["frames"]) == 12
    for rec, line in zip(manifest["frames"], lines, strict=True):
        rgb = cv2.imread(str(written / rec["files"]["rgb"]))[:, :, ::-1]
        depth = cv2.imread(str(written / rec["files"]["depth"]), cv2.IMREAD_UNCHANGED)
        assert array_digest(np.ascontiguousarray(rgb)) == rec["rgb_sha256"]
        assert array_digest(depth) == rec["depth_sha256"]
        w, x, y, z, tx, ty, tz = (float(v) for v in line.split())
        pose = np.eye(4)
        pose[:3, :3] = Rotation.from_quat([x, y, z, w]).as_matrix()
        pose[:3, 3] = [tx, ty, tz]
        np.testing.assert_allclose(pose, rec["pose_map_camera"], atol=1e-12)


def test_pose_line_is_w_first() -> None:
    pose = np.eye(4)
    pose[:3, 3] = [1.0, 2.0, 3.0]
    assert [float(v) for v in pose_line(pose).split()] == [1.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0]


def test_point_cloud_and_labels_agree(written: Path, building: Any) -> None:
    cloud = o3d.io.read_point_cloud(str(written / "pc" / "01.ply"))
    lines = (written / "pc" / "01.label").read_text().split()
    assert int(lines[0]) == len(cloud.points) == len(lines) - 1
    labels = np.array([int(v) for v in lines[1:]])
    names = categories()
    salient = {o.label for o in building.objects if o.salient}
    used = {names[k - 1] for k in np.unique(labels[labels > 0])}
    assert used and used <= salient
    # Each point carries the category of the salient object it was sampled on.
    _, _, instances = building.scene_points("desk_1", spacing_m=0.03)
    by_instance = {o.instance: o for o in building.objects}
    expected = np.array(
        [
            names.index(by_instance[i].label) + 1
            if i in by_instance and by_instance[i].salient
            else 0
            for i in instances.tolist()
        ]
    )
    np.testing.assert_array_equal(labels, expected)


def test_same_seed_gives_byte_identical_files(building: Any, written: Path, tmp_path: Path) -> None:
    again = write_native(
        "washington-v2", building, tmp_path / written.name, quiet=True, point_spacing_m=0.03
    ).path
    files = sorted(p.relative_to(written) for p in written.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    for rel in files:
        assert (written / rel).read_bytes() == (again / rel).read_bytes(), rel
