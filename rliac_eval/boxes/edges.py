"""Edge maps for EdgeBoxes: magnitude, orientation and non-maximum suppression.

EdgeBoxes (Zitnick & Dollar, ECCV 2014) scores boxes from *thin* edges with
their orientation. The edge magnitude comes from one of these sources:

- ``sed``: Dollar and Zitnick's structured-edge forest, only from a model file
  the user gives (``model.yml.gz``: under a non-commercial licence, it can be
  neither shipped nor downloaded);
- ``gradient``: the fallback of Dollar's own toolbox (``edgeBoxes.m``): the
  colour gradient magnitude of the image smoothed by a triangle filter of
  radius 4, the largest over the three channels, scaled by its maximum;
- ``rgbd``: the largest of that and the relative depth jumps between
  neighbouring pixels (:func:`depth_jump_edges`), so that objects in front of
  a similar-coloured background still have edges;
- ``canny``: OpenCV's Canny edges (0 or 1).

Orientation and NMS come from OpenCV itself:
``StructuredEdgeDetection.computeOrientation`` (second derivatives of the map
smoothed with radius ``orientation_radius``) and ``edgesNms`` (radius 2, as
Dollar's ``edgeBoxesImg``). Without a model these need no forest: the object
is built from a file holding only the ``options:`` block, written at run time,
and ``detectEdges`` is never called on it.
"""

from __future__ import annotations

import functools
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_data.frame import Frame
from rliac_data.opencv import contrib

#: Edge sources, in --help order.
EDGE_SOURCES = ("gradient", "rgbd", "canny", "sed")

#: Dollar's forest options (edgesTrain.m defaults, as in OpenCV's model.yml.gz); only
#: ``gradientNormalizationRadius`` matters to computeOrientation, and numberOfTrees
#: must not be 0 (the loader divides by it).
_OPTIONS = {
    "stride": 2,
    "shrinkNumber": 2,
    "patchSize": 32,
    "patchInnerSize": 16,
    "numberOfGradientOrientations": 4,
    "gradientSmoothingRadius": 0,
    "regFeatureSmoothingRadius": 2,
    "ssFeatureSmoothingRadius": 8,
    "gradientNormalizationRadius": 4,
    "selfsimilarityGridSize": 5,
    "numberOfTrees": 1,
    "numberOfTreesToEvaluate": 1,
}


def triangle_kernel(radius: int) -> np.ndarray:
    """The 1-D triangle filter of Dollar's ``convTri`` for an integer radius (sums to 1)."""
    ramp = np.arange(1, radius + 2, dtype=np.float32)
    kernel = np.concatenate([ramp, ramp[-2::-1]])
    return kernel / kernel.sum()


def triangle_smooth(image: np.ndarray, radius: int) -> np.ndarray:
    """``image`` (float32, any channels) convolved with the triangle filter (reflected borders)."""
    import cv2

    if radius <= 0:
        return image
    k = triangle_kernel(radius)
    return np.asarray(cv2.sepFilter2D(image, -1, k, k, borderType=cv2.BORDER_REFLECT))


def _gradient_magnitude(image: np.ndarray) -> np.ndarray:
    """Per-channel central-difference gradient magnitude, largest over channels (float32)."""
    import cv2

    gx = cv2.Sobel(image, cv2.CV_32F, 1, 0, ksize=1, borderType=cv2.BORDER_REPLICATE)
    gy = cv2.Sobel(image, cv2.CV_32F, 0, 1, ksize=1, borderType=cv2.BORDER_REPLICATE)
    mag = np.asarray(cv2.magnitude(gx, gy))
    if mag.ndim == 3:
        # Pairwise maxima of channel views: ndarray.max(axis=2) is 25x slower here.
        channels = [mag[:, :, c] for c in range(mag.shape[2])]
        mag = functools.reduce(np.maximum, channels)
    return np.asarray(mag, dtype=np.float32)


def _scaled(edges: np.ndarray) -> np.ndarray:
    top = float(edges.max()) if edges.size else 0.0
    return edges / np.float32(top) if top > 0 else edges


def gradient_edges(rgb: np.ndarray, radius: int = 4) -> np.ndarray:
    """Dollar's fallback edge map: triangle-smoothed colour gradient magnitude / its maximum.

    Args:
        rgb: HxWx3 uint8.
        radius: triangle filter radius (px).

    Returns:
        HxW float32 in [0, 1].
    """
    image = triangle_smooth(rgb.astype(np.float32) * np.float32(1 / 255), radius)
    return _scaled(_gradient_magnitude(image))


