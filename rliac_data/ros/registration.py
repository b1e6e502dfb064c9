"""Depth registered to the colour camera: reprojection with a z-buffer, then a small hole fill.

An RGB-D camera whose depth comes from its own optical frame (RealSense's
``camera_depth_optical_frame``, an Azure Kinect's ``depth_camera_link``, an
Orbbec's or OAK-D's stereo pair) sees the scene from a few centimetres beside
the colour camera, through other intrinsics. :class:`DepthRegistration`
moves each depth pixel into the colour image: undistort the depth image
(nearest neighbour, so no depth is blended across an edge) when its
distortion is not zero, then OpenCV's ``registerDepth`` (contrib ``rgbd``;
top-level ``cv2.registerDepth`` in OpenCV 5) back-projects every depth pixel
with the depth intrinsics, moves the point by ``T_colour_depth``, projects it
with the colour intrinsics and distortion and keeps the nearest point per
colour pixel (a z-buffer, so a background point never shows through a
foreground one). What it leaves empty is of two kinds:

- holes of the change of resolution: where the colour camera samples the
  scene more finely than the depth camera, a surface misses some colour
  rows or columns. :func:`fill_resampling_holes` fills a hole pixel
  that has values on both sides along a row, a column or a diagonal within
  ``max_gap`` px, all within ``tolerance`` of each other (one surface), with
  their mean;
- occlusion shadows: colour pixels whose surface the depth camera did not see
  (beside a foreground edge). Their neighbours lie on one side only, or on
  two surfaces that disagree, so they stay 0: no foreground depth is smeared
  onto the background.

Units: depth in mm (uint16, 0 = no reading), intrinsics in px, transforms in
metres, ``T_colour_depth`` maps points of the depth optical frame into the
colour optical frame (``p_colour = T_colour_depth @ p_depth``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rliac_data.camera import Camera
from rliac_data.errors import ConversionError
from rliac_data.ros.tf import normalize_frame

#: Topic name parts of depth a driver already registered to colour.
REGISTERED_TOPIC_MARKS = ("_registered", "aligned_depth_to_color", "depth_to_rgb")
#: Distortion models OpenCV's pinhole model reads (their coefficients in OpenCV's order).
OPENCV_MODELS = ("plumb_bob", "rational_polynomial", "")
#: Largest relative spread (max / min - 1) of the depths a hole is filled from.
FILL_TOLERANCE = 0.03


def registered_topic(topic: str) -> bool:
    """Whether ``topic`` names depth its driver registered to colour (``depth_registered``, ...)."""
    return any(mark in topic for mark in REGISTERED_TOPIC_MARKS)


def same_intrinsics(a: Camera, b: Camera, *, tol_px: float = 1e-3) -> bool:
    """Whether two cameras have one image size, focal lengths, principal point and distortion."""
    if a.size != b.size:
        return False
    ka = np.array([a.fx, a.fy, a.cx, a.cy])
    kb = np.array([b.fx, b.fy, b.cx, b.cy])
    if not np.allclose(ka, kb, rtol=0.0, atol=tol_px):
        return False
    return np.allclose(_coefficients(a), _coefficients(b), atol=1e-9)


def _coefficients(camera: Camera) -> np.ndarray:
    """The camera's distortion as OpenCV's 5, 8, 12 or 14 coefficients (zeros when none)."""
    d = np.asarray(camera.distortion, dtype=np.float64).reshape(-1)
    for n in (5, 8, 12, 14):
        if d.size <= n:
            return np.concatenate([d, np.zeros(n - d.size)])
    return d[:14]


def _register_function() -> Any:
    """OpenCV's registerDepth: ``cv2.registerDepth`` (OpenCV 5) or ``cv2.rgbd.registerDepth``."""
    import cv2

    found = getattr(cv2, "registerDepth", None)
    if found is None:
        found = getattr(getattr(cv2, "rgbd", None), "registerDepth", None)
    if found is None:
        from rliac_data.opencv import REINSTALL

        msg = (
            f"OpenCV {cv2.__version__} has no registerDepth (the contrib rgbd module); "
            f"registering depth to colour needs opencv-contrib-python-headless: {REINSTALL}"
        )
        raise ConversionError(msg)
    return found


