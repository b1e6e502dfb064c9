"""Depth segmentation against synthetic ground truth: precision, recall, plane error, speed.

Targets (issue 5), on the synthetic office (floor profile) and room (tabletop
profile) buildings, about 50 frames each at 640x480, evenly spaced along
each building's recording and segmented in order (plane tracking on):

- precision of 'salient' pixels against the ground truth >= 0.95 (pixels the
  ground truth ignores do not count);
- recall over ground-truth salient pixels that have valid depth within the
  profile's range and whose object is cut neither by the image border band nor
  by the far end of the range (one of its pixels reads within ``border_range_m``
  of ``max_range_m`` or beyond it), the two cuts the method's ``border``
  filter rejects, >= 0.80
  (pixels without a depth reading, e.g. the generator's black and chrome
  objects, never count: depth cannot see them). The same recall is printed
  split by the object's support (generator truth): objects standing on the
  major plane (the floor, the table top of a room sequence) and objects
  standing elsewhere, e.g. the lab look's stools and bags on a room's floor,
  below the table top that the ``tabletop`` profile segments above, which the
  method's one major plane cannot find (docs/benchmarks.md; ``support_planes =
  "all"`` clusters them). The target is on
  the whole recall;
- major plane error < 2 cm: mean |distance| of the true plane's visible
  points (exact depth) to the found plane, averaged over frames;
- speed <= 50 ms a 640x480 frame on one core (the robot's 5 Hz budget is 200 ms).

Each building is measured twice: with the profile as it is (``support_planes =
"major"``, the paper's one tracked plane, the figures the reproduction quotes)
and with ``support_planes = "all"`` (objects above every support plane: the
floor around the room's table as well), the option issue 22 asks for;
``--support-planes major`` or ``all`` measures one of them.

Run: ``.venv/bin/python benchmarks/segmentation.py [--quick] [--frames N] [--style plain]
[--support-planes major|all|both]``.
``--corridors`` instead counts the corridor frames that get a salient pixel
(short and long corridor, office; 160x120, seed 29, the issue's command):
corridors hold nothing to learn, target >= 99 % of them without.
Segmentation runs with one thread (OMP_NUM_THREADS=1, set before the imports);
times are the process CPU time of each call, i.e. one core's work.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import dataclasses
import itertools
import time
from dataclasses import dataclass, field

import numpy as np

PRECISION_TARGET = 0.95
RECALL_TARGET = 0.80
PLANE_TARGET_M = 0.02
SPEED_TARGET_MS = 50.0
BUDGET_MS = 200.0
#: share of corridor frames without a salient pixel (issue 22).
CORRIDOR_TARGET = 0.99
#: (building, profile, semantic code of the major plane).
CASES = (("office", "floor", "FLOOR"), ("room", "tabletop", "TABLE"))


@dataclass
class Tally:
    """Counts over the frames of one building."""

    tp: int = 0
    fp: int = 0
    eligible: int = 0
    found: int = 0
    #: eligible / found pixels of objects standing on the major plane's support.
    eligible_on_plane: int = 0
    found_on_plane: int = 0
    #: salient pixels off the border band without valid depth (not eligible).
    no_depth: int = 0
    #: valid pixels of objects cut by the far end of the range (not eligible).
    far_cut: int = 0
    #: eligible / missed pixels per object label, objects standing elsewhere.
    off_plane: dict[str, list[int]] = field(default_factory=dict)
    frames: int = 0
    no_plane: int = 0
    plane_errors_m: list[float] = field(default_factory=list)
    times_ms: list[float] = field(default_factory=list)
    wall_ms: list[float] = field(default_factory=list)
    warnings: dict[str, int] = field(default_factory=dict)
    rejected: dict[str, int] = field(default_factory=dict)

    @property
    def precision(self) -> float:
        return self.tp / max(self.tp + self.fp, 1)

    @property
    def recall(self) -> float:
        return self.found / max(self.eligible, 1)

    @property
    def recall_on_plane(self) -> float:
        return self.found_on_plane / max(self.eligible_on_plane, 1)

    @property
    def recall_off_plane(self) -> float:
        eligible = self.eligible - self.eligible_on_plane
        return (self.found - self.found_on_plane) / max(eligible, 1)


def evaluate(
    building: str,
    profile: str,
    support: str,
    frames: int,
    size: tuple[int, int],
    use_pose: bool = True,
    style: str | None = None,
    support_planes: str = "major",
) -> Tally:
    """Segment ``frames`` evenly spaced frames of ``building`` and count against ground truth."""
    import open3d  # noqa: F401  (imported before the first timed call)

    from rliac_data.schema import GT_NOT_SALIENT, GT_SALIENT, SALIENT
    from rliac_data.segmentation import SegmentationParams, Segmenter, up_from_pose
    from rliac_data.segmentation.mask import border_band
    from rliac_data.synth import labels
    from rliac_data.synth.building import DEFAULT_STYLE, generate

    b = generate(building, seed=0, size=size, style=style or DEFAULT_STYLE)
    params = dataclasses.replace(SegmentationParams.profile(profile), support_planes=support_planes)
    code = getattr(labels, support)
    band = border_band(size[1], size[0], params.border_px)
    tally = Tally()
    far_mm = 1000.0 * (params.max_range_m - params.border_range_m)
    # lowest point of each instance's bounding box (map z, m); 0 = structure
    bottom_z = np.full(max(o.instance for o in b.objects) + 1, np.nan)
    labels_of = {o.instance: o.label for o in b.objects}
    for o in b.objects:
        bottom_z[o.instance] = o.center_m[2] - o.size_m[2] / 2
    total = sum(len(s) for s in b.sequences)
    per_seq = [max(1, round(frames * len(s) / total)) for s in b.sequences]
    for seq, n in zip(b.sequences, per_seq, strict=True):
        seg = Segmenter(b.camera, params)
        # objects whose base lies within the plane's inlier band of the support
        on_support = np.abs(bottom_z - seq.support_z_m) <= params.plane_threshold_m
        for index in np.linspace(0, len(seq) - 1, n).round().astype(int):
            view = seq.view(int(index))
            frame = view.frame
            assert frame.pose_map_camera is not None and frame.gt_saliency is not None
            up = up_from_pose(frame.pose_map_camera) if use_pose else None
            # CPU time of this process: with one thread it is the one-core cost,
            # and unlike wall time it does not grow when other jobs share the cores.
            start, wall = time.process_time(), time.perf_counter()
            result = seg(frame.depth_mm, up_camera=up)
            tally.times_ms.append(1000.0 * (time.process_time() - start))
            tally.wall_ms.append(1000.0 * (time.perf_counter() - wall))
            tally.frames += 1
            gt, salient = frame.gt_saliency, result.mask == SALIENT
            tally.tp += int(np.count_nonzero(salient & (gt == GT_SALIENT)))
            tally.fp += int(np.count_nonzero(salient & (gt == GT_NOT_SALIENT)))
            depth = frame.depth_mm
            valid = (depth > 0) & (depth <= params.max_range_m * 1000.0)
            objects = gt == GT_SALIENT
            # objects cut by the image border band or by the far end of the range
            # (a reading within border_range_m of max_range_m, or beyond it): the
            # method rejects both as `border`, so neither can count as a miss
            touching = np.unique(view.instance_id[band & objects])
            cut = np.unique(view.instance_id[objects & ~band & (depth >= far_mm)])
            cut = np.setdiff1d(cut, touching)
            off_border = objects & ~np.isin(view.instance_id, touching)
            far_cut = off_border & np.isin(view.instance_id, cut)
            tally.far_cut += int(np.count_nonzero(far_cut & valid))
            off_border &= ~far_cut
            eligible = off_border & valid
            tally.no_depth += int(np.count_nonzero(off_border & ~valid))
            tally.eligible += int(np.count_nonzero(eligible))
            tally.found += int(np.count_nonzero(eligible & salient))
            on_plane_object = eligible & on_support[view.instance_id]
            tally.eligible_on_plane += int(np.count_nonzero(on_plane_object))
            tally.found_on_plane += int(np.count_nonzero(on_plane_object & salient))
            elsewhere = eligible & ~on_plane_object
            for inst in np.unique(view.instance_id[elsewhere]):
                px = elsewhere & (view.instance_id == inst)
                row = tally.off_plane.setdefault(labels_of[int(inst)], [0, 0])
                row[0] += int(np.count_nonzero(px))
                row[1] += int(np.count_nonzero(px & ~salient))
            for w in result.warnings:
                tally.warnings[w] = tally.warnings.get(w, 0) + 1
            for c in result.candidates:
                key = c.rejected_by or "kept"
                tally.rejected[key] = tally.rejected.get(key, 0) + 1
            if result.plane_camera is None:
                tally.no_plane += 1
                continue
            true_depth = view.depth_true_m
            on_plane = (
                (view.semantic == code) & (true_depth > 0) & (true_depth <= params.max_range_m)
            )
            if not on_plane.any():
                continue
            points = b.camera.backproject(true_depth)[on_plane]
            a = np.asarray(result.plane_camera)
            tally.plane_errors_m.append(float(np.mean(np.abs(points @ a[:3] + a[3]))))
    return tally


@dataclass
class CorridorTally:
    """Corridor frames of one building: how many get salient pixels from the segmentation."""

    frames: int = 0
    salient: int = 0
    #: frames with salient pixels that are not on a ground-truth object.
    false: int = 0
    #: frames whose ground truth has an object (seen through a door).
    truth: int = 0


def corridors(building: str, size: tuple[int, int], step: int, seed: int) -> CorridorTally:
    """Segment every ``step``-th frame of the building's sequences that holds corridor frames.

    Every frame is segmented in order (the plane is tracked); only the
    corridor frames (area ``corridor``) are counted.
    """
    from rliac_data.schema import GT_SALIENT, SALIENT
    from rliac_data.segmentation import SegmentationParams, Segmenter, up_from_pose
    from rliac_data.synth.building import generate

    b = generate(building, seed=seed, size=size)
    params = SegmentationParams.profile(b.profile)
    tally = CorridorTally()
    for seq in b.sequences:
        if "corridor" not in seq.areas:
            continue
        seg = Segmenter(b.camera, params)
        for index in range(0, len(seq), step):
            if seq.areas[index] != "corridor" and seq.spec.kind == "robot":
                continue
            frame = seq.view(index).frame
            assert frame.pose_map_camera is not None and frame.gt_saliency is not None
            salient = seg(frame.depth_mm, up_camera=up_from_pose(frame.pose_map_camera)).mask
            salient = salient == SALIENT
            if seq.areas[index] != "corridor":
                continue
            objects = frame.gt_saliency == GT_SALIENT
            tally.frames += 1
            tally.truth += int(objects.any())
            tally.salient += int(salient.any())
            tally.false += int((salient & ~objects).any())
    return tally


def main() -> None:
    from rliac_data.synth import STYLES

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="15 frames a building")
    parser.add_argument("--frames", type=int, default=50, help="frames a building (default 50)")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument(
        "--no-pose",
        action="store_true",
        help="do not give the up direction from the pose (as for Washington scenes)",
    )
    parser.add_argument(
        "--style",
        choices=STYLES,
        default=None,
        help="look of the synthetic buildings (default: the generator's, the lab look)",
    )
    parser.add_argument(
        "--support-planes",
        choices=("major", "all", "both"),
        default="both",
        help="the profile's one major plane (the paper), every support plane, or both (default)",
    )
    parser.add_argument(
        "--corridors",
        action="store_true",
        help="only the corridor frames of every building with a corridor (160x120, seed 29)",
    )
    args = parser.parse_args()
    if args.corridors:
        print_corridors(3 if args.quick else 1)
        return
    frames = 15 if args.quick else args.frames
    size = (args.width, args.height)
    pose = "without" if args.no_pose else "with"
    print(
        f"depth segmentation, {frames} frames a building at {size[0]}x{size[1]}, one thread,"
        f" {pose} the up direction from the pose, {args.style or 'default'} look"
    )
    all_times: list[float] = []
    modes = ("major", "all") if args.support_planes == "both" else (args.support_planes,)
    for (building, profile, support), mode in itertools.product(CASES, modes):
        t = evaluate(
            building,
            profile,
            support,
            frames,
            size,
            use_pose=not args.no_pose,
            style=args.style,
            support_planes=mode,
        )
        if mode == "major":
            all_times += t.times_ms
        plane = float(np.mean(t.plane_errors_m)) if t.plane_errors_m else float("nan")
        worst = float(np.max(t.plane_errors_m)) if t.plane_errors_m else float("nan")
        what = "the paper's one major plane" if mode == "major" else "every support plane"
        print(
            f"\n{building} ({profile} profile, support_planes = {mode!r}: {what}):"
            f" {t.frames} frames"
        )
        print(
            f"  precision of salient pixels   {t.precision:.3f}  target >= {PRECISION_TARGET}"
            f"  ratio {t.precision / PRECISION_TARGET:.2f}  ({t.tp} tp, {t.fp} fp px)"
        )
        print(
            f"  recall (valid, off border)    {t.recall:.3f}  target >= {RECALL_TARGET}"
            f"  ratio {t.recall / RECALL_TARGET:.2f}  ({t.found} of {t.eligible} px;"
            f" {t.no_depth} px without valid depth, {t.far_cut} px of objects cut by the far"
            " limit not counted)"
        )
        off = t.eligible - t.eligible_on_plane
        print(
            f"    objects on the major plane    {t.recall_on_plane:.3f}"
            f"  ({t.found_on_plane} of {t.eligible_on_plane} px)"
        )
        kinds = ", ".join(
            f"{label} {missed} of {n} missed"
            for label, (n, missed) in sorted(t.off_plane.items(), key=lambda kv: -kv[1][1])
        )
        elsewhere = f"{t.recall_off_plane:.3f}  ({t.found - t.found_on_plane} of {off} px"
        print(
            f"    objects standing elsewhere    {elsewhere + ': ' + kinds + ')' if off else 'none'}"
        )
        print(
            f"  plane error mean              {100 * plane:.2f} cm  target < {100 * PLANE_TARGET_M:.0f}"
            f" cm  ratio {plane / PLANE_TARGET_M:.2f}  (worst frame {100 * worst:.2f} cm,"
            f" {t.no_plane} frames without plane)"
        )
        med = float(np.median(t.times_ms))
        print(
            f"  time per frame median         {med:.1f} ms  (p90 {np.percentile(t.times_ms, 90):.1f}"
            f" ms)  ratio to 50 ms target {med / SPEED_TARGET_MS:.2f},"
            f" to 200 ms budget {med / BUDGET_MS:.2f}"
        )
        print(f"  wall time per frame median    {np.median(t.wall_ms):.1f} ms (shared machine)")
        print(f"  candidates: {dict(sorted(t.rejected.items()))}")
        print(f"  warnings: {dict(sorted(t.warnings.items())) or 'none'}")
    if not all_times:
        return
    med = float(np.median(all_times))
    print(
        f"\nall frames (support_planes 'major'): median {med:.1f} ms, mean {np.mean(all_times):.1f} ms a frame;"
        f" ratio to 50 ms target {med / SPEED_TARGET_MS:.2f}, to 200 ms (5 Hz) budget"
        f" {med / BUDGET_MS:.2f}"
    )


def print_corridors(step: int) -> None:
    """Issue 22: corridor frames should get no salient pixel (target: at least 99 %)."""
    print(f"corridor frames with salient pixels, 160x120, seed 29, every {step}. frame")
    for building in ("short-corridor", "long-corridor", "office"):
        t = corridors(building, (160, 120), step, 29)
        empty = 1 - t.salient / max(t.frames, 1)
        print(
            f"  {building:15s} {t.salient:4d} of {t.frames:4d} frames with salient pixels;"
            f" {100 * empty:5.1f} % without (target >= {100 * CORRIDOR_TARGET:.0f} %);"
            f" {t.false} with salient pixels off ground-truth objects;"
            f" {t.truth} frames see an object (through a door)"
        )


if __name__ == "__main__":
    main()
