"""The colour camera of the ``lab`` look: from scene radiance to an 8-bit RGB frame.

Steps, in the order light meets a real sensor:

1. auto-exposure: a gain that brings the frame's geometric-mean luminance
   to ``key`` (clipped to 0.05-20), times a slow drift; bright windows in
   view darken everything else, as with a real camera;
2. white balance: per-channel gains that drift slowly (+-3.5 %);
3. glare: what exceeds the white level is blurred (16 px) and added, so
   windows bloom;
4. optics and motion: a Gaussian blur (0.6 px at 640 px) convolved with the
   line the image moves along during the exposure (``exposure_time_s``):
   the camera's rotation and its translation at the median depth, from
   the trajectory at the robot's or the walker's own speed;
5. vignetting: ``1 - vignette r^2`` (r = 1 in the corners);
6. sensor noise: Gaussian with variance ``read_noise^2 + shot_noise x``
   (photon shot noise grows with the signal), from a fixed pattern cut at
   a random offset per frame;
7. tone curve: a soft shoulder from 0.8 of white, then sRGB encoding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_PAD = 32


@dataclass(frozen=True)
class Shot:
    """What changes from frame to frame (camera frame: x right, y down, z forward).

    Attributes:
        exposure: slow auto-exposure drift (1 = none).
        white_balance: per-channel gains (R, G, B).
        angular_velocity: rad/s of the camera.
        linear_velocity: m/s of the camera.
    """

    exposure: float = 1.0
    white_balance: tuple[float, float, float] = (1.0, 1.0, 1.0)
    angular_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    linear_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class SensorModel:
    """Parameters of the colour camera (values of a Kinect 1 RGB camera indoors).

    Attributes:
        exposure_time_s: shutter time (s), the span of the motion blur.
        key: target geometric-mean value of the exposed frame (linear, white = 1).
        read_noise: noise standard deviation in the dark (linear units).
        shot_noise: noise variance per unit of signal.
        vignette: relative fall-off in the corners.
        blur_px: optical blur sigma at 640 px width (px).
        glare: share of the light above white that spreads around it.
    """

    exposure_time_s: float = 1.0 / 30.0
    key: float = 0.2
    read_noise: float = 0.006
    shot_noise: float = 0.0005
    vignette: float = 0.35
    blur_px: float = 0.6
    glare: float = 0.35


def blur_kernel(motion_px: tuple[float, float], sigma_px: float) -> np.ndarray | None:
    """Normalised kernel: a Gaussian of ``sigma_px`` along the segment ``motion_px`` (dx, dy).

    None when the motion is shorter than 0.75 px (a Gaussian blur alone does).
    """
    import cv2

    dx, dy = motion_px
    length = float(np.hypot(dx, dy))
    if length < 0.75:
        return None
    half = int(np.ceil(max(abs(dx), abs(dy)) / 2 + 3 * sigma_px)) + 1
    k = np.zeros((2 * half + 1, 2 * half + 1), np.float32)
    steps = max(2, int(np.ceil(length * 3)))
    for t in (np.arange(steps) + 0.5) / steps - 0.5:  # midpoints: the segment's own spread
        x, y = half + t * dx, half + t * dy
        x0, y0 = int(np.floor(x)), int(np.floor(y))
        fx, fy = x - x0, y - y0
        k[y0, x0] += (1 - fx) * (1 - fy)
        k[y0, x0 + 1] += fx * (1 - fy)
        k[y0 + 1, x0] += (1 - fx) * fy
        k[y0 + 1, x0 + 1] += fx * fy
    if sigma_px > 0:
        k = np.asarray(cv2.GaussianBlur(k, (0, 0), sigma_px), np.float32)
    return (k / k.sum()).astype(np.float32)


def tone_curve(size: int = 4096) -> np.ndarray:
    """uint8 table indexed by ``sqrt(x / 4) * (size - 1)`` for exposed linear x in [0, 4]."""
    s = np.linspace(0.0, 1.0, size)
    x = 4.0 * s * s
    shoulder = np.where(x > 0.8, 0.8 + 0.2 * (1 - np.exp(-(x - 0.8) / 0.2)), x)
    y = np.clip(shoulder, 0, 1)
    srgb = np.where(y <= 0.0031308, 12.92 * y, 1.055 * y ** (1 / 2.4) - 0.055)
    return np.clip(np.round(srgb * 255.0), 0, 255).astype(np.uint8)


class Sensor:
    """Develops radiance images of one size into RGB frames.

    Args:
        model: the camera's parameters.
        width, height: image size (px).
        focal_px: focal length (px), for the motion blur.
        seed: seed of the fixed noise pattern.
    """

    def __init__(
        self, model: SensorModel, width: int, height: int, focal_px: float, seed: list[int]
    ) -> None:
        self.model = model
        self.width, self.height = width, height
        self.focal_px = focal_px
        yy, xx = np.mgrid[0:height, 0:width].astype(np.float32)
        r2 = ((xx - (width - 1) / 2) ** 2 + (yy - (height - 1) / 2) ** 2) / (
            ((width - 1) / 2) ** 2 + ((height - 1) / 2) ** 2
        )
        self._vignette = (1.0 - model.vignette * r2).astype(np.float32)
        rng = np.random.default_rng([*seed, 13])
        self._noise = rng.standard_normal((height + _PAD, width + _PAD, 3), np.float32)
        self._lut = tone_curve()
        self.sigma_px = model.blur_px * width / 640.0

    def motion_px(self, shot: Shot, depth_m: float) -> tuple[float, float]:
        """Image motion (px) during the exposure at the image centre, for a scene at ``depth_m``."""
        wx, wy, _ = shot.angular_velocity
        vx, vy, _ = shot.linear_velocity
        t, f = self.model.exposure_time_s, self.focal_px
        z = max(depth_m, 0.3)
        return (f * (-wy - vx / z) * t, f * (wx - vy / z) * t)

    def develop(
        self, radiance: np.ndarray, shot: Shot, depth_m: float, rng: np.random.Generator
    ) -> np.ndarray:
        """HxWx3 uint8 RGB from HxWx3 float32 linear radiance (modified in place).

        Args:
            radiance: scene radiance (a white surface under a lamp is about 1).
            shot: this frame's exposure drift, white balance and camera motion.
            depth_m: median depth of the frame (m), for the motion blur of translation.
            rng: this frame's generator (noise offsets).
        """
        import cv2

        m = self.model
        h, w = self.height, self.width
        lum = radiance[::8, ::8].mean(axis=2)
        mean_log = float(np.log(lum + 1e-3).mean())
        gain = float(np.clip(m.key / np.exp(mean_log), 0.05, 20.0)) * shot.exposure
        x: np.ndarray = radiance
        x *= np.asarray(shot.white_balance, np.float32) * np.float32(gain)
        over = float(x.max())
        if over > 1.0 and m.glare > 0:
            small = cv2.resize(x, (max(1, w // 4), max(1, h // 4)), interpolation=cv2.INTER_AREA)
            np.maximum(small - 1.0, 0.0, out=small)
            small = cv2.GaussianBlur(small, (0, 0), 4.0 * w / 640)
            x += np.float32(m.glare) * cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)
        kernel = blur_kernel(self.motion_px(shot, depth_m), self.sigma_px)
        if kernel is None:
            x = np.asarray(cv2.GaussianBlur(x, (0, 0), self.sigma_px), np.float32)
        else:
            x = np.asarray(cv2.filter2D(x, -1, kernel, borderType=cv2.BORDER_REFLECT), np.float32)
        x *= self._vignette[..., None]
        oy, ox = rng.integers(0, _PAD, 2)
        sigma: np.ndarray = np.maximum(x, np.float32(0.0))
        sigma *= np.float32(m.shot_noise)
        sigma += np.float32(m.read_noise**2)
        np.sqrt(sigma, out=sigma)
        sigma *= self._noise[oy : oy + h, ox : ox + w]
        x += sigma
        np.clip(x, 0.0, 4.0, out=x)
        x *= np.float32(0.25)
        np.sqrt(x, out=x)
        x *= np.float32(len(self._lut) - 1)
        return np.take(self._lut, x.astype(np.int32))


__all__ = ["Sensor", "SensorModel", "Shot", "blur_kernel", "tone_curve"]
