"""Washington RGB-D Scenes v1 writer: the release layout, read back with cv2 and scipy.io."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
import scipy.io

from rliac_data.converters import write_native
from rliac_data.converters.washington import V1_SCENES
from rliac_data.converters.washington.write_v1 import ScenePlan, matlab_box
from rliac_data.errors import DatasetError
from rliac_data.frame import Box
from rliac_data.manifest import array_digest, read_manifest
from rliac_data.synth import generate


@pytest.fixture(scope="module")
def building() -> Any:
    return generate("room", frames=40, seed=0, size=(160, 120))


@pytest.fixture(scope="module")
def written(building: Any, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("v1") / "rgbd-scenes"
    return write_native("washington-v1", building, out, quiet=True).path


def test_room_is_cut_into_the_eight_release_scenes(written: Path) -> None:
    assert sorted(p.name for p in written.iterdir() if p.is_dir()) == sorted(V1_SCENES)
    for scene in V1_SCENES:
        assert (written / scene / f"{scene}.mat").is_file()
        assert (written / scene / f"{scene}_1.png").is_file()
        assert (written / scene / f"{scene}_1_depth.png").is_file()
        assert not (written / scene / f"{scene}_0.png").exists()  # numbered from 1


def test_images_match_the_manifest_bit_for_bit(written: Path) -> None:
    manifest = read_manifest(written)
    assert manifest["format"] == "washington-v1"
    assert len(manifest["frames"]) == 40
    for rec in manifest["frames"]:
        rgb = cv2.imread(str(written / rec["files"]["rgb"]), cv2.IMREAD_COLOR)[:, :, ::-1]
        depth = cv2.imread(str(written / rec["files"]["depth"]), cv2.IMREAD_UNCHANGED)
        assert depth.dtype == np.uint16
        assert array_digest(np.ascontiguousarray(rgb)) == rec["rgb_sha256"]
        assert array_digest(depth) == rec["depth_sha256"]
        scene, n = rec["sequence"], rec["index"]
        assert rec["name"] == f"{scene}/{scene}_{n}"


def test_mat_boxes_use_matlab_one_based_inclusive_pixels(written: Path) -> None:
    manifest = read_manifest(written)
    by_scene: dict[str, list[dict[str, Any]]] = {}
    for rec in manifest["frames"]:
        by_scene.setdefault(rec["sequence"], []).append(rec)
    checked = 0
    for scene, records in by_scene.items():
        cells = scipy.io.loadmat(str(written / scene / f"{scene}.mat"))["bboxes"]
        assert cells.shape == (1, len(records))
        for rec in records:
            entry = cells[0, rec["index"] - 1]
            if not rec["boxes"]:
                assert entry.size == 0
                continue
            assert entry.shape == (1, len(rec["boxes"]))
            for k, box in enumerate(rec["boxes"]):
                s = entry[0, k]
                assert str(s["category"][0]) == box["label"]
                assert float(s["instance"][0, 0]) == float(box["instance"])
                assert float(s["left"][0, 0]) == box["x_min"] + 1
                assert float(s["right"][0, 0]) == box["x_max"]
                assert float(s["top"][0, 0]) == box["y_min"] + 1
                assert float(s["bottom"][0, 0]) == box["y_max"]
                checked += 1
    assert checked > 50


def test_matlab_box_of_a_hand_made_box() -> None:
    # A box covering 0-based columns 10..19 and rows 0..4 is Matlab columns 11..20, rows 1..5.
    fields = matlab_box(Box(10, 0, 20, 5, label="bowl", instance="3"))
    assert fields == {
        "category": "bowl",
        "instance": 3.0,
        "top": 1.0,
        "bottom": 5.0,
        "left": 11.0,
        "right": 20.0,
    }
    assert matlab_box(Box(0, 0, 1, 1, instance="mug_2"))["instance"] == "mug_2"


def test_scene_plan_keeps_sequences_when_too_short_to_cut() -> None:
    plan = ScenePlan([("desk_1", 20)])
    assert plan.scenes == ["desk_1"]
    assert plan.locate("desk_1", 19) == ("desk_1", 20)
    plan = ScenePlan([("a", 5), ("b", 3)])
    assert plan.scenes == ["a", "b"] and plan.locate("b", 0) == ("b", 1)
    cut = ScenePlan([("room", 33)])
    assert cut.scenes == list(V1_SCENES)
    assert cut.locate("room", 0) == ("desk_1", 1)
    assert cut.locate("room", 32)[0] == "table_small_2"


def test_refuses_a_non_empty_folder_unless_forced(building: Any, written: Path) -> None:
    with pytest.raises(DatasetError, match="not empty"):
        write_native("washington-v1", building, written, quiet=True)
    assert (written / "manifest.json").is_file()  # untouched


def test_same_seed_gives_byte_identical_files(building: Any, written: Path, tmp_path: Path) -> None:
    again = write_native("washington-v1", building, tmp_path / written.name, quiet=True).path
    files = sorted(p.relative_to(written) for p in written.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    for rel in files:
        assert (written / rel).read_bytes() == (again / rel).read_bytes(), rel


def test_the_generator_names_its_room_sequences_after_the_release_scenes() -> None:
    # The core keeps its own copy (it imports no converter): the two must not drift apart.
    from rliac_data.synth.layouts import ROOM_SEQUENCE_NAMES

    assert ROOM_SEQUENCE_NAMES == V1_SCENES
