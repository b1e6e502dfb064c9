"""Parameters of the depth-based object segmentation and their named profiles.

The profiles ``floor`` (robot recordings) and ``tabletop`` (RGB-D scenes) are
read from ``profiles.toml`` next to this module; their values are those of the
reference yaml (PAPER.md section 1). Fields missing from a profile keep the
dataclass default, which is the ``floor`` value.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from types import MappingProxyType
from typing import Any

from rliac_data.errors import SegmentationError

#: Pixel count for which ``min_plane_points`` is stated (a 640x480 image).
REFERENCE_PIXELS = 640 * 480
#: Ways to pick the major plane among the acceptable ones.
MAJOR_PLANE_CHOICES = ("largest", "highest")
#: Where objects are clustered: above the one major plane (the paper), or above
#: every support plane found (floor and table tops).
SUPPORT_PLANE_CHOICES = ("major", "all")


@dataclass(frozen=True)
class SegmentationParams:
    """Every value the segmentation uses; distances in metres, image sizes in px.

    Attributes:
        max_range_m: points farther than this from the camera (along the optical
            axis) are unavailable.
        plane_threshold_m: RANSAC inlier distance of the major plane; pixels
            within it are labelled not salient unless a kept candidate holds them.
        voxel_leaf_m: voxel grid leaf size used for RANSAC and clustering.
        min_plane_points: inlier pixels a major plane needs, stated for a
            640x480 image and scaled by the image's pixel count.
        object_max_plane_distance_m: a candidate whose lowest point is higher
            above the plane is rejected (``too_far_from_plane``).
        object_min_plane_distance_m: lower limit of the object prism: voxels
            whose centroid is higher above the plane seed candidates. A
            candidate that never rises above ``plane_threshold_m`` (it stays in
            the plane's inlier band) is rejected (``too_close_to_plane``).
        plane_cos_threshold: minimum cos between a plane normal and the
            previous plane's (tracking, re-detection).
        up_cos_threshold: minimum cos between the first plane's normal and the
            expected up direction; looser for hand-held cameras that look down
            at a table by up to 45 degrees without a pose.
        wall_threshold_m: RANSAC inlier distance of walls.
        wall_min_diagonal_m: minimum diagonal of a wall's inlier extent, in the
            wall plane.
        wall_angle_tolerance_rad: walls are perpendicular to the major plane
            within this angle.
        wall_distance_m: a candidate whose centroid is within this of a wall is
            rejected (``near_wall``).
        wall_link_distance_m: a wall is the largest piece of its RANSAC inliers
            linked by gaps up to this (coplanar objects elsewhere are not wall).
        wall_link_along_m: gaps up to this along a wall's horizontal direction
            (a doorway) still join its pieces into one wall.
        cluster_distance_m: Euclidean clustering distance between voxel centroids.
        object_min_size_m: minimum diagonal of a candidate's 3-D bounding box.
        object_max_size_m: maximum diagonal of a candidate's 3-D bounding box.
        border_px: width of the image border band: its pixels are unavailable
            and candidates reaching into it are rejected (``border``).
        border_range_m: candidates reaching within this of ``max_range_m`` are
            cut by the far end of the field of view and rejected (``border``).
        up_camera: expected up direction in the camera optical frame (x right,
            y down, z forward) used to find the major plane when no previous
            plane is tracked; a per-frame value (from the camera pose) overrides it.
        major_plane: which acceptable plane is the major plane when detecting:
            ``largest`` (the most RANSAC inliers, the paper) or ``highest`` (the
            one nearest the camera: a table top rather than the floor around it).
        support_planes: where objects are clustered: ``major`` (the paper: above
            the one tracked major plane) or ``all`` (above every horizontal
            support found in the frame, the floor and table tops; see
            ``rliac_data.segmentation.supports``).
        parallel_tolerance_rad: with ``highest`` or ``support_planes = "all"``, a surface above the largest
            plane must refit parallel to it within this angle.
        ransac_iterations: RANSAC iterations per plane search.
        ransac_max_points: voxel centroids given to RANSAC (plane and walls) at
            most, a seeded uniform subset; RANSAC time grows with their number.
        max_plane_attempts: planes tried (largest first) before the major plane
            is declared not found.
        max_walls: most walls kept per frame.
        max_wall_attempts: planes tried when searching walls.
        min_cluster_voxels: clusters of fewer voxels are noise, not candidates;
            their pixels stay undetermined.
        sample_stride_px: pixel stride of the cloud used for the plane and wall
            RANSAC (0 = chosen from the leaf size and range); labelling is
            always per pixel.
        seed: seed of the RANSAC sampling, so that results are reproducible.
    """

    max_range_m: float = 3.0
    plane_threshold_m: float = 0.05
    voxel_leaf_m: float = 0.06
    min_plane_points: int = 50000
    object_max_plane_distance_m: float = 2.0
    object_min_plane_distance_m: float = 0.05
    plane_cos_threshold: float = 0.9
    up_cos_threshold: float = 0.9
    wall_threshold_m: float = 0.1
    wall_min_diagonal_m: float = 1.5
    wall_angle_tolerance_rad: float = 0.05
    wall_distance_m: float = 0.1
    wall_link_distance_m: float = 0.2
    wall_link_along_m: float = 1.2
    cluster_distance_m: float = 0.1
    object_min_size_m: float = 0.2
    object_max_size_m: float = 1.5
    border_px: int = 10
    border_range_m: float = 0.02
    up_camera: tuple[float, float, float] = (0.0, -1.0, 0.0)
    major_plane: str = "largest"
    support_planes: str = "major"
    parallel_tolerance_rad: float = 0.05
    ransac_iterations: int = 200
    ransac_max_points: int = 4000
    max_plane_attempts: int = 3
    max_walls: int = 4
    max_wall_attempts: int = 6
    min_cluster_voxels: int = 2
    sample_stride_px: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        positive = (
            "max_range_m",
            "plane_threshold_m",
            "voxel_leaf_m",
            "wall_threshold_m",
            "wall_link_distance_m",
            "wall_link_along_m",
            "cluster_distance_m",
            "object_max_size_m",
            "object_max_plane_distance_m",
            "ransac_iterations",
            "ransac_max_points",
            "max_plane_attempts",
        )
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                msg = f"Expected segmentation parameter `{name}` > 0, but got {value!r}"
                raise SegmentationError(msg)
        non_negative = (
            "min_plane_points",
            "object_min_plane_distance_m",
            "wall_min_diagonal_m",
            "wall_angle_tolerance_rad",
            "parallel_tolerance_rad",
            "wall_distance_m",
            "object_min_size_m",
            "border_px",
            "border_range_m",
            "max_walls",
            "max_wall_attempts",
            "min_cluster_voxels",
            "sample_stride_px",
        )
        for name in non_negative:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                msg = f"Expected segmentation parameter `{name}` >= 0, but got {value!r}"
                raise SegmentationError(msg)
        for name in ("plane_cos_threshold", "up_cos_threshold"):
            value = getattr(self, name)
            if not 0.0 < value <= 1.0:
                msg = f"Expected {name} in (0, 1], but got {value!r}"
                raise SegmentationError(msg)
        if self.object_min_size_m >= self.object_max_size_m:
            msg = (
                "Expected object_min_size_m < object_max_size_m, but got "
                f"{self.object_min_size_m} >= {self.object_max_size_m}"
            )
            raise SegmentationError(msg)
        if self.major_plane not in MAJOR_PLANE_CHOICES:
            msg = f"Expected major_plane in {MAJOR_PLANE_CHOICES}, but got {self.major_plane!r}"
            raise SegmentationError(msg)
        if self.support_planes not in SUPPORT_PLANE_CHOICES:
            msg = (
                f"Expected support_planes in {SUPPORT_PLANE_CHOICES}, but got"
                f" {self.support_planes!r}"
            )
            raise SegmentationError(msg)
        up = tuple(float(v) for v in self.up_camera)
        if len(up) != 3 or not all(math.isfinite(v) for v in up) or math.hypot(*up) == 0.0:
            msg = f"Expected up_camera to be a non-zero 3-vector, but got {self.up_camera!r}"
            raise SegmentationError(msg)
        object.__setattr__(self, "up_camera", up)

    @classmethod
    def profile(cls, name: str) -> SegmentationParams:
        """The parameters of profile ``name`` (``floor`` or ``tabletop``)."""
        try:
            return PROFILES[name]
        except KeyError:
            msg = f"Expected a segmentation profile in {sorted(PROFILES)}, but got {name!r}"
            raise SegmentationError(msg) from None

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> SegmentationParams:
        """Parameters from a mapping of field names (e.g. a TOML table)."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            msg = f"Expected segmentation parameters among the fields, but got unknown {unknown}"
            raise SegmentationError(msg)
        kwargs = dict(values)
        if "up_camera" in kwargs:
            kwargs["up_camera"] = tuple(kwargs["up_camera"])
        return cls(**kwargs)

    def plane_points_for(self, pixels: int) -> int:
        """``min_plane_points`` scaled to an image of ``pixels`` pixels."""
        return math.ceil(self.min_plane_points * pixels / REFERENCE_PIXELS)


def _load_profiles() -> Mapping[str, SegmentationParams]:
    text = resources.files("rliac_data.segmentation").joinpath("profiles.toml").read_text("utf-8")
    table = tomllib.loads(text)
    return MappingProxyType(
        {name: SegmentationParams.from_mapping(values) for name, values in table.items()}
    )


#: Named parameter profiles, from ``profiles.toml``.
PROFILES: Mapping[str, SegmentationParams] = _load_profiles()

__all__ = ["PROFILES", "REFERENCE_PIXELS", "SUPPORT_PLANE_CHOICES", "SegmentationParams"]
