"""Washington RGB-D Scenes v1 and v2 into the unified schema (``convert --from washington``).

**v1** (8 scenes, no poses): ``<scene>/<scene>_<n>.png``,
``<scene>/<scene>_<n>_depth.png`` (uint16 mm) and ``<scene>.mat`` (inside the
scene folder or beside it; the real release nests scenes in a category folder,
``desk/desk_1/``, which is found too). Frames are named ``<scene>/<scene>_<n>``;
boxes come from the ``bboxes`` variable of the ``.mat`` (1-based inclusive
Matlab pixel indices, converted to 0-based end-exclusive boxes:
``x_min = left - 1``, ``x_max = right``, ``y_min = top - 1``, ``y_max = bottom``).
With ``--estimate-poses`` the poses come from RGB-D odometry and an occupancy
grid is built from the depth points around the floor plane
(:mod:`rliac_data.converters.pose_estimation`); each scene gets its own map
frame, and the scenes are laid side by side along map x, 2 m apart.

**v2** (14 scenes, with poses): ``imgs/scene_NN/NNNNN-color.png``,
``NNNNN-depth.png``; ``pc/NN.pose`` (one line a frame: quaternion w x y z,
then translation x y z, camera in the scene's world frame), ``pc/NN.ply``
(the scene point cloud, world frame) and ``pc/NN.label`` (first line the
point count, then one category index a point; 0 = background). Frames are
named ``scene_NN/scene_NN_<n>``. Boxes and (optionally) pixelwise masks come
from the labelled cloud: each valid depth pixel, back-projected with the
frame's pose, takes the label of the nearest cloud point within
``label_radius_m``; labelled points are split into instances by Euclidean
clustering (``instance_distance_m``, on voxel centroids as the depth
segmentation clusters); a box is the tight pixel box of an instance. Mask
pixels are 255 on labelled objects, 0 elsewhere and 128 (ignore) where the
depth has no reading.

Intrinsics, depth scale, frame rate (the releases have no stamps) and the v2
category list come from the profile ``washington/profile.toml``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.camera import Camera
from rliac_data.converters._common import (
    CAMERA_KEYS,
    CameraProfile,
    ConversionLog,
    ProfileKeys,
    first_rgb_size,
    load_frame_images,
)
from rliac_data.converters._common import load_profile as _load_profile
from rliac_data.converters.options import ConversionSummary, ConvertOptions, SourceInfo
from rliac_data.converters.washington.scenes import V1_SCENES
from rliac_data.errors import ConversionError
from rliac_data.frame import Box, Frame
from rliac_data.mcap.writer import DatasetWriter
from rliac_data.progress import progress_bar

NAME = "washington"

_V1_RGB = re.compile(r"^(?P<scene>.+)_(?P<n>\d+)\.png$")
_V2_COLOR = re.compile(r"^(?P<n>\d+)-color\.png$")
_V2_SCENE = re.compile(r"^scene_(?P<nn>\d+)$")


# -- profile ----------------------------------------------------------------------------


@dataclass(frozen=True)
class WashingtonProfile(CameraProfile):
    """Conventions of the release (``washington/profile.toml``).

    Attributes:
        depth_scale_m: metres per depth count.
        frame_rate_hz: frame rate given to the stamp-less frames (Hz).
        gap_s: time between the last frame of a scene and the next scene (s).
        start_s: stamp of the first frame (s).
        categories: v2 category names; label k is ``categories[k - 1]``.
        support_categories: v2 categories boxed but not salient in masks.
        label_radius_m: nearest labelled point accepted for a pixel (m).
        instance_distance_m: largest gap inside one instance (m).
        masks: whether v2 conversion writes pixelwise ground-truth masks.
    """

    depth_scale_m: float
    frame_rate_hz: float
    gap_s: float
    start_s: float
    categories: tuple[str, ...]
    support_categories: tuple[str, ...]
    label_radius_m: float
    instance_distance_m: float
    masks: bool

    def stamp_ns(self, frame_index: int, scene_start_ns: int) -> int:
        """Stamp (ns) of 0-based frame ``frame_index`` of a scene starting at ``scene_start_ns``."""
        return scene_start_ns + round(frame_index * 1e9 / self.frame_rate_hz)


_PROFILE_KEYS: ProfileKeys = {
    "camera": CAMERA_KEYS,
    "depth": {"scale_m": "depth_scale_m"},
    "stamps": {k: k for k in ("frame_rate_hz", "gap_s", "start_s")},
    "v2": {
        k: k
        for k in (
            "categories",
            "support_categories",
            "label_radius_m",
            "instance_distance_m",
            "masks",
        )
    },
}


def load_profile(path: Path | None = None) -> WashingtonProfile:
    """The Washington profile in TOML file ``path`` over the default one (None = the default).

    Raises:
        ConversionError: the file is unreadable, or holds an unknown or mistyped key.
    """
    default = resources.files(__package__) / "profile.toml"
    return _load_profile(WashingtonProfile, _PROFILE_KEYS, default, path)


# -- v1 ---------------------------------------------------------------------------------


@dataclass
class V1Scene:
    """One v1 scene folder.

    Attributes:
        name: scene name (``desk_1``).
        folder: the folder of its images.
        rgb: frame number -> RGB file.
        depth: frame number -> depth file.
        mat: the ``<scene>.mat`` file, None when absent.
    """

    name: str
    folder: Path
    rgb: dict[int, Path] = field(default_factory=dict)
    depth: dict[int, Path] = field(default_factory=dict)
    mat: Path | None = None

    @property
    def numbers(self) -> list[int]:
        """Frame numbers of every RGB or depth file, sorted."""
        return sorted(set(self.rgb) | set(self.depth))


def find_v1_scenes(root: Path) -> list[V1Scene]:
    """Scenes under ``root`` (at any depth), release scenes first in release order."""
    scenes: dict[Path, V1Scene] = {}
    for path in sorted(Path(root).rglob("*.png")):
        folder = path.parent
        depth = path.name.endswith("_depth.png")
        stem = path.name[: -len("_depth.png")] + ".png" if depth else path.name
        match = _V1_RGB.match(stem)
        if match is None or match.group("scene") != folder.name:
            continue
        scene = scenes.setdefault(folder, V1Scene(folder.name, folder))
        (scene.depth if depth else scene.rgb)[int(match.group("n"))] = path
    for scene in scenes.values():
        for candidate in (
            scene.folder / f"{scene.name}.mat",
            scene.folder.parent / f"{scene.name}.mat",
        ):
            if candidate.is_file():
                scene.mat = candidate
                break
    order = {name: i for i, name in enumerate(V1_SCENES)}
    return sorted(
        scenes.values(), key=lambda s: (order.get(s.name, len(order)), s.name, str(s.folder))
    )


def _mat_scalar(value: Any, where: str, field_name: str) -> Any:
    array = np.asarray(value)
    if array.dtype.kind in "US":
        return "".join(str(v) for v in array.ravel())
    if array.size != 1:
        msg = f"{where}: field {field_name!r} should hold one value, but holds {array.size}"
        raise ConversionError(msg)
    item = array.ravel()[0]
    if isinstance(item, np.ndarray):
        return _mat_scalar(item, where, field_name)
    return item


def read_bboxes(path: Path) -> list[tuple[Box, ...]]:
    """Boxes of every frame of a v1 ``.mat`` file (index 0 = frame 1).

    Raises:
        ConversionError: the file is not a Matlab file, lacks ``bboxes``, or an
            entry lacks a field or holds a non-number (names the file and frame).
    """
    import scipy.io

    try:
        mat = scipy.io.loadmat(str(path), squeeze_me=False, struct_as_record=True)
    except Exception as err:  # scipy raises many kinds on a corrupt file
        msg = f"{path}: cannot read it as a Matlab .mat file ({err})"
        raise ConversionError(msg) from err
    if "bboxes" not in mat:
        found = ", ".join(k for k in mat if not k.startswith("__")) or "none"
        msg = f"{path}: expected a variable 'bboxes', but found: {found}"
        raise ConversionError(msg)
    cells = np.asarray(mat["bboxes"])
    if cells.dtype != object:
        msg = (
            f"{path}: expected 'bboxes' to be a 1xN cell array, but got {cells.dtype} {cells.shape}"
        )
        raise ConversionError(msg)
    frames: list[tuple[Box, ...]] = []
    for i, entry in enumerate(cells.ravel(order="F")):
        where = f"{path}, bboxes{{{i + 1}}} (frame {i + 1})"
        entry = np.asarray(entry)
        if entry.size == 0:
            frames.append(())
            continue
        names = entry.dtype.names or ()
        missing = [
            f for f in ("category", "instance", "top", "bottom", "left", "right") if f not in names
        ]
        if missing:
            msg = f"{where}: expected a struct array with fields category, instance, top, bottom, left, right; missing {', '.join(missing)}"
            raise ConversionError(msg)
        boxes = []
        for record in entry.ravel(order="F"):
            values = {f: _mat_scalar(record[f], where, f) for f in names}
            try:
                top, bottom = float(values["top"]), float(values["bottom"])
                left, right = float(values["left"]), float(values["right"])
            except (TypeError, ValueError) as err:
                msg = f"{where}: expected numeric top/bottom/left/right ({err})"
                raise ConversionError(msg) from err
            instance = values["instance"]
            if isinstance(instance, (float, np.floating, int, np.integer)):
                instance = str(int(instance)) if float(instance).is_integer() else str(instance)
            boxes.append(
                Box(
                    left - 1.0,
                    top - 1.0,
                    right,
                    bottom,
                    label=str(values["category"]),
                    instance=str(instance),
                )
            )
        frames.append(tuple(boxes))
    return frames


# -- v2 ---------------------------------------------------------------------------------


@dataclass
class V2Scene:
    """One v2 scene.

    Attributes:
        number: two-digit scene number (``01``).
        folder: ``imgs/scene_NN``.
        color: frame index -> colour file; depth: frame index -> depth file.
        pose, ply, label: the ``pc/NN.*`` files (None when absent).
    """

    number: str
    folder: Path
    color: dict[int, Path] = field(default_factory=dict)
    depth: dict[int, Path] = field(default_factory=dict)
    pose: Path | None = None
    ply: Path | None = None
    label: Path | None = None

    @property
    def name(self) -> str:
        """Scene name (``scene_01``)."""
        return f"scene_{self.number}"


def find_v2_scenes(root: Path) -> list[V2Scene]:
    """v2 scenes of ``root`` (``imgs/`` and ``pc/`` folders, or the release folder above)."""
    root = Path(root)
    imgs = root / "imgs"
    if not imgs.is_dir():
        return []
    scenes = []
    for folder in sorted(p for p in imgs.iterdir() if p.is_dir()):
        match = _V2_SCENE.match(folder.name)
        if match is None:
            continue
        scene = V2Scene(match.group("nn"), folder)
        for path in folder.glob("*.png"):
            color = _V2_COLOR.match(path.name)
            if color is not None:
                scene.color[int(color.group("n"))] = path
            elif path.name.endswith("-depth.png") and path.name[: -len("-depth.png")].isdigit():
                scene.depth[int(path.name[: -len("-depth.png")])] = path
        pc = root / "pc"
        for attr in ("pose", "ply", "label"):
            candidate = pc / f"{scene.number}.{attr}"
            if candidate.is_file():
                setattr(scene, attr, candidate)
        scenes.append(scene)
    return scenes


def read_pose_file(path: Path) -> np.ndarray:
    """Nx4x4 camera-in-world transforms of a v2 ``.pose`` file (m).

    Raises:
        ConversionError: a line does not hold 7 numbers (names the file and line).
    """
    from rliac_data.geometry import from_quaternion

    poses = []
    for number, line in enumerate(Path(path).read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip():
            continue
        parts = line.split()
        try:
            values = [float(v) for v in parts]
        except ValueError:
            values = []
        if len(values) != 7 or not np.all(np.isfinite(values)):
            msg = f"{path}, line {number}: expected 7 numbers 'w x y z tx ty tz', but got {line.strip()!r}"
            raise ConversionError(msg)
        w, x, y, z, tx, ty, tz = values
        quat = np.array([x, y, z, w])
        norm = np.linalg.norm(quat)
        if abs(norm - 1.0) > 1e-3:
            msg = f"{path}, line {number}: the quaternion has norm {norm:.4f}, expected 1"
            raise ConversionError(msg)
        poses.append(from_quaternion(np.array([tx, ty, tz]), quat / norm))
    return np.array(poses).reshape(-1, 4, 4)


def read_label_file(path: Path, count: int) -> np.ndarray:
    """Per-point labels of a v2 ``.label`` file (first line = point count).

    Raises:
        ConversionError: the count line is wrong or disagrees with ``count``,
            or a line is not an integer (names the file and line).
    """
    lines = Path(path).read_text(encoding="utf-8").split("\n")
    lines = [line.strip() for line in lines]
    while lines and not lines[-1]:
        lines.pop()
    if not lines or not lines[0].isdigit():
        msg = (
            f"{path}, line 1: expected the number of points, but got {lines[0] if lines else ''!r}"
        )
        raise ConversionError(msg)
    declared = int(lines[0])
    if declared != count or len(lines) - 1 != count:
        msg = (
            f"{path}: expected {count} labels (the point cloud's size), but line 1 says "
            f"{declared} and the file holds {len(lines) - 1}"
        )
        raise ConversionError(msg)
    try:
        return np.array([int(v) for v in lines[1:]], dtype=np.int64)
    except ValueError:
        bad = next(i for i, v in enumerate(lines[1:], 2) if not v.lstrip("-").isdigit())
        msg = f"{path}, line {bad}: expected an integer label, but got {lines[bad - 1]!r}"
        raise ConversionError(msg) from None


class LabelProjector:
    """Per-frame boxes and masks of a v2 scene from its labelled point cloud.

    Args:
        points_m: Nx3 cloud points (m, world frame).
        labels: N category indices (0 = background).
        profile: category names and radii.
    """

    def __init__(
        self, points_m: np.ndarray, labels: np.ndarray, profile: WashingtonProfile
    ) -> None:
        from scipy.spatial import cKDTree

        self.profile = profile
        keep = labels > 0
        self._tree = cKDTree(points_m)
        self._instance = np.zeros(len(points_m), dtype=np.int64)
        self._category: dict[int, int] = {}
        next_id = 1
        for category in np.unique(labels[keep]):
            idx = np.nonzero(labels == category)[0]
            clusters = instances(points_m[idx], profile.instance_distance_m)
            for c in np.unique(clusters):
                self._instance[idx[clusters == c]] = next_id
                self._category[next_id] = int(category)
                next_id += 1

    def category_name(self, category: int) -> str:
        """Name of label ``category`` (``label_<k>`` when the profile has none)."""
        names = self.profile.categories
        return names[category - 1] if 0 < category <= len(names) else f"label_{category}"

    def frame(
        self, depth_mm: np.ndarray, pose_map_camera: np.ndarray, camera: Camera
    ) -> tuple[np.ndarray, tuple[Box, ...]]:
        """(ground-truth mask 0/255/128, boxes) of one frame."""
        valid = depth_mm > 0
        points = camera.backproject(depth_mm.astype(np.float64) * 1e-3)[valid]
        world = points @ pose_map_camera[:3, :3].T + pose_map_camera[:3, 3]
        dist, nearest = self._tree.query(world, distance_upper_bound=self.profile.label_radius_m)
        hit = np.isfinite(dist)
        instance = np.zeros(len(world), dtype=np.int64)
        instance[hit] = self._instance[nearest[hit]]
        image = np.zeros(depth_mm.shape, dtype=np.int64)
        image[valid] = instance
        mask = np.where(valid, 0, 128).astype(np.uint8)
        boxes = []
        support = set(self.profile.support_categories)
        for inst in np.unique(instance[instance > 0]):
            rows, cols = np.nonzero(image == inst)
            label = self.category_name(self._category[int(inst)])
            boxes.append(
                Box(
                    float(cols.min()),
                    float(rows.min()),
                    float(cols.max() + 1),
                    float(rows.max() + 1),
                    label=label,
                )
            )
            if label not in support:
                mask[image == inst] = 255
        boxes.sort(key=lambda b: (b.y_min, b.x_min, b.label))
        return mask, tuple(boxes)


def instances(points_m: np.ndarray, distance_m: float) -> np.ndarray:
    """Instance labels 0..K-1 of the Nx3 points (m) of one category.

    As the depth segmentation does, the points are thinned to the centroids
    of voxels of edge ``distance_m / 2``; centroids linked by chains of gaps
    of at most ``distance_m`` are one instance (Euclidean clustering), and each
    point takes the instance of its voxel. On clouds of millions of points
    this costs a fraction of clustering the points themselves.
    """
    from rliac_data.segmentation.cloud import euclidean_clusters, voxelize

    voxels = voxelize(points_m, distance_m / 2.0)
    return euclidean_clusters(voxels.centroids, distance_m)[voxels.inverse]


def read_point_cloud(path: Path) -> np.ndarray:
    """Nx3 points (m) of a ``.ply`` file (ascii or binary).

    Raises:
        ConversionError: open3d cannot read it or it holds no points.
    """
    import open3d as o3d

    cloud = o3d.io.read_point_cloud(Path(path), format="ply")
    points = np.asarray(cloud.points, dtype=np.float64)
    if len(points) == 0:
        msg = f"{path}: cannot read a point cloud from it (not a .ply file, or empty)"
        raise ConversionError(msg)
    return points


# -- detection and conversion -----------------------------------------------------------


def detect(source: Path) -> str | None:
    """Describe a Washington v1 / v2 folder at ``source``, or None if it is not one."""
    source = Path(source)
    if not source.is_dir():
        return None
    v2 = find_v2_scenes(source)
    if v2:
        frames = sum(len(s.color) for s in v2)
        return f"Washington RGB-D Scenes v2: {len(v2)} scenes, {frames} frames"
    v1 = find_v1_scenes(source)
    if v1:
        frames = sum(len(s.rgb) for s in v1)
        mats = sum(s.mat is not None for s in v1)
        return f"Washington RGB-D Scenes v1: {len(v1)} scenes, {frames} frames, {mats} .mat files"
    return None


def _scenes(source: Path) -> tuple[list[V1Scene], list[V2Scene]]:
    source = Path(source)
    if not source.is_dir():
        msg = f"{source}: expected a Washington RGB-D Scenes folder, but it is not a folder"
        raise ConversionError(msg)
    v2 = find_v2_scenes(source)
    v1 = [] if v2 else find_v1_scenes(source)
    if not v1 and not v2:
        msg = (
            f"{source}: no Washington scene found; expected v1 '<scene>/<scene>_<n>.png' "
            "with '_depth.png' files, or v2 'imgs/scene_NN/NNNNN-color.png'"
        )
        raise ConversionError(msg)
    return v1, v2


def probe(source: Path, options: ConvertOptions) -> SourceInfo:
    """Camera (profile intrinsics scaled to the image size) and names of a v1 / v2 folder."""
    source = Path(source)
    v1, v2 = _scenes(source)
    profile = load_profile(options.profile)
    if v2:
        paths = [p for s in v2 for p in (s.color[n] for n in sorted(s.color))]
    else:
        paths = [p for s in v1 for p in (s.rgb[n] for n in sorted(s.rgb))]
    size = first_rgb_size(paths)
    if size is None:
        msg = f"{source}: none of the {len(paths)} RGB images can be read"
        raise ConversionError(msg)
    version = "v2" if v2 else "v1"
    poses = "measured" if v2 else ("estimated" if options.estimate_poses else "none")
    return SourceInfo(
        dataset_name=source.name,
        camera=profile.camera_for(*size),
        source_format=f"washington-{version}",
        converter=f"rliac washington {version}",
        poses=poses,
        segmentation_profile="tabletop",
        description=detect(source) or "",
    )


def convert(source: Path, writer: DatasetWriter, options: ConvertOptions) -> ConversionSummary:
    """Convert a Washington RGB-D Scenes v1 or v2 folder.

    Args:
        source: the release folder (v1: holding the scene folders; v2: holding
            ``imgs/`` and ``pc/``).
        writer: the open writer, made from :func:`probe`'s :class:`SourceInfo`.
        options: the user's options.
    """
    source = Path(source)
    v1, v2 = _scenes(source)
    profile = load_profile(options.profile)
    if v2:
        return _convert_v2(source, v2, writer, options, profile)
    return _convert_v1(source, v1, writer, options, profile)


def _convert_v1(
    source: Path,
    scenes: list[V1Scene],
    writer: Any,
    options: ConvertOptions,
    profile: WashingtonProfile,
) -> ConversionSummary:
    from rliac_data.converters.pose_estimation import PoseEstimator, merge_grids

    log = ConversionLog(source, NAME, options)
    out, camera = writer, writer.camera
    size, mm = camera.size, profile.depth_scale_m * 1000.0
    total = sum(len(s.numbers) for s in scenes)
    bar = progress_bar(total, desc="washington v1", quiet=options.quiet)
    last_written = 0
    grids = []
    notes: list[str] = []
    next_offset_x = 0.0
    scene_start = round(profile.start_s * 1e9)
    for scene in scenes:
        boxes = read_bboxes(scene.mat) if scene.mat is not None else None
        if scene.mat is None:
            notes.append(f"scene {scene.name}: no {scene.name}.mat, frames have no boxes")
        estimator = (
            PoseEstimator(camera, map_offset_m=(next_offset_x, 0.0))
            if options.estimate_poses
            else None
        )
        last_stamp = scene_start
        for k, n in enumerate(scene.numbers):
            bar.update(1)
            name = f"{scene.name}/{scene.name}_{n}"
            stamp = profile.stamp_ns(k, scene_start)
            last_stamp = stamp
            if not log.keep(stamp):
                continue
            images = load_frame_images(
                name, scene.rgb.get(n), scene.depth.get(n), log, size=size, mm_per_count=mm
            )
            if images is None:
                continue
            rgb, depth = images
            pose = estimator.update(rgb, depth) if estimator is not None else None
            frame_boxes: tuple[Box, ...] | None = None  # no .mat: not annotated
            if boxes is not None:
                if n - 1 >= len(boxes):
                    msg = f"{scene.mat}: 'bboxes' has {len(boxes)} entries, but frame {name} is number {n}"
                    raise ConversionError(msg)
                frame_boxes = boxes[n - 1]
            out.write_frame(
                Frame(
                    name=name,
                    stamp_ns=stamp,
                    rgb=rgb,
                    depth_mm=depth,
                    pose_map_camera=pose,
                    gt_boxes=frame_boxes,
                )
            )
            log.wrote(name)
            last_written = stamp
        if estimator is not None:
            grids.append(estimator.grid())
            extent = estimator.extent_x_m()
            if extent is not None:
                next_offset_x = extent[1] + 2.0
            lost = len(estimator.lost_)
            notes.append(
                f"scene {scene.name}: poses estimated ({len(estimator.keyframes_)} keyframes"
                + (f", odometry lost on {lost} frames" if lost else "")
                + ("" if estimator.floor_found_ else ", no floor plane in the first frame")
                + ")"
            )
        scene_start = last_stamp + round(profile.gap_s * 1e9)
    bar.close()
    if grids and log.written:
        out.write_map(merge_grids(grids, stamp_ns=max(last_written, 1)))
    return log.finish(out, notes=notes)


def _convert_v2(
    source: Path,
    scenes: list[V2Scene],
    writer: Any,
    options: ConvertOptions,
    profile: WashingtonProfile,
) -> ConversionSummary:
    log = ConversionLog(source, NAME, options)
    out, camera = writer, writer.camera
    size, mm = camera.size, profile.depth_scale_m * 1000.0
    total = sum(len(set(s.color) | set(s.depth)) for s in scenes)
    bar = progress_bar(total, desc="washington v2", quiet=options.quiet)
    notes: list[str] = []
    scene_start = round(profile.start_s * 1e9)
    for scene in scenes:
        if scene.pose is None:
            msg = (
                f"{scene.folder}: expected the poses in {source / 'pc' / (scene.number + '.pose')}"
            )
            raise ConversionError(msg)
        poses = read_pose_file(scene.pose)
        indices = sorted(set(scene.color) | set(scene.depth))
        if indices and indices[-1] >= len(poses):
            msg = (
                f"{scene.pose}: {len(poses)} poses, but {scene.folder} has frame "
                f"{indices[-1]:05d} (one pose line per frame, from 00000)"
            )
            raise ConversionError(msg)
        projector = None
        if scene.ply is not None and scene.label is not None:
            points = read_point_cloud(scene.ply)
            labels = read_label_file(scene.label, len(points))
            projector = LabelProjector(points, labels, profile)
        else:
            notes.append(f"scene {scene.name}: no labelled point cloud, frames have no boxes")
        last_stamp = scene_start
        for k, index in enumerate(indices):
            bar.update(1)
            name = f"{scene.name}/{scene.name}_{index}"
            stamp = profile.stamp_ns(k, scene_start)
            last_stamp = stamp
            if not log.keep(stamp):
                continue
            images = load_frame_images(
                name,
                scene.color.get(index),
                scene.depth.get(index),
                log,
                size=size,
                mm_per_count=mm,
            )
            if images is None:
                continue
            rgb, depth = images
            pose = poses[index]
            mask: np.ndarray | None = None
            boxes: tuple[Box, ...] | None = None  # no labelled cloud: not annotated
            if projector is not None:
                mask, boxes = projector.frame(depth, pose, camera)
            out.write_frame(
                Frame(
                    name=name,
                    stamp_ns=stamp,
                    rgb=rgb,
                    depth_mm=depth,
                    pose_map_camera=pose,
                    gt_saliency=mask if profile.masks else None,
                    gt_boxes=boxes,
                )
            )
            log.wrote(name)
        scene_start = last_stamp + round(profile.gap_s * 1e9)
    bar.close()
    return log.finish(out, notes=notes)


__all__ = [
    "NAME",
    "LabelProjector",
    "V1Scene",
    "V2Scene",
    "WashingtonProfile",
    "convert",
    "detect",
    "find_v1_scenes",
    "find_v2_scenes",
    "instances",
    "load_profile",
    "probe",
    "read_bboxes",
    "read_label_file",
    "read_point_cloud",
    "read_pose_file",
]
