"""Benchmark of ``convert --estimate-poses`` against a reference trajectory (issue 14, item 11).

Open3D's RGB-D test frames (and their reference trajectory) come from
Open3D's data server, which this machine cannot reach, and the installed
open3d package ships none; so the frames are the generator's, rendered at
640x480 along a hand-held path, with their exact poses as the reference.

Figures, for the estimator at full resolution (the default), with the old
320-px downscale (``OdometryParams(odometry_width_px=320)``), and for Open3D's
own hybrid RGB-D odometry frame to frame at full resolution (the reference
method: no keyframes, no checks):

- error per step: median over consecutive frames of the relative pose error
  (translation cm, rotation deg), what the issue measured on Open3D's frames;
- drift: median translation error of the whole trajectory relative to its
  first pose (cm), and the end-point error in % of the path length;
- frames per CPU second (one process).

Targets: the default's error per step at most the downscale's (full
resolution must be at least as accurate), and its end-point error at most
Open3D's plain chaining's (the keyframes are there to reduce drift).

Usage::

    .venv/bin/python benchmarks/pose_estimation.py            # 40 frames of the room, 640x480
    .venv/bin/python benchmarks/pose_estimation.py --quick    # the 40 frames at 320x240
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import numpy as np

from rliac_data.converters.pose_estimation import (
    OdometryParams,
    PoseEstimator,
    open3d_chain,
    translation_drift,
)
from rliac_data.geometry import invert

OPEN3D = "open3d hybrid odometry, frame to frame"


def _rotation_deg(t: np.ndarray) -> float:
    cos = np.clip((np.trace(t[:3, :3]) - 1.0) / 2.0, -1.0, 1.0)
    return float(np.degrees(np.arccos(cos)))


def step_errors(estimated: np.ndarray, truth: np.ndarray) -> tuple[float, float, float, float]:
    """(median step error cm, median step error deg, mean step motion cm, deg)."""
    t_err, r_err, t_mot, r_mot = [], [], [], []
    for k in range(1, len(truth)):
        ref = invert(truth[k - 1]) @ truth[k]
        est = invert(estimated[k - 1]) @ estimated[k]
        d = invert(ref) @ est
        t_err.append(100 * float(np.linalg.norm(d[:3, 3])))
        r_err.append(_rotation_deg(d))
        t_mot.append(100 * float(np.linalg.norm(ref[:3, 3])))
        r_mot.append(_rotation_deg(ref))
    return (
        statistics.median(t_err),
        statistics.median(r_err),
        statistics.fmean(t_mot),
        statistics.fmean(r_mot),
    )


def end_error_percent(estimated: np.ndarray, truth: np.ndarray) -> float:
    """End-point translation error relative to the first pose, in % of the path length."""
    est = invert(estimated[0]) @ estimated[-1]
    ref = invert(truth[0]) @ truth[-1]
    path = float(np.linalg.norm(np.diff(truth[:, :3, 3], axis=0), axis=1).sum())
    return 100 * float(np.linalg.norm(est[:3, 3] - ref[:3, 3])) / path


def run_estimator(
    frames: list[Any], camera: Any, params: OdometryParams
) -> tuple[np.ndarray, float]:
    """Poses of the estimator and its CPU seconds."""
    estimator = PoseEstimator(camera, params)
    start = time.process_time()
    poses = [estimator.update(f.rgb, f.depth_mm) for f in frames]
    return np.stack(poses), time.process_time() - start


def run_open3d(frames: list[Any], camera: Any) -> tuple[np.ndarray, float]:
    """Open3D's hybrid RGB-D odometry chained frame to frame (full resolution), timed."""
    start = time.process_time()
    poses = open3d_chain([(f.rgb, f.depth_mm) for f in frames], camera)
    return poses, time.process_time() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=40)
    parser.add_argument("--size", default="640x480")
    parser.add_argument("--building", default="room")
    parser.add_argument("--quick", action="store_true", help="the same frames at 320x240")
    args = parser.parse_args()
    if args.quick:  # fewer frames would be farther apart (the recording is spread over them):
        args.size = "320x240"  # 16 made 53 cm steps, past the estimator's 0.5 m a frame
    width, height = (int(v) for v in args.size.split("x"))
    from rliac_data.synth import generate

    building = generate(args.building, frames=args.frames, seed=0, size=(width, height))
    views = list(building.views())
    sequence = views[0].sequence
    frames = [v.frame for v in views if v.sequence == sequence]
    truth = np.stack([f.pose_map_camera for f in frames])
    camera = building.camera
    print(
        f"{len(frames)} generated frames of {args.building}/{sequence} at {width}x{height}, "
        "reference: the generator's exact poses (Open3D's test frames cannot be downloaded here)"
    )
    runs = {
        "estimator, full resolution (default)": run_estimator(frames, camera, OdometryParams()),
        "estimator, 320-px downscale (old)": run_estimator(
            frames, camera, OdometryParams(odometry_width_px=320)
        ),
        OPEN3D: run_open3d(frames, camera),
    }
    results, ends = {}, {}
    for label, (poses, cpu) in runs.items():
        t_err, r_err, t_mot, r_mot = step_errors(poses, truth)
        drift, path = translation_drift(poses, truth)
        end = end_error_percent(poses, truth)
        results[label], ends[label] = t_err, end
        print(
            f"{label:40s} step error {t_err:.2f} cm / {r_err:.2f} deg "
            f"(mean step {t_mot:.1f} cm / {r_mot:.1f} deg), drift median {100 * drift:.2f} cm, "
            f"end {end:.2f}% of {path:.1f} m, {len(frames) / cpu:.1f} frames per CPU s"
        )
    full = results["estimator, full resolution (default)"]
    down = results["estimator, 320-px downscale (old)"]
    verdict = "met" if full <= down else "NOT met"
    print(f"step error full / downscale: {full / down:.2f} (target <= 1.0: {verdict})")
    ours, chained = ends["estimator, full resolution (default)"], ends[OPEN3D]
    verdict = "met" if ours <= chained else "NOT met"
    print(
        f"end-point error ours / open3d chaining: {ours / chained:.2f} (target <= 1.0: {verdict})"
    )


if __name__ == "__main__":
    main()
