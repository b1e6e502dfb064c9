"""Writer of a synthetic building as Washington RGB-D Scenes v1 (``synth --format washington-v1``).

Layout, as the real release (one folder per scene, frames numbered from 1)::

    OUT/<scene>/<scene>_<n>.png          RGB, 8-bit
    OUT/<scene>/<scene>_<n>_depth.png    depth, uint16 mm, 0 = no reading
    OUT/<scene>/<scene>.mat              variable ``bboxes``
    OUT/manifest.json

``bboxes`` is a 1xN cell array (one cell per frame, in frame order); each
cell is a 1xK struct array with fields ``category`` (char), ``instance``
(double when the instance is a number, else char), ``top``, ``bottom``,
``left``, ``right`` (double), or an empty 0x0 double when the frame has no
object. Box edges use the Matlab convention of the real release: 1-based
pixel indices of the first and last row / column inside the box (inclusive).
For an rliac :class:`~rliac_data.frame.Box` (0-based, end exclusive) that is
``left = x_min + 1``, ``right = x_max``, ``top = y_min + 1``,
``bottom = y_max``; the converter applies the exact inverse.

Scenes are the building's sequences; a single-sequence building (``room``)
long enough is cut into the 8 scenes of the real release (``desk_1``, ...,
``table_small_2``, consecutive runs of frames). v1 has neither poses nor
stamps nor pixelwise masks: the manifest keeps them for reference only.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.converters._common import atomic_folder
from rliac_data.converters.washington.scenes import V1_SCENES
from rliac_data.files import write_png
from rliac_data.frame import Box
from rliac_data.manifest import NativeOutput, frame_record, write_manifest
from rliac_data.progress import progress

FORMAT = "washington-v1"
#: Fewest frames per scene for a single sequence to be cut into the 8 real scenes.
MIN_FRAMES_PER_SCENE = 4

BOX_FIELDS = ("category", "instance", "top", "bottom", "left", "right")


class ScenePlan:
    """Which v1 scene and frame number each generated frame gets.

    Args:
        sequences: (sequence name, frame count) in generation order.
    """

    def __init__(self, sequences: Sequence[tuple[str, int]]) -> None:
        self._cuts: dict[str, list[tuple[str, int]]] = {}
        if len(sequences) == 1 and sequences[0][1] >= MIN_FRAMES_PER_SCENE * len(V1_SCENES):
            name, count = sequences[0]
            bounds = np.linspace(0, count, len(V1_SCENES) + 1).round().astype(int)
            cuts = zip(V1_SCENES, bounds[:-1], strict=True)
            self._cuts[name] = [(s, int(b)) for s, b in cuts]
        else:
            for name, _ in sequences:
                self._cuts[name] = [(name, 0)]

    @property
    def scenes(self) -> list[str]:
        """Scene names in order."""
        return [scene for cuts in self._cuts.values() for scene, _ in cuts]

    def locate(self, sequence: str, index: int) -> tuple[str, int]:
        """(scene, 1-based frame number) of frame ``index`` (0-based) of ``sequence``."""
        scene, start = self._cuts[sequence][0]
        for name, first in self._cuts[sequence]:
            if index >= first:
                scene, start = name, first
        return scene, index - start + 1


def matlab_box(box: Box) -> dict[str, Any]:
    """The ``bboxes`` struct fields of a box (1-based inclusive pixel indices)."""
    instance: Any = box.instance
    if instance.isdigit():
        instance = float(instance)
    return {
        "category": box.label,
        "instance": instance,
        "top": float(box.y_min) + 1.0,
        "bottom": float(box.y_max),
        "left": float(box.x_min) + 1.0,
        "right": float(box.x_max),
    }


def bboxes_cell(per_frame: Sequence[Sequence[Box]]) -> np.ndarray:
    """The 1xN ``bboxes`` cell array of per-frame boxes, ready for ``scipy.io.savemat``."""
    cell = np.empty((1, len(per_frame)), dtype=object)
    dtype = [(name, "O") for name in BOX_FIELDS]
    for i, boxes in enumerate(per_frame):
        if not boxes:
            cell[0, i] = np.zeros((0, 0), dtype=np.float64)
            continue
        structs = np.zeros((1, len(boxes)), dtype=dtype)
        for k, box in enumerate(boxes):
            fields = matlab_box(box)
            structs[0, k] = tuple(fields[name] for name in BOX_FIELDS)
        cell[0, i] = structs
    return cell


#: Text of the 116-byte MAT-file header; scipy would put the current time there,
#: which would make two runs of the same seed differ.
MAT_HEADER = b"MATLAB 5.0 MAT-file, Platform: posix, Created by: rliac synth washington-v1"


def mat_bytes(per_frame: Sequence[Sequence[Box]]) -> bytes:
    """The ``<scene>.mat`` file of per-frame boxes, byte-identical from run to run."""
    import scipy.io

    buffer = io.BytesIO()
    scipy.io.savemat(buffer, {"bboxes": bboxes_cell(per_frame)}, do_compression=True)
    data = bytearray(buffer.getvalue())
    data[:116] = MAT_HEADER.ljust(116, b" ")
    return bytes(data)


def write(
    building: Any, out: Path, *, force: bool = False, quiet: bool = False, **_: Any
) -> NativeOutput:
    """Write ``building`` as Washington RGB-D Scenes v1 into folder ``out``.

    Returns:
        ``out``, the ``<scene>/<scene>_<n>`` name of each frame and the eval split.
    """
    out = Path(out)
    plan = ScenePlan([(s.name, len(s)) for s in building.sequences])
    boxes: dict[str, list[tuple[Box, ...]]] = {scene: [] for scene in plan.scenes}
    records = []
    with atomic_folder(out, force=force) as tmp:
        views = progress(building.views(), total=building.frame_count, desc=FORMAT, quiet=quiet)
        for view in views:
            frame = view.frame
            scene, n = plan.locate(view.sequence, view.index)
            stem = f"{scene}/{scene}_{n}"
            write_png(tmp / f"{stem}.png", frame.rgb)
            write_png(tmp / f"{stem}_depth.png", frame.depth_mm)
            boxes[scene].append(tuple(frame.gt_boxes or ()))
            records.append(
                frame_record(
                    frame,
                    name=stem,
                    sequence=scene,
                    index=n,
                    files={"rgb": f"{stem}.png", "depth": f"{stem}_depth.png"},
                )
            )
        for scene, per_frame in boxes.items():
            mat = tmp / scene / f"{scene}.mat"
            mat.parent.mkdir(parents=True, exist_ok=True)
            mat.write_bytes(mat_bytes(per_frame))
    return write_manifest(
        out,
        building,
        format_name=FORMAT,
        frames=records,
        force=True,
        scenes=plan.scenes,
        box_convention="matlab 1-based inclusive: left=x_min+1, right=x_max, top=y_min+1, "
        "bottom=y_max",
    )


__all__ = [
    "FORMAT",
    "MAT_HEADER",
    "ScenePlan",
    "bboxes_cell",
    "mat_bytes",
    "matlab_box",
    "write",
]