@dataclass(frozen=True, eq=False)
class DepthRegistration:
    """How depth of one camera is moved into another (colour) camera.

    Args:
        depth: depth camera intrinsics (px), its optical frame and distortion.
        colour: colour camera intrinsics (px), its optical frame and distortion;
            the registered depth has its image size.
        colour_from_depth: 4x4 ``T_colour_depth`` (m).
        max_gap: widest hole (px) :func:`fill_resampling_holes` fills; None =
            from the ratio of the focal lengths (colour / depth, rounded up, less one, at least 1).

    Raises:
        ConversionError: a distortion model OpenCV's pinhole model does not read.
    """

    depth: Camera
    colour: Camera
    colour_from_depth: np.ndarray
    max_gap: int | None = None
    _maps: tuple[np.ndarray, np.ndarray] | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        for name, cam in (("depth", self.depth), ("colour", self.colour)):
            if cam.distortion_model not in OPENCV_MODELS and np.any(_coefficients(cam)):
                msg = (
                    f"the {name} camera ({cam.frame_id}) has distortion model "
                    f"{cam.distortion_model!r}; registering depth reads plumb_bob or "
                    "rational_polynomial (pass --no-register to keep depth as it is)"
                )
                raise ConversionError(msg)
        t = np.asarray(self.colour_from_depth, dtype=np.float64)
        if t.shape != (4, 4) or not np.all(np.isfinite(t)):
            msg = f"Expected T_colour_depth to be a finite 4x4 matrix, but got shape {t.shape}"
            raise ConversionError(msg)
        object.__setattr__(self, "colour_from_depth", t)
        if np.any(_coefficients(self.depth)):
            import cv2

            k = self.depth.k
            maps = cv2.initUndistortRectifyMap(
                k, _coefficients(self.depth), None, k, self.depth.size, cv2.CV_32FC1
            )
            object.__setattr__(self, "_maps", (maps[0], maps[1]))

    @property
    def baseline_m(self) -> float:
        """Distance (m) between the two optical centres."""
        return float(np.linalg.norm(self.colour_from_depth[:3, 3]))

    @property
    def gap(self) -> int:
        """Widest hole (px) the fill closes (``max_gap`` or from the focal lengths)."""
        if self.max_gap is not None:
            return self.max_gap
        ratio = max(self.colour.fx / self.depth.fx, self.colour.fy / self.depth.fy)
        return max(1, math.ceil(ratio - 1e-9) - 1)

    def undistort(self, depth_mm: np.ndarray) -> np.ndarray:
        """``depth_mm`` as a distortion-free pinhole camera with the same K would see it.

        Nearest-neighbour resampling: a depth is never blended with its neighbour.
        """
        if self._maps is None:
            return depth_mm
        import cv2

        return cv2.remap(depth_mm, self._maps[0], self._maps[1], cv2.INTER_NEAREST)

    def __call__(self, depth_mm: np.ndarray) -> np.ndarray:
        """Depth (uint16 mm, colour image size) of the depth image ``depth_mm`` (uint16 mm).

        Raises:
            ConversionError: ``depth_mm`` does not have the depth camera's size.
        """
        h, w = self.depth.height, self.depth.width
        if depth_mm.shape != (h, w):
            msg = (
                f"depth is {depth_mm.shape[1]}x{depth_mm.shape[0]}, its camera_info says "
                f"{w}x{h}; cannot register it"
            )
            raise ConversionError(msg)
        source = self.undistort(np.ascontiguousarray(depth_mm, dtype=np.uint16))
        cw, ch = self.colour.size
        # OpenCV 5.1's registerDepth writes past an output plane smaller than its input
        # (heap corruption): the plane is at least the depth image's size, then cropped.
        plane = (max(cw, w), max(ch, h))
        out = _register_function()(
            self.depth.k,
            self.colour.k,
            _coefficients(self.colour),
            self.colour_from_depth,
            source,
            plane,
            depthDilation=False,
        )
        out = np.ascontiguousarray(np.asarray(out, dtype=np.uint16)[:ch, :cw])
        return fill_resampling_holes(out, self.gap)

    def describe(self) -> dict[str, str]:
        """The registration as string values (the ``rliac.depth`` metadata record)."""
        return {
            "depth_frame": normalize_frame(self.depth.frame_id),
            "colour_frame": normalize_frame(self.colour.frame_id),
            "depth_camera": json.dumps(self.depth.to_dict()),
            "T_colour_depth": json.dumps(np.round(self.colour_from_depth, 9).tolist()),
            "method": (
                "cv2.registerDepth (z-buffer), depth undistorted first"
                if self._maps is not None
                else "cv2.registerDepth (z-buffer)"
            )
            + f"; holes up to {self.gap} px between agreeing depths filled",
        }


