"""Parameter profiles: the reference values of PAPER.md section 1, overrides, validation."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import pytest

import rliac_data.segmentation as segmentation
from rliac_data.errors import SegmentationError
from rliac_data.segmentation import PROFILES, SegmentationParams

# PAPER.md section 1 table, typed in by hand: (floor, tabletop).
REFERENCE = {
    "max_range_m": (3.0, 4.0),
    "plane_threshold_m": (0.05, 0.05),
    "voxel_leaf_m": (0.06, 0.02),
    "min_plane_points": (50000, 5000),
    "object_max_plane_distance_m": (2.0, 1.0),
    "object_min_plane_distance_m": (0.05, 0.01),
    "plane_cos_threshold": (0.9, 0.9),
    "wall_threshold_m": (0.1, 0.1),
    "wall_min_diagonal_m": (1.5, 1.5),
    "wall_angle_tolerance_rad": (0.05, 0.05),
    "wall_distance_m": (0.1, 0.1),
    "cluster_distance_m": (0.1, 0.03),
    "object_min_size_m": (0.2, 0.08),
    "object_max_size_m": (1.5, 0.8),
    "border_px": (10, 10),
    "border_range_m": (0.02, 0.02),
}


@pytest.mark.parametrize("name", sorted(REFERENCE))
def test_profiles_hold_the_reference_values(name: str) -> None:
    floor, tabletop = REFERENCE[name]
    assert getattr(SegmentationParams.profile("floor"), name) == floor
    assert getattr(SegmentationParams.profile("tabletop"), name) == tabletop


def test_profiles_file_is_the_source_and_documents_every_key() -> None:
    path = Path(segmentation.__file__).with_name("profiles.toml")
    table = tomllib.loads(path.read_text())
    assert set(table) == set(PROFILES) == {"floor", "tabletop"}
    text = path.read_text()
    for key in table["floor"]:
        line = next(ln for ln in text.splitlines() if ln.startswith(f"{key} "))
        assert "#" in line, f"{key} has no comment in profiles.toml"
    for name, values in table.items():
        assert SegmentationParams.from_mapping(values) == PROFILES[name]


def test_every_value_can_be_overridden() -> None:
    base = SegmentationParams.profile("tabletop")
    changed = dataclasses.replace(base, max_range_m=2.5, up_camera=(0.0, -0.8, -0.6))
    assert changed.max_range_m == 2.5
    assert changed.up_camera == (0.0, -0.8, -0.6)
    assert base.max_range_m == 4.0


def test_min_plane_points_scale_with_the_image() -> None:
    floor = SegmentationParams.profile("floor")
    assert floor.plane_points_for(640 * 480) == 50000
    assert floor.plane_points_for(320 * 240) == 12500


@pytest.mark.parametrize(
    "override",
    [
        {"max_range_m": 0.0},
        {"voxel_leaf_m": -0.1},
        {"plane_cos_threshold": 1.5},
        {"object_min_size_m": 2.0},
        {"border_px": -1},
        {"up_camera": (0.0, 0.0, 0.0)},
        {"cluster_distance_m": float("nan")},
    ],
)
def test_bad_values_are_refused(override: dict[str, object]) -> None:
    with pytest.raises(SegmentationError, match="Expected"):
        dataclasses.replace(SegmentationParams(), **override)  # type: ignore[arg-type]


def test_unknown_profile_and_keys_are_refused() -> None:
    with pytest.raises(SegmentationError, match="floor"):
        SegmentationParams.profile("kitchen")
    with pytest.raises(SegmentationError, match="voxel_size"):
        SegmentationParams.from_mapping({"voxel_size": 0.1})