def depth_jump_edges(depth_mm: np.ndarray, depth_jump: float = 0.05) -> np.ndarray:
    """Relative depth jumps between neighbouring pixels as edges.

    The jump at a pixel is ``max / min - 1`` of the valid depths of its 3x3
    neighbourhood (depth 0 = no reading is ignored). Jumps under
    ``depth_jump`` (a smooth surface seen at a slant, as a floor, changes by
    well under 5 % a pixel) are no edge; above it the edge grows linearly and
    saturates at twice ``depth_jump``.

    Returns:
        HxW float32 in [0, 1].
    """
    import cv2

    depth = depth_mm.astype(np.float32)
    kernel = np.ones((3, 3), np.uint8)
    far = cv2.dilate(depth, kernel)
    near = cv2.erode(np.where(depth > 0, depth, np.float32(np.inf)), kernel)
    with np.errstate(invalid="ignore", divide="ignore"):
        jump = np.where(np.isfinite(near) & (near > 0), far / near - 1.0, 0.0).astype(np.float32)
    edges = np.minimum(jump / np.float32(2 * depth_jump), np.float32(1.0))
    edges[jump < depth_jump] = 0.0
    return edges


def canny_edges(rgb: np.ndarray, low: float = 50.0, high: float = 150.0) -> np.ndarray:
    """OpenCV Canny edges (L2 gradient) of the grey image as float32 0 / 1."""
    import cv2

    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    return (cv2.Canny(grey, low, high, L2gradient=True) > 0).astype(np.float32)


def _options_text(orientation_radius: int) -> str:
    options = dict(_OPTIONS, gradientNormalizationRadius=int(orientation_radius))
    body = "".join(f"   {k}: {v}\n" for k, v in options.items())
    return "%YAML:1.0\n---\noptions:\n" + body


def options_only_detector(orientation_radius: int = 4) -> Any:
    """A ``StructuredEdgeDetection`` without a forest, for computeOrientation and edgesNms.

    Built from a temporary file holding only the ``options:`` block (removed
    once loaded); calling its ``detectEdges`` would be meaningless.
    """
    ximgproc = contrib("ximgproc", error=EvaluationError)
    fd, name = tempfile.mkstemp(prefix="rliac-sed-options-", suffix=".yml")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(_options_text(orientation_radius))
        return ximgproc.createStructuredEdgeDetection(name)
    finally:
        Path(name).unlink(missing_ok=True)


def forest_detector(model: str | os.PathLike[str]) -> Any:
    """A ``StructuredEdgeDetection`` loaded from a user's model file (``model.yml.gz``).

    Raises:
        EvaluationError: a missing or unreadable file, or one that is not a
            structured-edge forest (checked before OpenCV divides by its tree count).
    """
    import cv2

    ximgproc = contrib("ximgproc", error=EvaluationError)
    path = Path(model)
    if not path.is_file():
        msg = f"--sed-model {path}: no such file (the structured-edge model.yml.gz)"
        raise EvaluationError(msg)
    try:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
        opened = fs.isOpened()
        trees = fs.getNode("options").getNode("numberOfTrees").real() if opened else 0
        has_nodes = opened and not fs.getNode("childs").empty()
        fs.release()
    except (cv2.error, SystemError) as err:  # the binding wraps parse errors in SystemError
        cause = err.__cause__ if isinstance(err, SystemError) else err
        text = getattr(cause, "msg", str(cause)).strip()
        msg = f"--sed-model {path}: not a readable OpenCV model file ({text})"
        raise EvaluationError(msg) from err
    if not opened or trees < 1 or not has_nodes:
        msg = (
            f"--sed-model {path}: not a structured-edge forest (no options.numberOfTrees or childs)"
        )
        raise EvaluationError(msg)
    try:
        return ximgproc.createStructuredEdgeDetection(str(path))
    except cv2.error as err:
        msg = f"--sed-model {path}: OpenCV could not load it ({err.msg.strip()})"
        raise EvaluationError(msg) from err


