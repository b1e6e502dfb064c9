"""Benchmark of depth registered to colour against the colour camera's own depth (issue 26).

The generator renders the short corridor from a colour camera (320x240, fx
300 px) and from a depth camera beside it with its own intrinsics, coarser
(256x192, fx 180 px) and finer (480x360, fx 420 px) than the colour one, at
two baselines (1.5 cm, a RealSense D435's, and 4.5 cm), turned by under half
a degree. Depth is the exact ray-cast depth rounded to mm (no sensor noise:
the figures are the method's, not a sensor's). Per case, over the frames:

- accuracy: share of the pixels where both have a value within 1 % (or 1 mm)
  of the colour camera's own depth (target >= 98 %);
- coverage: registered pixels over the colour camera's valid pixels, with
  and without the hole fill (target >= 90 % with it);
- median and 99th percentile of the relative error where both have a value;
- smeared: values in occlusion shadows (colour pixels whose point the depth
  camera does not see) that match no surface within 1 px, in % of the shadow;
- ms per 640x480 frame of :class:`DepthRegistration` (one core).

Usage::

    .venv/bin/python benchmarks/registration.py           # 12 frames per case
    .venv/bin/python benchmarks/registration.py --quick   # 3 frames per case
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.spatial.transform import Rotation

from rliac_data.camera import Camera
from rliac_data.ros.registration import DepthRegistration
from rliac_data.synth import generate

COLOUR = Camera(width=320, height=240, fx=300.0, fy=300.0, cx=161.3, cy=118.7)
DEPTH = {
    "coarser": Camera(width=256, height=192, fx=180.0, fy=180.0, cx=128.7, cy=94.7),
    "finer": Camera(width=480, height=360, fx=420.0, fy=420.0, cx=240.7, cy=178.7),
}


def colour_from_depth(baseline_m: float) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = Rotation.from_euler("xyz", [0.3, -0.4, 0.2], degrees=True).as_matrix()
    t[:3, 3] = (-baseline_m, 0.002, 0.001)
    return t


def hidden_from(truth: np.ndarray, seen: np.ndarray, depth: Camera, t: np.ndarray) -> np.ndarray:
    """Colour pixels whose surface point the depth camera does not see."""
    p = COLOUR.backproject(truth / 1000.0).reshape(-1, 3)
    back = np.linalg.inv(t)
    p = p @ back[:3, :3].T + back[:3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.rint(depth.fx * p[:, 0] / p[:, 2] + depth.cx)
        v = np.rint(depth.fy * p[:, 1] / p[:, 2] + depth.cy)
    inside = (p[:, 2] > 0) & (u >= 0) & (u < depth.width) & (v >= 0) & (v < depth.height)
    z = np.zeros(len(p))
    z[inside] = seen[v[inside].astype(int), u[inside].astype(int)] / 1000.0
    return ((~inside | ((z > 0) & (z < 0.98 * p[:, 2]))) & (truth.reshape(-1) > 0)).reshape(
        truth.shape
    )


def near_surface(r: np.ndarray, t: np.ndarray) -> np.ndarray:
    h, w = t.shape
    padded = np.pad(t, 1)
    rr = np.maximum(r, 1.0)
    near = np.zeros((h, w), bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            n = padded[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w]
            near |= (n > 0) & (np.abs(n - rr) <= 0.01 * rr)
    return near


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 frames per case")
    args = parser.parse_args()
    frames = 3 if args.quick else 12
    # the short corridor needs at least 30 frames; the cases use the first `frames` poses
    building = generate("short-corridor", frames=max(30, 4 * frames), seed=0, size=(160, 120))
    poses = [p for s in building.sequences for p in s.poses][:frames]
    print(f"{len(poses)} frames per case, colour 320x240 fx 300 px")
    print("case              accuracy  coverage (no fill)  rel. error med / p99  smeared")
    for baseline in (0.015, 0.045):
        t = colour_from_depth(baseline)
        for kind, depth in DEPTH.items():
            reg = DepthRegistration(depth, COLOUR, t)
            bare = DepthRegistration(depth, COLOUR, t, max_gap=0)
            ok = both_n = valid_n = cov_bare = hid_n = smear_n = 0
            rel: list[np.ndarray] = []
            for pose in poses:
                truth = np.rint(building.true_depth_m(pose, COLOUR) * 1000)
                seen = np.rint(building.true_depth_m(pose @ t, depth) * 1000).astype(np.uint16)
                r = reg(seen).astype(np.float64)
                both = (r > 0) & (truth > 0)
                close = np.abs(r - truth) <= np.maximum(1.0, 0.01 * truth)
                ok += int((close & both).sum())
                both_n += int(both.sum())
                valid_n += int((truth > 0).sum())
                cov_bare += int(((bare(seen) > 0) & (truth > 0)).sum())
                rel.append(np.abs(r - truth)[both] / truth[both])
                hidden = hidden_from(truth, seen, depth, t)
                hid_n += int(hidden.sum())
                smear_n += int((hidden & (r > 0) & ~close & ~near_surface(r, truth)).sum())
            err = np.concatenate(rel)
            print(
                f"{kind:<7} {100 * baseline:.1f} cm    {100 * ok / both_n:6.2f} %  "
                f"{100 * both_n / valid_n:6.2f} % ({100 * cov_bare / valid_n:5.1f} %)     "
                f"{100 * np.median(err):.2f} % / {100 * np.percentile(err, 99):.2f} %     "
                f"{100 * smear_n / max(hid_n, 1):.2f} % of {hid_n} px"
            )
    big = Camera(width=640, height=480, fx=615.0, fy=615.0, cx=320.0, cy=240.0)
    small = Camera(width=640, height=480, fx=385.0, fy=385.0, cx=321.0, cy=238.0)
    reg = DepthRegistration(small, big, colour_from_depth(0.015))
    depth = np.random.default_rng(0).integers(500, 5000, (480, 640)).astype(np.uint16)
    reg(depth)
    start = time.perf_counter()
    for _ in range(20):
        reg(depth)
    ms = 1000 * (time.perf_counter() - start) / 20
    print(f"640x480 fx 385 -> 640x480 fx 615 (the issue's RealSense): {ms:.1f} ms per frame")


if __name__ == "__main__":
    main()
