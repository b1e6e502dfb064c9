"""Writer of a synthetic building as Washington RGB-D Scenes v2 (``synth --format washington-v2``).

Layout, as the real release (scenes numbered from 01, frames from 00000)::

    OUT/imgs/scene_NN/NNNNN-color.png   RGB, 8-bit
    OUT/imgs/scene_NN/NNNNN-depth.png   depth, uint16 mm, 0 = no reading
    OUT/pc/NN.pose                      one line a frame: w x y z tx ty tz
    OUT/pc/NN.ply                       scene point cloud (binary PLY, x y z + rgb)
    OUT/pc/NN.label                     point count, then one label a point
    OUT/manifest.json

Each building sequence is one scene. A ``.pose`` line is the camera optical
frame in the scene's world frame (here the building's map frame): unit
quaternion (w first) then translation (m), printed with 17 significant
digits so that poses read back within 1e-12. The cloud is
:meth:`SyntheticBuilding.scene_points` of the sequence's room; its label is
the category index of the object a point lies on, in the category list of
``converters/washington/profile.toml`` (the real v2 categories, then the
generator's extra classes), 0 for structure, tables and distractors, which
are not salient objects. v2 has no instance labels and no stamps.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.converters._common import atomic_folder
from rliac_data.converters.washington.read import load_profile
from rliac_data.files import write_png
from rliac_data.geometry import to_quaternion
from rliac_data.manifest import NativeOutput, frame_record, write_manifest
from rliac_data.progress import progress

FORMAT = "washington-v2"


def categories() -> tuple[str, ...]:
    """The v2 category list of the default Washington profile (label k = entry k - 1)."""
    return load_profile().categories


def pose_line(pose_map_camera: np.ndarray) -> str:
    """``w x y z tx ty tz`` of a 4x4 camera pose (m), 17 significant digits."""
    t, q = to_quaternion(np.asarray(pose_map_camera, dtype=np.float64))
    values = [q[3], q[0], q[1], q[2], t[0], t[1], t[2]]
    return " ".join(f"{v:.17g}" for v in values)


def write_label_file(path: Path, labels: np.ndarray) -> None:
    """``.label`` file: the point count on line 1, then one integer label a line."""
    body = "\n".join(map(str, np.asarray(labels, dtype=np.int64).tolist()))
    Path(path).write_text(f"{len(labels)}\n{body}\n", encoding="ascii")


def write_point_cloud(path: Path, points_m: np.ndarray, colors: np.ndarray) -> None:
    """Binary PLY of Nx3 points (m) with 8-bit RGB colours."""
    import open3d as o3d

    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points_m, np.float64)))
    cloud.colors = o3d.utility.Vector3dVector(np.asarray(colors, np.float64) / 255.0)
    if not o3d.io.write_point_cloud(Path(path), cloud, write_ascii=False):
        msg = f"{path}: cannot write the point cloud"
        raise OSError(msg)


def point_labels(building: Any, instance_labels: np.ndarray, names: tuple[str, ...]) -> np.ndarray:
    """Category index of every point (0 = not a salient object), from its instance."""
    from rliac_data.synth.labels import OBJECT

    lut = np.zeros(int(instance_labels.max(initial=0)) + 1, dtype=np.int64)
    index = {name: k + 1 for k, name in enumerate(names)}
    for obj in building.objects:
        if obj.semantic == OBJECT and obj.instance < len(lut) and obj.label in index:
            lut[obj.instance] = index[obj.label]
    return lut[instance_labels]


def write(
    building: Any,
    out: Path,
    *,
    force: bool = False,
    quiet: bool = False,
    point_spacing_m: float = 0.01,
    **_: Any,
) -> NativeOutput:
    """Write ``building`` as Washington RGB-D Scenes v2 into folder ``out``.

    Args:
        building: the generated building.
        out: output folder.
        force: replace an existing non-empty folder.
        quiet: no progress bar.
        point_spacing_m: mean distance of the scene cloud's points (m).

    Returns:
        ``out``, the ``scene_NN/scene_NN_<n>`` name of each frame and the eval split.
    """
    out = Path(out)
    names = categories()
    unlisted = sorted({o.label for o in building.objects} - set(names))
    numbers = {s.name: f"{k + 1:02d}" for k, s in enumerate(building.sequences)}
    records = []
    with atomic_folder(out, force=force) as tmp:
        (tmp / "pc").mkdir()
        for seq in building.sequences:
            nn = numbers[seq.name]
            points, colors, instances = building.scene_points(seq.name, spacing_m=point_spacing_m)
            write_point_cloud(tmp / "pc" / f"{nn}.ply", points, colors)
            write_label_file(tmp / "pc" / f"{nn}.label", point_labels(building, instances, names))
        poses: dict[str, list[str]] = {nn: [] for nn in numbers.values()}
        views = progress(building.views(), total=building.frame_count, desc=FORMAT, quiet=quiet)
        for view in views:
            frame = view.frame
            nn = numbers[view.sequence]
            folder = f"imgs/scene_{nn}"
            write_png(tmp / folder / f"{view.index:05d}-color.png", frame.rgb)
            write_png(tmp / folder / f"{view.index:05d}-depth.png", frame.depth_mm)
            poses[nn].append(pose_line(frame.pose_map_camera))
            name = f"scene_{nn}/scene_{nn}_{view.index}"
            records.append(
                frame_record(
                    frame,
                    name=name,
                    sequence=f"scene_{nn}",
                    index=view.index,
                    files={
                        "rgb": f"{folder}/{view.index:05d}-color.png",
                        "depth": f"{folder}/{view.index:05d}-depth.png",
                    },
                )
            )
        for nn, lines in poses.items():
            (tmp / "pc" / f"{nn}.pose").write_text("".join(f"{x}\n" for x in lines), "ascii")
    return write_manifest(
        out,
        building,
        format_name=FORMAT,
        frames=records,
        force=True,
        scenes={seq: f"scene_{nn}" for seq, nn in numbers.items()},
        categories=list(names),
        unlabelled_classes=unlisted,
        point_spacing_m=point_spacing_m,
    )


__all__ = [
    "FORMAT",
    "categories",
    "point_labels",
    "pose_line",
    "write",
    "write_label_file",
    "write_point_cloud",
]
