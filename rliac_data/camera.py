"""Pinhole camera model (intrinsics in pixels) shared by every layer."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rliac_data.errors import DatasetError

#: Kinect 1 (openni default) colour intrinsics for 640x480, in pixels.
KINECT_FX = 525.0
KINECT_FY = 525.0
KINECT_CX = 319.5
KINECT_CY = 239.5


@dataclass(frozen=True)
class Camera:
    """Intrinsics of a pinhole camera.

    Attributes:
        width: image width (px).
        height: image height (px).
        fx, fy: focal lengths (px).
        cx, cy: principal point (px), pixel centres at integer coordinates.
        distortion: plumb_bob coefficients (k1, k2, t1, t2, k3); depth
            registered to rgb is assumed undistorted.
        frame_id: tf frame of the optical frame (z forward, x right, y down).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
    frame_id: str = "camera_rgb_optical_frame"
    distortion_model: str = field(default="plumb_bob")

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            msg = f"Expected a positive image size, but got {self.width}x{self.height}"
            raise DatasetError(msg)
        if self.fx <= 0 or self.fy <= 0:
            msg = f"Expected positive focal lengths, but got fx={self.fx}, fy={self.fy}"
            raise DatasetError(msg)

    @classmethod
    def kinect(cls, width: int = 640, height: int = 480) -> Camera:
        """Kinect 1 intrinsics for ``width`` x ``height`` pixels (see :meth:`for_image`).

        The Kinect's horizontal field of view with square pixels: for a 4:3
        image the Kinect's own intrinsics scaled, for any other shape one
        focal length ``525 * width / 640`` px and the principal point at the
        image centre (``960x1080`` gives fx = fy = 787.5 px).
        """
        kinect = cls(width=640, height=480, fx=KINECT_FX, fy=KINECT_FY, cx=KINECT_CX, cy=KINECT_CY)
        return kinect.for_image(width, height)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the intrinsics (px); :meth:`from_dict` inverts it."""
        return {
            "width": self.width,
            "height": self.height,
            "fx": self.fx,
            "fy": self.fy,
            "cx": self.cx,
            "cy": self.cy,
            "distortion": list(self.distortion),
            "frame_id": self.frame_id,
            "distortion_model": self.distortion_model,
        }

    @classmethod
    def from_dict(cls, obj: Mapping[str, Any]) -> Camera:
        """The camera of a :meth:`to_dict` dict (missing optional keys take defaults)."""
        return cls(
            width=int(obj["width"]),
            height=int(obj["height"]),
            fx=float(obj["fx"]),
            fy=float(obj["fy"]),
            cx=float(obj["cx"]),
            cy=float(obj["cy"]),
            distortion=tuple(float(d) for d in obj.get("distortion", (0.0,) * 5)),
            frame_id=str(obj.get("frame_id", "camera_rgb_optical_frame")),
            distortion_model=str(obj.get("distortion_model", "plumb_bob")),
        )

    @property
    def k(self) -> np.ndarray:
        """3x3 intrinsic matrix (px)."""
        return np.array(
            [[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]], dtype=np.float64
        )

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return self.width, self.height

    def scaled(self, width: int, height: int) -> Camera:
        """The same camera for an image resized to ``width`` x ``height`` pixels."""
        sx, sy = width / self.width, height / self.height
        return Camera(
            width=width,
            height=height,
            fx=self.fx * sx,
            fy=self.fy * sy,
            cx=(self.cx + 0.5) * sx - 0.5,
            cy=(self.cy + 0.5) * sy - 0.5,
            distortion=self.distortion,
            frame_id=self.frame_id,
            distortion_model=self.distortion_model,
        )

    def for_image(self, width: int, height: int) -> Camera:
        """This camera for images of ``width`` x ``height`` pixels, without calibration.

        Of the same aspect ratio: :meth:`scaled` (a resize). Of another one
        (a crop, another sensor mode: which one is unknown) the horizontal
        field of view is kept and the pixel aspect too: fx and fy both scale
        with the width, and the principal point keeps its relative position
        (the centre stays the centre). Scaling each axis on its own would
        give anisotropic pixels (fx 787.5, fy 1181.25 for a Kinect at 960x1080).
        """
        if (width, height) == self.size:
            return self
        if width * self.height == height * self.width:
            return self.scaled(width, height)
        s = width / self.width
        return Camera(
            width=width,
            height=height,
            fx=self.fx * s,
            fy=self.fy * s,
            cx=(self.cx + 0.5) * width / self.width - 0.5,
            cy=(self.cy + 0.5) * height / self.height - 0.5,
            distortion=self.distortion,
            frame_id=self.frame_id,
            distortion_model=self.distortion_model,
        )

    def backproject(self, depth_m: np.ndarray) -> np.ndarray:
        """Points in the camera optical frame (m) for every pixel.

        Args:
            depth_m: HxW depth along the optical axis (m); 0 or NaN = none.

        Returns:
            HxWx3 float array of (x, y, z) in metres, camera optical frame.
        """
        h, w = depth_m.shape
        if (w, h) != self.size:
            msg = f"Expected depth of {self.width}x{self.height}, but got {w}x{h}"
            raise DatasetError(msg)
        u = (np.arange(w, dtype=np.float64) - self.cx) / self.fx
        v = (np.arange(h, dtype=np.float64) - self.cy) / self.fy
        z = depth_m.astype(np.float64)
        return np.stack([z * u[None, :], z * v[:, None], z], axis=-1)

    def project(self, points_camera_m: np.ndarray) -> np.ndarray:
        """Pixel coordinates (u, v) of Nx3 points in the optical frame (m)."""
        p = np.asarray(points_camera_m, dtype=np.float64)
        z = p[:, 2]
        return np.stack([self.fx * p[:, 0] / z + self.cx, self.fy * p[:, 1] / z + self.cy], axis=1)


__all__ = ["Camera"]
