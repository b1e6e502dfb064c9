"""The major plane (floor or tabletop): RANSAC detection and tracking across frames.

Planes are in the camera optical frame (m): ``height(p) = normal . p + offset_m``
with a unit normal oriented so that the camera (the origin) is on the positive
side, i.e. heights are positive above the plane when the camera is above it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rliac_data.segmentation.params import SegmentationParams

#: Warnings of the plane stage (fixed text, so that they can be counted).
WARN_NO_PLANE = "no major plane found"
WARN_PLANE_LOST = "tracked major plane lost, re-detecting"


@dataclass(frozen=True)
class Plane:
    """A plane in the camera optical frame.

    Attributes:
        normal: unit normal (x, y, z), pointing to the camera's side.
        offset_m: signed height of the camera above the plane (m), >= 0.
    """

    normal: tuple[float, float, float]
    offset_m: float

    @classmethod
    def from_coefficients(cls, a: float, b: float, c: float, d: float) -> Plane:
        """The plane ``a x + b y + c z + d = 0``, normalised and oriented to the camera."""
        n = np.array([a, b, c], dtype=np.float64)
        norm = float(np.linalg.norm(n))
        n, d = n / norm, float(d) / norm
        if d < 0:
            n, d = -n, -d
        return cls((float(n[0]), float(n[1]), float(n[2])), d)

    @property
    def normal_array(self) -> np.ndarray:
        """The unit normal as a float64 array."""
        return np.asarray(self.normal, dtype=np.float64)

    @property
    def coefficients(self) -> tuple[float, float, float, float]:
        """(a, b, c, d) with ``a x + b y + c z + d = 0`` in the camera frame (m)."""
        return (*self.normal, self.offset_m)

    def heights(self, points: np.ndarray) -> np.ndarray:
        """Signed distances (m) of Nx3 camera-frame points, positive on the camera side."""
        n = self.normal_array.astype(points.dtype)
        return points @ n + points.dtype.type(self.offset_m)

    def cos_to(self, direction: np.ndarray) -> float:
        """Signed cosine between the normal and ``direction``."""
        d = np.asarray(direction, dtype=np.float64)
        return float(self.normal_array @ d / np.linalg.norm(d))


def fit_plane(points: np.ndarray) -> Plane | None:
    """Least-squares plane through Nx3 points (m), or None for fewer than 3."""
    if points.shape[0] < 3:
        return None
    p = np.asarray(points, dtype=np.float64)
    centre = p.mean(axis=0)
    _, _, vt = np.linalg.svd(p - centre, full_matrices=False)
    n = vt[-1]
    return Plane.from_coefficients(n[0], n[1], n[2], -float(n @ centre))


def ransac_plane(
    points: np.ndarray, threshold_m: float, iterations: int, seed: int
) -> tuple[Plane, np.ndarray] | None:
    """The largest plane of Nx3 points by RANSAC, and its inlier indices.

    ``iterations`` triples are drawn with a seeded generator and scored
    together (one matrix of point-to-plane distances). Open3D's
    ``segment_plane`` was the first choice, but with 0.20 the same input and
    ``open3d.utility.random.seed`` gave different planes from run to run,
    and masks must be reproducible.
    """
    n = points.shape[0]
    if n < 3:
        return None
    pts = np.asarray(points, dtype=np.float64)
    rng = np.random.default_rng(seed)
    triples = pts[rng.integers(0, n, size=(iterations, 3))]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    length = np.linalg.norm(normals, axis=1)
    ok = length > 1e-12
    if not bool(ok.any()):
        return None
    normals = normals[ok] / length[ok, None]
    offsets = -np.einsum("ij,ij->i", normals, triples[ok, 0])
    # (N x K) distances in float32: 4000 points x 200 planes is 3 MB
    dist = np.abs(
        pts.astype(np.float32) @ normals.T.astype(np.float32) + offsets.astype(np.float32)
    )
    counts = np.count_nonzero(dist < np.float32(threshold_m), axis=0)
    best = int(np.argmax(counts))  # ties: the first drawn
    idx = np.flatnonzero(dist[:, best] < np.float32(threshold_m))
    if idx.shape[0] < 3:
        return None
    a, b, c = normals[best]
    return Plane.from_coefficients(a, b, c, offsets[best]), idx


def refine_plane(plane: Plane, points: np.ndarray, threshold_m: float, rounds: int = 2) -> Plane:
    """Refit ``plane`` by least squares on its inliers among Nx3 points, ``rounds`` times."""
    for _ in range(rounds):
        inliers = points[np.abs(plane.heights(points)) < threshold_m]
        fitted = fit_plane(inliers)
        if fitted is None:
            break
        plane = fitted
    return plane


class PlaneTracker:
    """Finds the major plane of each frame, keeping the plane of the sequence.

    A frame first tries the previous plane: it is kept when the surfaces
    parallel to it still give enough inliers, refined on them, and its normal
    stayed within ``plane_cos_threshold`` of the previous one. Otherwise it is
    re-detected on those parallel surfaces, then, as on the first frame, the
    largest RANSAC planes are tried in turn: the first whose normal is within
    the threshold of the reference direction (the previous normal, or the
    expected up direction with ``up_cos_threshold`` on the first frame) and
    that has enough inliers becomes the major plane (``major_plane =
    "largest"``); with ``"highest"`` the parallel surface nearest the camera
    is taken. Walls are perpendicular to both references, so the tracker never
    jumps to a wall.
    """

    def __init__(self, params: SegmentationParams) -> None:
        self.params = params
        self.plane_: Plane | None = None

    def reset(self) -> None:
        """Forget the tracked plane (start of a new sequence)."""
        self.plane_ = None

    def update(
        self,
        sample: np.ndarray,
        points: np.ndarray,
        min_points: int,
        up_camera: np.ndarray,
        surface: tuple[np.ndarray, np.ndarray, int] | None = None,
    ) -> tuple[Plane | None, list[str]]:
        """The major plane of one frame.

        Args:
            sample: Mx3 voxel centroids of the frame (m, camera frame) for RANSAC.
            points: Nx3 points of every valid pixel (m, camera frame) to count inliers.
            min_points: inlier pixels the plane needs.
            up_camera: expected up direction in the camera frame (first detection).
            surface: (points, unit normals, pixels each stands for) on a pixel
                grid, used by ``major_plane = "highest"`` to find horizontal
                surfaces above the largest plane.

        Returns:
            The plane (or None) and the warnings of this frame.
        """
        warnings: list[str] = []
        previous = self.plane_
        cos_track = self.params.plane_cos_threshold
        if previous is not None:
            tracked = self._track(previous, sample, points, min_points, surface)
            if tracked is not None:
                if self.params.major_plane == "highest" and surface is not None:
                    # the camera may have moved so that a higher surface (the
                    # table above a chair seat) is in view again
                    tracked = self._highest_parallel(
                        tracked, surface, min_points, previous.normal_array, cos_track
                    )
                self.plane_ = tracked
                return tracked, warnings
            warnings.append(WARN_PLANE_LOST)
            reference, cos_min = previous.normal_array, cos_track
            found = None if surface is None else self._redetect(reference, min_points, surface)
            if found is not None:
                self.plane_ = found
                return found, warnings
        else:
            reference = np.asarray(up_camera, dtype=np.float64)
            cos_min = self.params.up_cos_threshold
        found = self._detect(sample, points, min_points, reference, surface, cos_min)
        if found is None:
            warnings.append(WARN_NO_PLANE)
            return None, warnings
        self.plane_ = found
        return found, warnings

    def _track(
        self,
        previous: Plane,
        sample: np.ndarray,
        points: np.ndarray,
        min_points: int,
        surface: tuple[np.ndarray, np.ndarray, int] | None,
    ) -> Plane | None:
        """``previous`` refined on this frame, or None when it no longer fits.

        With surface normals, only points whose surface is parallel to the
        plane support and refine it, so that objects and walls crossing its
        inlier band cannot tilt it. A plane that lost its support is not
        refitted (a least-squares fit on what is left of it would drift).
        """
        p = self.params
        if surface is None:
            tracked = refine_plane(previous, sample, p.plane_threshold_m)
            return (
                tracked
                if self._accept(
                    tracked, previous.normal_array, points, min_points, p.plane_cos_threshold
                )
                else None
            )
        grid_points, normals, weight = surface
        pts = self._flat(grid_points, normals, previous.normal_array)
        if self._support(previous, pts, weight) < max(min_points, 3):
            return None
        tracked = refine_plane(previous, pts, p.plane_threshold_m)
        if tracked.cos_to(previous.normal_array) < p.plane_cos_threshold:
            return None
        return tracked

    def _flat(self, grid_points: np.ndarray, normals: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """Grid points whose surface normal is within the cos threshold of ``normal``."""
        cos = np.abs(normals @ normal.astype(np.float32))
        return grid_points[cos >= self.params.plane_cos_threshold]

    def _support(self, plane: Plane, pts: np.ndarray, weight: int) -> int:
        """Pixels (grid points x ``weight``) within the inlier band of ``plane``."""
        near = np.abs(plane.heights(pts)) < self.params.plane_threshold_m
        return int(np.count_nonzero(near)) * weight

    def _redetect(
        self,
        reference: np.ndarray,
        min_points: int,
        surface: tuple[np.ndarray, np.ndarray, int],
    ) -> Plane | None:
        """RANSAC on the surfaces parallel to the lost plane (never a wall)."""
        p = self.params
        grid_points, normals, weight = surface
        pts = self._flat(grid_points, normals, reference)
        found = ransac_plane(pts, p.plane_threshold_m, p.ransac_iterations, p.seed)
        if found is None:
            return None
        plane = refine_plane(found[0], pts, p.plane_threshold_m)
        if plane.cos_to(reference) < p.plane_cos_threshold:
            return None
        if self._support(plane, pts, weight) < max(min_points, 3):
            return None
        if p.major_plane == "highest":
            plane = self._highest_parallel(
                plane, surface, min_points, reference, p.plane_cos_threshold
            )
        return plane

    def _accept(
        self,
        plane: Plane,
        reference: np.ndarray,
        points: np.ndarray,
        min_points: int,
        cos_min: float,
    ) -> bool:
        if plane.cos_to(reference) < cos_min:
            return False
        inliers = int(
            np.count_nonzero(np.abs(plane.heights(points)) < self.params.plane_threshold_m)
        )
        return inliers >= max(min_points, 3)

    def _detect(
        self,
        sample: np.ndarray,
        points: np.ndarray,
        min_points: int,
        reference: np.ndarray,
        surface: tuple[np.ndarray, np.ndarray, int] | None,
        cos_min: float,
    ) -> Plane | None:
        p = self.params
        remaining = sample
        for attempt in range(p.max_plane_attempts):
            found = ransac_plane(
                remaining, p.plane_threshold_m, p.ransac_iterations, p.seed + attempt
            )
            if found is None:
                return None
            plane, inliers = found
            refined = refine_plane(plane, remaining, p.plane_threshold_m)
            if self._accept(refined, reference, points, min_points, cos_min):
                if p.major_plane == "highest" and surface is not None:
                    return self._highest_parallel(refined, surface, min_points, reference, cos_min)
                return refined
            remaining = np.delete(remaining, inliers, axis=0)
        return None

    def _highest_parallel(
        self,
        base: Plane,
        surface: tuple[np.ndarray, np.ndarray, int],
        min_points: int,
        reference: np.ndarray,
        cos_min: float,
    ) -> Plane:
        """The horizontal surface above ``base`` nearest the camera (``base`` if none).

        Only grid points whose surface normal is within ``plane_cos_threshold``
        of ``base``'s count, so slices of walls never make a plane; surfaces
        parallel to ``base`` are peaks of the histogram of their heights.
        """
        p = self.params
        grid_points, normals, weight = surface
        flat = np.abs(normals @ base.normal_array.astype(np.float32)) >= p.plane_cos_threshold
        pts = grid_points[flat]
        heights = base.heights(pts)
        keep = (heights > 2 * p.plane_threshold_m) & (heights < base.offset_m)
        pts, heights = pts[keep], heights[keep]
        best = base
        if pts.shape[0] * weight < min_points:
            return best
        width = 2 * p.plane_threshold_m
        # a real surface refits parallel; a mix of object tops at one height tilts
        parallel = math.cos(p.parallel_tolerance_rad)
        counts, edges = np.histogram(heights, bins=max(1, int(np.ceil(np.ptp(heights) / width))))
        for k in np.flatnonzero(counts * weight >= min_points / 2):
            level = 0.5 * (edges[k] + edges[k + 1])
            plane = refine_plane(
                Plane(base.normal, base.offset_m - float(level)), pts, p.plane_threshold_m
            )
            support = np.count_nonzero(np.abs(plane.heights(pts)) < p.plane_threshold_m) * weight
            if (
                plane.offset_m < best.offset_m
                and support >= min_points
                and plane.cos_to(base.normal_array) >= parallel
                and plane.cos_to(reference) >= cos_min
            ):
                best = plane
        return best


__all__ = [
    "WARN_NO_PLANE",
    "WARN_PLANE_LOST",
    "Plane",
    "PlaneTracker",
    "fit_plane",
    "ransac_plane",
    "refine_plane",
]