#: (dy, dx) of the four lines through a pixel: row, column and the two diagonals.
_LINES = ((0, 1), (1, 0), (1, 1), (1, -1))


def _side_kernel(dy: int, dx: int, r: int) -> np.ndarray:
    kernel = np.zeros((2 * r + 1, 2 * r + 1), np.uint8)
    for k in range(1, r + 1):
        kernel[r + k * dy, r + k * dx] = 1
    return kernel


def fill_resampling_holes(
    depth_mm: np.ndarray, max_gap: int = 1, *, tolerance: float = FILL_TOLERANCE
) -> np.ndarray:
    """``depth_mm`` (uint16 mm, 0 = none) with the holes a finer resampling leaves filled.

    A 0 pixel is filled when, along its row, its column or a diagonal, both
    sides hold a value within ``max_gap`` px, and every value of its
    ``(2 max_gap + 1)``-square window lies within ``tolerance`` (relative) of
    the smallest: the hole lies inside one surface. It gets the mean of those
    values. So gaps up to ``max_gap`` px wide inside a surface close; beside
    an occlusion edge (values on one side only, or on two surfaces) and in a
    band wider than ``2 max_gap - 1`` px nothing is filled.
    """
    import cv2

    if max_gap < 1:
        return depth_mm
    r = int(max_gap)
    valid = depth_mm > 0
    if valid.all() or not valid.any():
        return depth_mm
    v8 = valid.astype(np.uint8)
    two_sided = np.zeros(depth_mm.shape, dtype=bool)
    for dy, dx in _LINES:
        a = cv2.dilate(v8, _side_kernel(dy, dx, r))
        b = cv2.dilate(v8, _side_kernel(-dy, -dx, r))
        two_sided |= (a > 0) & (b > 0)
    holes = ~valid & two_sided
    if not holes.any():
        return depth_mm
    square = np.ones((2 * r + 1, 2 * r + 1), np.uint8)
    d = depth_mm.astype(np.float32)
    lo = np.minimum(cv2.erode(np.where(valid, d, np.float32(65536.0)), square), 65536.0)
    hi = cv2.dilate(d, square)
    holes &= hi <= lo * np.float32(1.0 + tolerance)
    total = cv2.boxFilter(d, -1, (2 * r + 1, 2 * r + 1), normalize=False)
    count = cv2.boxFilter(v8.astype(np.float32), -1, (2 * r + 1, 2 * r + 1), normalize=False)
    out = depth_mm.copy()
    out[holes] = np.rint(total[holes] / count[holes]).astype(np.uint16)
    return out


__all__ = [
    "FILL_TOLERANCE",
    "OPENCV_MODELS",
    "REGISTERED_TOPIC_MARKS",
    "DepthRegistration",
    "fill_resampling_holes",
    "registered_topic",
    "same_intrinsics",
]
