"""Synthetic buildings: recordings, ground truth and lazily rendered views.

:func:`generate` builds the scene, the trajectories and the region layout
(cheap); every view is rendered on demand from its own seeded generator, so
any frame can be rendered alone, in any order, with identical arrays.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from rliac_data.camera import Camera
from rliac_data.errors import DatasetError
from rliac_data.frame import Box, Frame
from rliac_data.grid import OccupancyGrid
from rliac_data.regions import (
    EdgeSet,
    RegionBuilder,
    RegionLayout,
    centroids_of,
    free_cells,
    join_borders,
    regions_at,
    relabel,
)
from rliac_data.synth.kinect import KinectModel
from rliac_data.synth.labels import OBJECT
from rliac_data.synth.layouts import (
    REGION_SIZE_M,
    ROBOT_MOUNT,
    TEMPLATES,
    WALK_MOUNT,
    Layout,
    SequenceSpec,
)
from rliac_data.synth.plans import Rect
from rliac_data.synth.render import LabRenderer, Renderer
from rliac_data.synth.scene import SceneGeometry, SceneObject, box_mesh
from rliac_data.synth.sensor import SensorModel, Shot
from rliac_data.synth.trajectory import base_transforms, handheld_poses, robot_base_poses

#: Building names, in the order of the docs.
BUILDINGS = ("room", "office", "short-corridor", "long-corridor")
#: Looks: ``plain`` (flat colours, the look of generator version 1's figures) and
#: ``lab`` (textures, photographs, lamps with shadows, clutter, a camera model).
STYLES = ("plain", "lab")
#: The look :func:`generate` and ``rliac-data synth`` use unless told.
DEFAULT_STYLE = "lab"
#: Training frames a region of the office's layout has at its default frame count, at least
#: (issue 22: with fewer the per-region error measures memorisation).
MIN_REGION_TRAIN_FRAMES = 25
#: Bumped whenever the same seed would give different arrays.
GENERATOR_VERSION = 1
#: Stamp of the first frame (ns): 2017-07-14, about when the paper's data was recorded.
START_NS = 1_500_000_000 * 10**9
#: 5 Hz.
FRAME_PERIOD_NS = 200_000_000
#: Pause between two sequences (ns).
SEQUENCE_GAP_NS = 10 * 10**9
#: Largest point cloud :meth:`SyntheticBuilding.scene_points` builds.
MAX_SCENE_POINTS = 20_000_000
#: Fewest object pixels for a ground-truth box, at 640x480 (scaled with the image area).
MIN_BOX_PIXELS_640 = 50


@dataclass(frozen=True, eq=False)
class SyntheticView:
    """One rendered frame with the exact data behind it.

    Attributes:
        frame: the frame as the unified schema stores it.
        sequence: sequence name.
        index: index of the frame within its sequence.
        instance_id: HxW int32 instance per pixel, 0 = structure (floor, walls, ceiling).
        semantic: HxW uint8 class per pixel (rliac_data.synth.labels).
        depth_true_m: HxW float32 exact depth along the optical axis (m), 0 = miss.
        region: region id, or None when the building has no region layout.
    """

    frame: Frame
    sequence: str
    index: int
    instance_id: np.ndarray
    semantic: np.ndarray
    depth_true_m: np.ndarray
    region: int | None = None


class SyntheticSequence:
    """One recording (a room, a corridor walk or the robot's tour)."""

    def __init__(
        self,
        building: SyntheticBuilding,
        number: int,
        spec: SequenceSpec,
        poses: np.ndarray,
        positions_xy: np.ndarray,
        areas: tuple[str, ...],
        start_ns: int,
    ) -> None:
        self.building = building
        self.number = number
        self.spec = spec
        self.name = spec.name
        self.poses = poses
        self.positions_xy = positions_xy
        self.areas = areas
        self.stamps_ns = tuple(start_ns + i * FRAME_PERIOD_NS for i in range(len(poses)))
        self.frame_names = tuple(f"{self.name}/{self.name}_{i}" for i in range(len(poses)))

    def __len__(self) -> int:
        return len(self.poses)

    @property
    def support_z_m(self) -> float:
        """Height of the major plane: 0 for the floor, the table top in rooms (m)."""
        return self.spec.support_z

    def view(self, index: int) -> SyntheticView:
        """Render frame ``index`` of this sequence."""
        if not 0 <= index < len(self):
            msg = f"Sequence {self.name} has {len(self)} frames; there is no frame {index}"
            raise DatasetError(msg)
        return self.building._render(self, index)

    def views(self) -> Iterator[SyntheticView]:
        """Every frame in stamp order, rendered one at a time."""
        for i in range(len(self)):
            yield self.view(i)


class SyntheticBuilding:
    """A generated building: scene, recordings and ground truth.

    Use :func:`generate`; the attributes follow the contract in docs/synth.md.
    """

    def __init__(
        self,
        layout: Layout,
        seed: int,
        frames: int | None,
        size: tuple[int, int],
        threads: int,
        style: str = "plain",
        empty_share: float = 0.0,
    ) -> None:
        self.building = layout.building
        self.seed = seed
        self.style = style
        # The default look has the bare name every command shows; another look says its name.
        suffix = "" if style == "lab" else f"-{style}"
        self.name = f"synthetic-{layout.building}{suffix}"
        self.layout = layout
        self.profile = layout.profile
        self.camera = Camera.kinect(*size)
        self.base_to_camera = ROBOT_MOUNT.copy()
        self.threads = threads
        self.kinect = KinectModel()
        self._bindex = BUILDINGS.index(layout.building)
        builder = layout.builder
        #: Rooms whose salient objects were removed (``empty_share``; beyond the paper).
        self.empty_rooms: tuple[int, ...] = _empty_rooms(
            builder.objects, empty_share, np.random.default_rng(self._seed_list(7))
        )
        self.empty_share = float(empty_share)
        parts, objects = tuple(builder.parts), tuple(builder.objects)
        if self.empty_rooms:
            gone = set(self.empty_rooms)
            parts = tuple(p for p in parts if not (p.semantic == OBJECT and p.room in gone))
            objects = tuple(o for o in objects if not (o.salient and o.room in gone))
        self.geometry: SceneGeometry = SceneGeometry(parts, objects, self._seed_list(3))
        self.objects: tuple[SceneObject, ...] = self.geometry.objects
        self._object_by_instance = {o.instance: o for o in self.objects}
        plan = layout.plan
        self.grid: OccupancyGrid = plan.grid(layout.obstacles)
        counts = _distribute(frames, layout.sequences)
        seqs: list[SyntheticSequence] = []
        start = START_NS
        for k, (spec, n) in enumerate(zip(layout.sequences, counts, strict=True)):
            poses, xy = self._poses(k, spec, n)
            if spec.kind == "robot":
                idx = plan.room_at(xy)
                areas = tuple(plan.rooms[int(i)].area for i in idx)
            else:
                areas = (plan.rooms[spec.room].area,) * n
            seqs.append(SyntheticSequence(self, k, spec, poses, xy, areas, start))
            start += n * FRAME_PERIOD_NS + SEQUENCE_GAP_NS
        self.sequences: tuple[SyntheticSequence, ...] = tuple(seqs)
        self.frame_count = sum(len(s) for s in seqs)
        seen: dict[str, None] = {}
        for s in seqs:
            for a in s.areas:
                seen.setdefault(a, None)
        self.areas: tuple[str, ...] = tuple(seen)
        self.eval_split: tuple[str, ...] = tuple(
            s.frame_names[i] for s in seqs for i in _spread(len(s), max(1, round(len(s) / 10)))
        )
        self.regions: RegionLayout | None = self._region_layout()
        self.min_box_pixels = max(1, round(MIN_BOX_PIXELS_640 * size[0] * size[1] / 307200))

    def __getstate__(self) -> dict[str, Any]:
        # Picklable (for process pools): the renderer is rebuilt on first use.
        state = self.__dict__.copy()
        state.pop("renderer", None)
        return state

    # -- construction helpers -------------------------------------------------

    def _seed_list(self, *extra: int) -> list[int]:
        return [self.seed, self._bindex, GENERATOR_VERSION, *extra]

    def _poses(self, k: int, spec: SequenceSpec, n: int) -> tuple[np.ndarray, np.ndarray]:
        rng = np.random.default_rng(self._seed_list(1, k))
        if spec.kind == "handheld":
            o = spec.orbit
            assert o is not None
            poses = handheld_poses(
                rng, n, o.center_xy, o.target_z, o.radius_m, o.height_m, o.arc_rad, o.start_rad
            )
            return poses, poses[:, :2, 3].copy()
        assert spec.waypoints is not None
        robot = spec.kind == "robot"
        xy, yaw = robot_base_poses(
            spec.waypoints,
            n,
            sway_rad=0.35 if robot else 0.15,
            phase=float(rng.uniform(0, 2 * np.pi)),
        )
        camera_mount = ROBOT_MOUNT if robot else WALK_MOUNT
        return base_transforms(xy, yaw) @ camera_mount, xy

    def _region_layout(self) -> RegionLayout | None:
        if self.building == "office":
            return self._grid_layout()
        frame_region: dict[str, int] = {}
        region_area: dict[int, str] = {}
        members: dict[int, list[int]] = {}  # sequence number -> its region ids
        xy: dict[str, np.ndarray] = {}
        next_id = 0
        for s in self.sequences:
            parts = s.spec.subsequences
            n = len(s)
            ids = list(range(next_id, next_id + parts))
            members[s.number] = ids
            for i, name in enumerate(s.frame_names):
                r = ids[min(i * parts // n, parts - 1)]
                frame_region[name] = r
                region_area[r] = s.areas[i]
                xy[name] = s.positions_xy[i]
            next_id += parts
        centroids = centroids_of(frame_region, xy)
        edges = EdgeSet(centroids)
        plan = self.layout.plan
        corridors = {s.spec.room: s for s in self.sequences if s.spec.kind == "walk"}
        for s in self.sequences:
            ids = members[s.number]
            if s.spec.kind == "walk":
                rect = plan.rooms[s.spec.room].rect
                direction = "right" if rect.width >= rect.depth else "up"
                for a, b in itertools.pairwise(ids):
                    edges.add(a, b, direction)
            else:
                for a, b in itertools.pairwise(ids):
                    edges.add(a, b)
        # Corridor junctions: join the closest segment regions of touching corridors.
        walk_list = list(corridors.values())
        for i, ca in enumerate(walk_list):
            for cb in walk_list[i + 1 :]:
                ra, rb = plan.rooms[ca.spec.room].rect, plan.rooms[cb.spec.room].rect
                if not _touch(ra, rb):
                    continue
                pa, pb = members[ca.number], members[cb.number]
                pairs = sorted(
                    (np.hypot(*np.subtract(centroids[a], centroids[b])), a, b)
                    for a in pa
                    for b in pb
                )
                for _, a, b in pairs:
                    if edges.add(a, b):
                        break
        # Doors: the room region nearest the door joins the corridor segment at the door.
        by_room = {s.spec.room: s for s in self.sequences}
        for door in plan.doors:
            room_seq, corr_seq = by_room.get(door.room), corridors.get(door.corridor)
            if room_seq is None or corr_seq is None:
                continue
            room_ids = sorted(
                members[room_seq.number],
                key=lambda r: np.hypot(*np.subtract(centroids[r], door.inside_xy)),
            )
            corr_ids = sorted(
                members[corr_seq.number],
                key=lambda r: np.hypot(*np.subtract(centroids[r], door.outside_xy)),
            )
            done = False
            for c in corr_ids[:2]:
                for r in room_ids:
                    if edges.add(r, c):
                        done = True
                        break
                if done:
                    break
        edges.connect_all()
        return RegionLayout(frame_region, region_area, edges.edges(), centroids)

    def _grid_layout(self) -> RegionLayout:
        """Office regions: the free floor cut into 5 m proto-regions, split by walls (PAPER.md 6).

        The cut is the one the exploration benchmark makes from views
        (:class:`RegionBuilder`), here from one view of the whole floor plan
        (furniture does not split a region); regions without a frame are
        dropped, a sliver the tour only crosses (fewer training frames than
        :data:`MIN_REGION_TRAIN_FRAMES` at the building's default frame count,
        in proportion at another) joins the region the robot drove to or
        from most, and the others are numbered in order of their first frame.
        """
        grid = self.layout.plan.grid()  # walls only: furniture does not split regions
        builder = RegionBuilder(grid, REGION_SIZE_M)
        builder.update(free_cells(grid))
        xy: dict[str, np.ndarray] = {}
        area_of: dict[str, str] = {}
        for s in self.sequences:
            for i, name in enumerate(s.frame_names):
                xy[name] = s.positions_xy[i]
                area_of[name] = s.areas[i]
        cells = grid.world_to_cell(np.array(list(xy.values())).reshape(-1, 2))
        raw = [int(k) for k in regions_at(builder.labels_, cells)]
        default = sum(max(s.spec.default_frames, s.spec.min_frames) for s in self.sequences)
        least = MIN_REGION_TRAIN_FRAMES * self.frame_count / max(default, 1)
        held_out = set(self.eval_split)
        merged = _merge_slivers(raw, [n not in held_out for n in xy], least)
        ids: dict[int, int] = {}
        frame_region = {
            name: ids.setdefault(merged[k], len(ids)) for name, k in zip(xy, raw, strict=True)
        }
        ids = {k: ids[m] for k, m in merged.items()}
        centroids = centroids_of(frame_region, xy)
        votes: dict[int, dict[str, int]] = {}
        for name, r in frame_region.items():
            v = votes.setdefault(r, {})
            v[area_of[name]] = v.get(area_of[name], 0) + 1
        region_area = {r: max(v, key=lambda a: (v[a], a)) for r, v in votes.items()}
        edges = EdgeSet(centroids)
        join_borders(edges, relabel(builder.labels_, ids), builder.proto_cells)
        # The robot drove from region to region: those are connected too.
        for s in self.sequences:
            route = [frame_region[n] for n in s.frame_names]
            for a, bb in itertools.pairwise(route):
                edges.add(a, bb)
        edges.connect_all()
        return RegionLayout(frame_region, region_area, edges.edges(), centroids)

    # -- rendering --------------------------------------------------------------

    @functools.cached_property
    def renderer(self) -> Renderer:
        """The renderer of this building (built on first use)."""
        if self.layout.lights is not None:
            return LabRenderer(
                self.geometry,
                self.camera,
                self.layout.lighting,
                self.kinect,
                self.layout.lights,
                SensorModel(),
                threads=self.threads,
                seed=self._seed_list(4),
            )
        return Renderer(
            self.geometry,
            self.camera,
            self.layout.lighting,
            self.kinect,
            threads=self.threads,
            seed=self._seed_list(4),
        )

    def true_depth_m(self, pose_map_camera: np.ndarray, camera: Camera) -> np.ndarray:
        """Exact depth (m) along the optical axis that ``camera`` sees at ``pose_map_camera``.

        Any camera, not only the building's own: a depth sensor beside the
        colour camera with other intrinsics, say. One ray per pixel centre
        (pinhole, no distortion, no sensor model); HxW float32, 0 = nothing hit.
        """
        renderer = Renderer(
            self.geometry,
            camera,
            self.layout.lighting,
            self.kinect,
            threads=self.threads,
            seed=self._seed_list(4),
            sparse=False,
        )
        _, z, _ = renderer.trace(np.asarray(pose_map_camera, dtype=np.float64))
        return z.reshape(camera.height, camera.width)

    def _render(self, seq: SyntheticSequence, index: int) -> SyntheticView:
        rng = np.random.default_rng(self._seed_list(2, seq.number, index))
        pose = seq.poses[index]
        # Auto-exposure drifts slowly (+-6 %, period 30 s) with a phase per sequence.
        phase = 2 * np.pi * ((self.seed * 0.618 + seq.number * 0.371) % 1.0)
        exposure = 1.0 + 0.06 * np.sin(2 * np.pi * index / 150.0 + phase)
        renderer = self.renderer
        if isinstance(renderer, LabRenderer):
            out = renderer.render(pose, rng, shot=self._shot(seq, index, float(exposure), phase))
        else:
            out = renderer.render(pose, rng, float(exposure))
        name = seq.frame_names[index]
        frame = Frame(
            name=name,
            stamp_ns=seq.stamps_ns[index],
            rgb=out.rgb,
            depth_mm=out.depth_mm,
            pose_map_camera=pose.copy(),
            gt_saliency=out.gt_saliency,
            gt_boxes=self._boxes(out.instance_id),
            area=seq.areas[index],
        )
        region = None if self.regions is None else self.regions.frame_region.get(name)
        return SyntheticView(
            frame, seq.name, index, out.instance_id, out.semantic, out.depth_true_m, region
        )

    def _shot(self, seq: SyntheticSequence, index: int, exposure: float, phase: float) -> Shot:
        """Exposure drift, white balance drift and camera motion of one frame (lab look).

        The motion is that of the trajectory at its default sampling (the
        robot's 0.5 m/s in the office): with fewer frames the same path is
        sampled more sparsely, but the camera still moves at the real speed.
        """
        t = index * FRAME_PERIOD_NS * 1e-9
        wb = 1.0 + 0.035 * np.sin(2 * np.pi * t / 45.0 + phase + np.array([0.0, 2.1, 4.2]))
        n = len(seq)
        if n < 2:
            return Shot(exposure, (float(wb[0]), float(wb[1]), float(wb[2])))
        a, c = max(index - 1, 0), min(index + 1, n - 1)
        dt = (c - a) * FRAME_PERIOD_NS * 1e-9 * max(seq.spec.default_frames, 1) / n
        pa, pc, pose = seq.poses[a], seq.poses[c], seq.poses[index]
        from scipy.spatial.transform import Rotation

        rotvec = Rotation.from_matrix(pa[:3, :3].T @ pc[:3, :3]).as_rotvec()
        omega = rotvec / dt  # camera frame of the previous pose ~ this one
        velocity = pose[:3, :3].T @ (pc[:3, 3] - pa[:3, 3]) / dt
        return Shot(
            exposure,
            (float(wb[0]), float(wb[1]), float(wb[2])),
            (float(omega[0]), float(omega[1]), float(omega[2])),
            (float(velocity[0]), float(velocity[1]), float(velocity[2])),
        )

    def _boxes(self, instance_id: np.ndarray) -> tuple[Box, ...]:
        from scipy.ndimage import find_objects

        top = len(self.objects)
        counts = np.bincount(instance_id.ravel(), minlength=top + 1)
        slices = find_objects(instance_id, max_label=top)
        boxes = []
        for inst in np.flatnonzero(counts >= self.min_box_pixels):
            obj = self._object_by_instance.get(int(inst))
            if obj is None or obj.semantic != OBJECT:
                continue
            sl = slices[inst - 1]
            boxes.append(
                Box(
                    float(sl[1].start),
                    float(sl[0].start),
                    float(sl[1].stop),
                    float(sl[0].stop),
                    label=obj.label,
                    instance=str(obj.instance),
                )
            )
        return tuple(boxes)

    # -- public API ------------------------------------------------------------

    def views(self) -> Iterator[SyntheticView]:
        """Every frame of every sequence in stamp order, rendered lazily."""
        for s in self.sequences:
            yield from s.views()

    def sequence(self, name: str) -> SyntheticSequence:
        """The sequence called ``name``."""
        for s in self.sequences:
            if s.name == name:
                return s
        known = ", ".join(s.name for s in self.sequences)
        msg = f"Building {self.building} has no sequence {name!r}; it has: {known}"
        raise DatasetError(msg)

    def view(self, frame_name: str) -> SyntheticView:
        """Render the frame called ``frame_name`` (``<sequence>/<sequence>_<n>``)."""
        seq_name, _, _rest = frame_name.partition("/")
        seq = self.sequence(seq_name)
        try:
            index = seq.frame_names.index(frame_name)
        except ValueError:
            msg = f"Sequence {seq_name} has no frame {frame_name!r} ({len(seq)} frames)"
            raise DatasetError(msg) from None
        return seq.view(index)

    def floor_plane_camera(self, view: SyntheticView) -> tuple[float, float, float, float]:
        """Plane (a, b, c, d) of the floor (table top in rooms) in the camera frame.

        Points p (m, optical frame) on the plane satisfy a x + b y + c z + d = 0;
        (a, b, c) is the unit normal pointing up, d > 0 is the camera height above it.
        """
        seq = self.sequence(view.sequence)
        pose = view.frame.pose_map_camera
        assert pose is not None
        n = pose[:3, :3].T @ np.array([0.0, 0.0, 1.0])
        d = float(pose[2, 3] - seq.support_z_m)
        return float(n[0]), float(n[1]), float(n[2]), d

    def scene_points(
        self, sequence_name: str, spacing_m: float = 0.01
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Point cloud of the room a sequence was recorded in (Washington v2 style).

        Surfaces are sampled uniformly at random, about one point per
        ``spacing_m`` squared, with the unlit albedo as colour.

        Returns:
            (points Nx3 float64 (m, map frame), colors Nx3 uint8 RGB,
            instance labels N int32, 0 = structure).
        """
        seq = self.sequence(sequence_name)
        plan = self.layout.plan
        rect = plan.rooms[seq.spec.room].rect if seq.spec.room >= 0 else plan.bounds
        clip = Rect(rect.x0 - 0.15, rect.y0 - 0.15, rect.x1 + 0.15, rect.y1 + 0.15)
        if spacing_m <= 0:
            msg = f"Expected a positive point spacing, but got {spacing_m} m"
            raise DatasetError(msg)
        rng = np.random.default_rng(self._seed_list(5, seq.number))
        meshes: list[tuple[int, np.ndarray, np.ndarray]] = []
        for i, part in enumerate(self.geometry.parts):
            lo, hi = part.vertices.min(0), part.vertices.max(0)
            if lo[0] >= clip.x1 or hi[0] <= clip.x0 or lo[1] >= clip.y1 or hi[1] <= clip.y0:
                continue
            verts, tris = part.vertices, part.triangles
            if len(verts) == 8 and (
                lo[0] < clip.x0 or hi[0] > clip.x1 or lo[1] < clip.y0 or hi[1] > clip.y1
            ):
                lo2 = np.maximum(lo, [clip.x0, clip.y0, -np.inf])
                hi2 = np.minimum(hi, [clip.x1, clip.y1, np.inf])
                verts, tris = box_mesh(lo2, hi2)
            meshes.append((i, verts.astype(np.float64), tris))
        area = sum(float(_areas(v, t).sum()) for _, v, t in meshes)
        if area / spacing_m**2 > MAX_SCENE_POINTS:
            msg = (
                f"Sequence {seq.name} of {self.building} would give {area / spacing_m**2:.3g} "
                f"points at {spacing_m} m spacing (at most {MAX_SCENE_POINTS:.0e}); "
                f"expected a spacing of at least {np.sqrt(area / MAX_SCENE_POINTS):.3f} m"
            )
            raise DatasetError(msg)
        pts_all: list[np.ndarray] = []
        tri_all: list[np.ndarray] = []
        for i, verts, tris in meshes:
            p, which = _sample_triangles(rng, verts, tris, spacing_m)
            # Clipped boxes keep the triangle order of box_mesh, so ids still map.
            pts_all.append(p)
            tri_all.append(self.geometry.tri_offset[i] + which)
        points = np.concatenate(pts_all)
        tri = np.concatenate(tri_all)
        albedo = self.geometry.albedo(points.astype(np.float32), tri)
        colors = np.clip(albedo * 255.0, 0, 255).astype(np.uint8)
        instance = self.geometry.instance[self.geometry.tri_part[tri]]
        return points, colors, instance.astype(np.int32)


def _empty_rooms(
    objects: list[SceneObject] | tuple[SceneObject, ...], share: float, rng: np.random.Generator
) -> tuple[int, ...]:
    """The rooms made empty: ``round(share x n)`` of the n rooms holding salient objects.

    Drawn with ``rng`` (the building's seed), so the same seed and share give
    the same rooms; every region of such a room then has no salient pixel.
    """
    if not 0.0 <= share <= 1.0:
        msg = f"Expected an empty-room share between 0 and 1, but got {share}"
        raise DatasetError(msg)
    rooms = sorted({o.room for o in objects if o.salient})
    k = round(share * len(rooms))
    if k == 0:
        return ()
    return tuple(sorted(int(r) for r in rng.choice(rooms, size=k, replace=False)))


def _touch(a: Rect, b: Rect) -> bool:
    eps = 1e-6
    return a.x0 <= b.x1 + eps and b.x0 <= a.x1 + eps and a.y0 <= b.y1 + eps and b.y0 <= a.y1 + eps


def _areas(verts: np.ndarray, tris: np.ndarray) -> np.ndarray:
    a, b, c = verts[tris[:, 0]], verts[tris[:, 1]], verts[tris[:, 2]]
    return np.asarray(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1))


def _sample_triangles(
    rng: np.random.Generator, verts: np.ndarray, tris: np.ndarray, spacing_m: float
) -> tuple[np.ndarray, np.ndarray]:
    a, b, c = verts[tris[:, 0]], verts[tris[:, 1]], verts[tris[:, 2]]
    area = _areas(verts, tris)
    total = float(area.sum())
    n = max(1, round(total / spacing_m**2))
    pick = rng.choice(len(tris), size=n, p=area / total)
    r1, r2 = rng.random(n), rng.random(n)
    flip = r1 + r2 > 1
    r1[flip], r2[flip] = 1 - r1[flip], 1 - r2[flip]
    pts = a[pick] + r1[:, None] * (b - a)[pick] + r2[:, None] * (c - a)[pick]
    return pts, pick


def _merge_slivers(route: list[int], train: list[bool], least: float) -> dict[int, int]:
    """Raw region id -> the region it belongs to once slivers are merged.

    Args:
        route: raw region of every frame, in the order the robot drove.
        train: whether each frame is a training frame (not held out).
        least: training frames a region needs to stay on its own.

    The smallest region under ``least`` joins the neighbour it shares most
    consecutive frames with (the nearest in the route where it shares none),
    until every region has ``least`` or only one is left.
    """
    owner = {k: k for k in route}
    while True:
        seq = [owner[k] for k in route]
        counts: dict[int, int] = {}
        for k, t in zip(seq, train, strict=True):
            counts[k] = counts.get(k, 0) + int(t)
        small = min(counts, key=lambda k: (counts[k], k))
        if len(counts) < 2 or counts[small] >= least:
            return owner
        links: dict[int, int] = {}
        for a, b in itertools.pairwise(seq):
            if a != b and small in (a, b):
                other = b if a == small else a
                links[other] = links.get(other, 0) + 1
        if links:
            target = max(links, key=lambda k: (links[k], counts[k], -k))
        else:
            at = seq.index(small)
            target = next(
                seq[i]
                for i in sorted(range(len(seq)), key=lambda i: abs(i - at))
                if seq[i] != small
            )
        for k, v in owner.items():
            if v == small:
                owner[k] = target


def _spread(n: int, m: int) -> list[int]:
    """``m`` indices spread evenly over range(n)."""
    return sorted({min(n - 1, int((k + 0.5) * n / m)) for k in range(m)})


def _distribute(total: int | None, specs: list[SequenceSpec]) -> list[int]:
    """Frames per sequence: proportional to the defaults, at least each minimum."""
    defaults = np.array([s.default_frames for s in specs], dtype=float)
    minima = np.array([s.min_frames for s in specs])
    if total is None:
        return [int(v) for v in np.maximum(defaults.astype(int), minima)]
    if total < minima.sum():
        msg = f"Expected at least {int(minima.sum())} frames for this building, but got {total}"
        raise DatasetError(msg)
    spare = total - minima.sum()
    share = defaults / defaults.sum() * spare
    extra = np.floor(share).astype(int)
    order = np.argsort(-(share - extra), kind="stable")
    extra[order[: spare - extra.sum()]] += 1
    return [int(v) for v in minima + extra]


def generate(
    building: str,
    frames: int | None = None,
    seed: int = 0,
    size: tuple[int, int] = (640, 480),
    *,
    threads: int = 1,
    style: str = DEFAULT_STYLE,
    empty_share: float = 0.0,
) -> SyntheticBuilding:
    """Build a synthetic building (scene, trajectories, ground truth); renders nothing yet.

    Args:
        building: one of :data:`BUILDINGS`.
        frames: total frame count, spread over the sequences (None: the default
            of the building: office 4000, room 300, short-corridor ~1050,
            long-corridor ~2780).
        seed: the same seed and generator version give identical arrays.
        size: image (width, height) in pixels.
        threads: Embree threads for rendering (1 = one core, 0 = all).
        style: the look, one of :data:`STYLES`; ``plain`` gives the arrays of
            the earlier generator, ``lab`` dresses the same plan, trajectories
            and plain objects (docs/synth.md).
        empty_share: share of the rooms holding salient objects whose salient
            objects are removed (uninformative rooms: their regions have no
            salient pixel; beyond the paper, for the exploration benchmark's
            sweep), rounded to whole rooms and chosen with ``seed``; 0 = none.
    """
    if building not in TEMPLATES:
        msg = f"Unknown building {building!r}; expected one of: {', '.join(BUILDINGS)}"
        raise DatasetError(msg)
    if size[0] < 16 or size[1] < 12:
        msg = f"Expected an image size of at least 16x12 px, but got {size[0]}x{size[1]}"
        raise DatasetError(msg)
    if frames is not None and frames < 1:
        msg = f"Expected a positive frame count, but got {frames}"
        raise DatasetError(msg)
    if style not in STYLES:
        msg = f"Unknown style {style!r}; expected one of: {', '.join(STYLES)}"
        raise DatasetError(msg)
    index = BUILDINGS.index(building)
    rng = np.random.default_rng([seed, index, GENERATOR_VERSION, 0])
    decor = None
    if style != "plain":
        decor = np.random.default_rng([seed, index, GENERATOR_VERSION, 6, STYLES.index(style)])
    layout = TEMPLATES[building](rng, decor)
    return SyntheticBuilding(
        layout, seed, frames, (int(size[0]), int(size[1])), threads, style, empty_share
    )


__all__ = [
    "BUILDINGS",
    "DEFAULT_STYLE",
    "FRAME_PERIOD_NS",
    "GENERATOR_VERSION",
    "START_NS",
    "STYLES",
    "SyntheticBuilding",
    "SyntheticSequence",
    "SyntheticView",
    "generate",
]
