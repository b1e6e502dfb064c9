"""Typed records of one RGB-D frame and its annotations.

Image arrays keep their unit in the field name: ``depth_mm`` is uint16
millimetres with 0 = no reading; ``pose_map_camera`` is the 4x4 homogeneous
transform of the camera optical frame in the map frame (metres), so that
``p_map = pose_map_camera @ p_camera``.

A value that is absent (not in the file, or not decoded because ``fields=``
left it out) is ``None``, never an empty array: ``gt_boxes is None`` means
"not annotated", ``gt_boxes == ()`` means "annotated, no object".
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from rliac_data.errors import DatasetError


@dataclass(frozen=True)
class Box:
    """An axis-aligned image box in pixels, edges inclusive-exclusive.

    Attributes:
        x_min, y_min: top-left corner (px).
        x_max, y_max: bottom-right corner (px), ``x_max > x_min``.
        label: class name (ground truth) or candidate label (SegBoxes).
        score: confidence in [0, 1] or a method's score.
        instance: instance identifier, "" when unknown.
    """

    x_min: float
    y_min: float
    x_max: float
    y_max: float
    label: str = ""
    score: float = 1.0
    instance: str = ""

    @property
    def width(self) -> float:
        """Width (px)."""
        return self.x_max - self.x_min

    @property
    def height(self) -> float:
        """Height (px)."""
        return self.y_max - self.y_min

    @property
    def area(self) -> float:
        """Area (px^2)."""
        return max(self.width, 0.0) * max(self.height, 0.0)

    def as_xyxy(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) in pixels."""
        return self.x_min, self.y_min, self.x_max, self.y_max

    def to_json(self) -> dict[str, Any]:
        """The box as a JSON object: corners (px), label, score, instance (every field)."""
        return {
            "x_min": self.x_min,
            "y_min": self.y_min,
            "x_max": self.x_max,
            "y_max": self.y_max,
            "label": self.label,
            "score": self.score,
            "instance": self.instance,
        }

    @classmethod
    def from_json(cls, obj: Mapping[str, Any]) -> Box:
        """The box of :meth:`to_json`; label, score and instance may be absent (defaults).

        Raises:
            DatasetError: a corner is missing or a value is not a number.
        """
        try:
            return cls(
                float(obj["x_min"]),
                float(obj["y_min"]),
                float(obj["x_max"]),
                float(obj["y_max"]),
                label=str(obj.get("label", "")),
                score=float(obj.get("score", 1.0)),
                instance=str(obj.get("instance", "")),
            )
        except (KeyError, TypeError, ValueError, AttributeError) as err:
            msg = f"Expected a box with x_min, y_min, x_max, y_max (px), but got {str(obj)[:80]}"
            raise DatasetError(msg) from err


def _empty_layers() -> Mapping[str, np.ndarray]:
    return MappingProxyType({})


@dataclass(frozen=True, eq=False)
class Frame:
    """One RGB-D frame with everything the unified schema holds for it.

    Attributes:
        name: stable frame name, e.g. ``desk_1/desk_1_17``.
        stamp_ns: header stamp shared by all messages of the frame (ns).
        rgb: HxWx3 uint8, RGB channel order, or None (absent / not decoded).
        depth_mm: HxW uint16 depth registered to rgb (mm), 0 = no reading, or None.
        pose_map_camera: 4x4 float64 camera optical frame in map (m), or None.
        gt_saliency: HxW uint8 (255 salient, 0 not salient, 128 ignore) or None.
        gt_boxes: ground-truth object boxes with class; None = not annotated.
        area: area of the building (lab, corridor, ...) or None.
        segmentation: HxW uint8 depth segmentation (0/75/125/255) or None.
        seg_boxes: SegBoxes (every candidate, with its label), or None.
        saliency: method name -> HxW uint8 saliency map (0..255).
        width, height: image size (px). The reader sets them from the
            camera; when omitted they are taken from the first image given,
            and a frame with no image must give them.
    """

    name: str
    stamp_ns: int
    rgb: np.ndarray | None = None
    depth_mm: np.ndarray | None = None
    pose_map_camera: np.ndarray | None = None
    gt_saliency: np.ndarray | None = None
    gt_boxes: tuple[Box, ...] | None = None
    area: str | None = None
    segmentation: np.ndarray | None = None
    seg_boxes: tuple[Box, ...] | None = None
    saliency: Mapping[str, np.ndarray] = field(default_factory=_empty_layers)
    width: int = -1
    height: int = -1

    def __post_init__(self) -> None:
        if self.width >= 0 and self.height >= 0:
            return
        images = [self.rgb, self.depth_mm, self.gt_saliency, self.segmentation]
        for image in [*images, *self.saliency.values()]:
            if image is not None:
                object.__setattr__(self, "height", int(image.shape[0]))
                object.__setattr__(self, "width", int(image.shape[1]))
                return
        msg = f"Frame {self.name!r}: expected width and height, since it holds no image"
        raise DatasetError(msg)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return self.width, self.height

    @property
    def depth_m(self) -> np.ndarray:
        """Depth in metres as float32, 0 where there is no reading.

        Raises:
            DatasetError: the frame has no depth.
        """
        return self.need("depth_mm").astype(np.float32) * np.float32(1e-3)

    def need(self, field_name: str) -> np.ndarray:
        """The image field ``field_name`` (``rgb``, ``depth_mm``, ...), which must be present.

        Raises:
            DatasetError: the field is absent or was not decoded.
        """
        value = getattr(self, field_name)
        if value is None:
            msg = f"Frame {self.name}: no {field_name} (absent from the dataset, or not decoded)"
            raise DatasetError(msg)
        return np.asarray(value)


__all__ = ["Box", "Frame"]
