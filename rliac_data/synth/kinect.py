"""A Kinect 1 depth model applied to exact ray depth.

Steps, in the sensor's own terms: structured light measures disparity
``d = f B / z`` (f = 580 px, B = 7.5 cm), so Gaussian disparity noise of
``sigma_d`` px gives a depth error ``sigma_z = z^2 sigma_d / (f B)`` that grows
with z squared; disparity is quantised to 1/8 px; depth is reported in
whole millimetres inside the valid range 0.5-4.5 m, 0 elsewhere. No reading
where the surface is seen at a grazing angle, where the projector (7.5 cm to
the right of the camera) does not light it (the shadow band left of every
foreground object, as wide as the disparity difference), on the far side
of depth jumps (mixed pixels), nor on black / reflective materials.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Valid range of the sensor (m).
MIN_DEPTH_M = 0.5
MAX_DEPTH_M = 4.5


@dataclass(frozen=True)
class KinectModel:
    """Parameters of the depth model.

    Attributes:
        focal_px: IR focal length at the native 640 px width (px).
        baseline_m: projector-camera baseline (m).
        disparity_sigma_px: disparity noise (px).
        subpixel: disparity quantisation steps per pixel.
        min_cos_incidence: cosine between ray and normal below which no reading.
        edge_jump_m: depth jump (m, plus 2% of depth) whose far side loses its edge pixels.
        edge_px: width of that band at 640 px (px).
        shadow_tolerance_px: margin (px) of the projector shadow test.
    """

    focal_px: float = 580.0
    baseline_m: float = 0.075
    disparity_sigma_px: float = 0.07
    subpixel: int = 8
    min_cos_incidence: float = 0.17
    edge_jump_m: float = 0.08
    edge_px: int = 1
    shadow_tolerance_px: float = 0.25

    def sigma_m(self, z_m: np.ndarray) -> np.ndarray:
        """Depth noise standard deviation (m) at depth ``z_m``."""
        return z_m * z_m * (self.disparity_sigma_px / (self.focal_px * self.baseline_m))

    def apply(
        self,
        z_m: np.ndarray,
        cos_incidence: np.ndarray,
        no_depth: np.ndarray,
        noise: np.ndarray,
        image_focal_px: float | None = None,
    ) -> np.ndarray:
        """Measured depth (HxW uint16 mm, 0 = no reading).

        Args:
            z_m: HxW float32 exact depth along the optical axis (m), 0 = no hit.
            cos_incidence: HxW |cos| of the angle between ray and surface normal.
            no_depth: HxW bool, surfaces that return nothing.
            noise: HxW float32 standard normal deviates for this frame.
            image_focal_px: focal length of this image (px), for the shadow
                geometry; default ``focal_px`` scaled to the image width.
        """
        fb = np.float32(self.focal_px * self.baseline_m)
        valid = (z_m >= MIN_DEPTH_M) & (z_m <= MAX_DEPTH_M)
        valid &= cos_incidence >= self.min_cos_incidence
        valid &= ~no_depth
        width = z_m.shape[1]
        valid &= ~self.projector_shadow(z_m, image_focal_px or self.focal_px * width / 640)
        band = max(1, round(self.edge_px * width / 640))
        import cv2

        far = np.where(z_m > 0, z_m, np.float32(1e3)).astype(np.float32)
        near = cv2.erode(far, np.ones((2 * band + 1, 2 * band + 1), np.uint8))
        valid &= far - near <= self.edge_jump_m + 0.02 * far
        safe = np.where(valid, z_m, np.float32(1.0))
        disparity = fb / safe
        disparity += noise * np.float32(self.disparity_sigma_px)
        disparity = np.maximum(np.round(disparity * self.subpixel), 1.0) / self.subpixel
        depth_mm = np.round(fb / disparity * 1000.0)
        depth_mm[~valid] = 0
        valid_mm = (depth_mm >= MIN_DEPTH_M * 1000) & (depth_mm <= MAX_DEPTH_M * 1000)
        return np.where(valid_mm, depth_mm, 0).astype(np.uint16)

    def projector_shadow(self, z_m: np.ndarray, image_focal_px: float) -> np.ndarray:
        """HxW bool: pixels the projector does not light.

        The projector sits ``baseline_m`` to the right (+x) of the camera, so a
        point seen at column u reaches the projector at ``u - d`` with
        ``d = f B / z`` (px). It is occluded when a pixel u' > u of the same
        row has ``u' - d(u') <= u - d(u)``: ``max_{u' > u} (d(u') - u') > d(u) - u``.
        """
        h, w = z_m.shape
        hit = z_m > 0
        d = np.where(hit, np.float32(image_focal_px * self.baseline_m) / np.where(hit, z_m, 1), 0)
        g = (d - np.arange(w, dtype=np.float32)).astype(np.float32)
        right = np.full((h, w), -np.inf, dtype=np.float32)
        right[:, :-1] = np.maximum.accumulate(g[:, :0:-1], axis=1)[:, ::-1]
        return hit & (right > g + np.float32(self.shadow_tolerance_px))


__all__ = ["MAX_DEPTH_M", "MIN_DEPTH_M", "KinectModel"]