@dataclass(frozen=True)
class EdgeSettings:
    """How the edge map of a frame is made (every field is part of the proposal cache key).

    Attributes:
        source: ``gradient``, ``rgbd``, ``canny`` or ``sed``.
        sed_model: the structured-edge model file (``sed`` only).
        smoothing_radius: triangle radius of the gradient (px).
        orientation_radius: triangle radius of computeOrientation (px).
        nms_radius: edgesNms suppression radius (px).
        boundary_radius: edgesNms image-boundary suppression (px).
        nms_multiplier: edgesNms conservative multiplier.
        depth_jump: smallest relative depth jump between neighbouring pixels that
            makes an edge (``rgbd``; full edge at twice it).
        canny_low, canny_high: Canny hysteresis thresholds (grey levels).
    """

    source: str = "gradient"
    sed_model: str | None = None
    smoothing_radius: int = 4
    orientation_radius: int = 4
    nms_radius: int = 2
    boundary_radius: int = 0
    nms_multiplier: float = 1.0
    depth_jump: float = 0.05
    canny_low: float = 50.0
    canny_high: float = 150.0

    def check(self) -> None:
        """Validate the settings (once, before any frame).

        Raises:
            EvaluationError: unknown source, ``sed`` without a model or a model
                without ``sed``, negative radii, a non-positive depth jump.
        """
        if self.source not in EDGE_SOURCES:
            msg = f"Unknown edge source {self.source!r}; expected one of: {', '.join(EDGE_SOURCES)}"
            raise EvaluationError(msg)
        if self.source == "sed" and not self.sed_model:
            msg = "edge source sed needs --sed-model model.yml.gz (it cannot be shipped or downloaded)"
            raise EvaluationError(msg)
        if self.sed_model and self.source != "sed":
            msg = f"--sed-model is only used with --edges sed, but the edge source is {self.source}"
            raise EvaluationError(msg)
        radii = (
            self.smoothing_radius,
            self.orientation_radius,
            self.nms_radius,
            self.boundary_radius,
        )
        if min(radii) < 0:
            msg = f"Expected edge radii >= 0, but got {radii}"
            raise EvaluationError(msg)
        if not self.depth_jump > 0:
            msg = f"Expected depth_jump > 0, but got {self.depth_jump}"
            raise EvaluationError(msg)

    @property
    def fields(self) -> tuple[str, ...]:
        """Frame fields the source reads."""
        return ("rgb", "depth_mm") if self.source == "rgbd" else ("rgb",)


class EdgeDetector:
    """Thin edges and their orientation for EdgeBoxes (OpenCV objects built on first use).

    Args:
        settings: how edges are made.
    """

    def __init__(self, settings: EdgeSettings) -> None:
        settings.check()
        self.settings = settings
        self._sed: Any = None

    def __getstate__(self) -> dict[str, Any]:
        return {"settings": self.settings, "_sed": None}  # OpenCV objects do not pickle

    def _detector(self) -> Any:
        if self._sed is None:
            s = self.settings
            if s.source == "sed":
                assert s.sed_model is not None
                self._sed = forest_detector(s.sed_model)
            else:
                self._sed = options_only_detector(s.orientation_radius)
        return self._sed

    def magnitude(self, frame: Frame) -> np.ndarray:
        """The edge magnitude of ``frame`` before NMS (HxW float32 in [0, 1])."""
        s = self.settings
        rgb = frame.need("rgb")
        if s.source == "gradient":
            return gradient_edges(rgb, s.smoothing_radius)
        if s.source == "rgbd":
            depth = depth_jump_edges(frame.need("depth_mm"), s.depth_jump)
            return np.maximum(gradient_edges(rgb, s.smoothing_radius), depth)
        if s.source == "canny":
            return canny_edges(rgb, s.canny_low, s.canny_high)
        image = rgb.astype(np.float32) * np.float32(1 / 255)
        return np.asarray(self._detector().detectEdges(image))

    def __call__(self, frame: Frame) -> tuple[np.ndarray, np.ndarray]:
        """(thin edges, orientation in [0, pi)) of ``frame``, both HxW float32."""
        s = self.settings
        sed = self._detector()
        edges = np.ascontiguousarray(self.magnitude(frame), dtype=np.float32)
        orientation = sed.computeOrientation(edges)
        thin = sed.edgesNms(
            edges,
            orientation,
            r=s.nms_radius,
            s=s.boundary_radius,
            m=float(s.nms_multiplier),
            isParallel=False,
        )
        return np.asarray(thin), np.asarray(orientation)


__all__ = [
    "EDGE_SOURCES",
    "EdgeDetector",
    "EdgeSettings",
    "canny_edges",
    "depth_jump_edges",
    "forest_detector",
    "gradient_edges",
    "options_only_detector",
    "triangle_kernel",
    "triangle_smooth",
]
