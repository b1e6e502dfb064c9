"""Depth registered to colour against a known answer: the colour camera's own rendered depth.

The generator renders one building twice per frame: from a colour camera and
from a depth camera 4.5 cm beside it (slightly turned) with other
intrinsics, both ways round (depth focal length below and above the
colour one). rosbags writes the RealSense layout (realsense-ros 4.x topics,
Humble types): colour + its camera_info, depth 16UC1 + its camera_info in
``camera_depth_optical_frame``, ``/tf_static``. The converter must find the
profile by itself, register depth through the two camera_infos and tf, and
give back what the colour camera itself saw.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from foreign.camera_bags import LAYOUTS, camera_bag
from scipy.spatial.transform import Rotation

from rliac_data.camera import Camera
from rliac_data.cli import main
from rliac_data.converters import ConvertOptions
from rliac_data.converters.run import run_conversion
from rliac_data.mcap.reader import open_dataset
from rliac_data.schema import DEPTH_METADATA_NAME
from rliac_data.synth import SyntheticBuilding, generate

COLOUR = Camera(
    width=320, height=240, fx=300.0, fy=300.0, cx=161.3, cy=118.7,
    frame_id="camera_color_optical_frame",
)  # fmt: skip
#: Depth cameras with a focal length below and above the colour one (fields of view wider).
DEPTH = {
    "coarser": Camera(
        width=256, height=192, fx=180.0, fy=180.0, cx=128.7, cy=94.7,
        frame_id="camera_depth_optical_frame",
    ),
    "finer": Camera(
        width=480, height=360, fx=420.0, fy=420.0, cx=240.7, cy=178.7,
        frame_id="camera_depth_optical_frame",
    ),
}  # fmt: skip
FRAMES = (0, 3, 6)


def colour_from_depth() -> np.ndarray:
    """``T_colour_depth``: 4.5 cm to the side, a little up and back, turned by under half a degree."""
    t = np.eye(4)
    t[:3, :3] = Rotation.from_euler("xyz", [0.3, -0.4, 0.2], degrees=True).as_matrix()
    t[:3, 3] = (-0.045, 0.002, 0.001)
    return t


@cache
def building() -> SyntheticBuilding:
    return generate("short-corridor", frames=40, seed=0, size=(160, 120))


@cache
def renders(kind: str) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """(colour camera's own depth, depth camera's depth) per frame, uint16 mm."""
    b, depth = building(), DEPTH[kind]
    poses = b.sequences[0].poses
    truth, measured = [], []
    for i in FRAMES:
        pose_colour = poses[i]
        zc = b.true_depth_m(pose_colour, COLOUR)
        zd = b.true_depth_m(pose_colour @ colour_from_depth(), depth)
        truth.append(np.rint(zc * 1000).astype(np.uint16))
        measured.append(np.rint(zd * 1000).astype(np.uint16))
    return truth, measured


def occluded_from_depth(truth_mm: np.ndarray, depth_mm: np.ndarray, depth: Camera) -> np.ndarray:
    """Colour pixels whose surface point the depth camera does not see (HxW bool).

    Each colour pixel's point (from the colour truth) is moved into the depth
    camera and projected; it is hidden when the depth camera measured
    something nearer there by more than 2 %, or it falls outside the image.
    """
    points = COLOUR.backproject(truth_mm.astype(np.float64) / 1000.0).reshape(-1, 3)
    depth_from_colour = np.linalg.inv(colour_from_depth())
    p = points @ depth_from_colour[:3, :3].T + depth_from_colour[:3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.rint(depth.fx * p[:, 0] / p[:, 2] + depth.cx)
        v = np.rint(depth.fy * p[:, 1] / p[:, 2] + depth.cy)
    inside = (p[:, 2] > 0) & (u >= 0) & (u < depth.width) & (v >= 0) & (v < depth.height)
    seen = np.zeros(len(p))
    seen[inside] = depth_mm[v[inside].astype(int), u[inside].astype(int)] / 1000.0
    hidden = ~inside | ((seen > 0) & (seen < p[:, 2] * 0.98))
    return (hidden & (truth_mm.reshape(-1) > 0)).reshape(truth_mm.shape)


@pytest.mark.parametrize("kind", sorted(DEPTH))
def test_registered_depth_equals_the_colour_cameras_own(tmp_path: Path, kind: str) -> None:
    truth, measured = renders(kind)
    rgb = [np.dstack([np.clip(t // 16, 0, 255).astype(np.uint8)] * 3) for t in truth]
    bag = camera_bag(
        tmp_path / "d435", LAYOUTS["realsense"], COLOUR, DEPTH[kind], colour_from_depth(),
        rgb, measured,
    )  # fmt: skip
    out = tmp_path / "d435.mcap"
    summary, _ = run_conversion(bag, out, source_format="auto")
    lines = summary.lines()
    assert lines[0] == "recognised: RealSense (realsense-ros 4.x topics)"
    assert any(
        line.startswith(
            "depth registered to rgb: camera_depth_optical_frame -> camera_color_optical_frame (tf"
        )
        for line in lines
    ), lines
    with open_dataset(out) as ds:
        record = ds.metadata(DEPTH_METADATA_NAME)
        assert record is not None and record["registration"] == "rliac"
        assert record["depth_frame"] == "camera_depth_optical_frame"
        assert record["colour_frame"] == "camera_color_optical_frame"
        np.testing.assert_allclose(
            json.loads(record["T_colour_depth"]), colour_from_depth(), atol=1e-6
        )
        got = [ds.read(i).depth_mm for i in range(len(ds))]
    info = CliRunner().invoke(main, ["info", str(out)])
    assert "registered to rgb at conversion from camera_depth_optical_frame" in info.output
    for registered, want, seen in zip(got, truth, measured, strict=True):
        assert registered.shape == want.shape == (COLOUR.height, COLOUR.width)
        r, t = registered.astype(np.int64), want.astype(np.int64)
        both = (r > 0) & (t > 0)
        close = np.abs(r - t) <= np.maximum(1, 0.01 * t)
        accuracy = (close & both).sum() / both.sum()
        coverage = both.sum() / (t > 0).sum()
        print(f"{kind}: accuracy {accuracy:.4f}, coverage {coverage:.4f}")
        assert accuracy >= 0.98
        assert coverage >= 0.90
        # Occlusion shadows (what the depth camera did not see) are not smeared: a value
        # there is the colour camera's own or that of a surface at most 1 px away (a
        # silhouette moved by the rounding of its projection), never one carried across.
        hidden = occluded_from_depth(want, seen, DEPTH[kind])
        assert hidden.sum() > 300  # the views have occlusion shadows to test
        smeared = hidden & (r > 0) & ~close & ~near_a_surface_of(r, t)
        print(f"{kind}: shadow {hidden.sum()} px, empty {(r[hidden] == 0).mean():.3f}, "
              f"smeared {smeared.sum()}")  # fmt: skip
        assert smeared.sum() <= 0.03 * hidden.sum()
        assert (r[hidden] == 0).mean() >= 0.6


def near_a_surface_of(registered: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Pixels whose registered value is within 1 % of the truth at a pixel at most 1 px away."""
    h, w = truth.shape
    padded = np.pad(truth.astype(np.float64), 1)
    r = np.maximum(registered.astype(np.float64), 1.0)
    near = np.zeros((h, w), dtype=bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            t = padded[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w]
            near |= (t > 0) & (np.abs(t - r) <= 0.01 * r)
    return near


def test_hole_fill_is_what_brings_coverage_up_when_depth_is_coarser(tmp_path: Path) -> None:
    """Without the fill, the coarser depth camera leaves every few colour rows/columns empty."""
    from rliac_data.ros.registration import DepthRegistration

    truth, measured = renders("coarser")
    plain = DepthRegistration(DEPTH["coarser"], COLOUR, colour_from_depth(), max_gap=0)
    filled = DepthRegistration(DEPTH["coarser"], COLOUR, colour_from_depth())
    t = truth[0] > 0
    bare = ((plain(measured[0]) > 0) & t).sum() / t.sum()
    full = ((filled(measured[0]) > 0) & t).sum() / t.sum()
    assert bare < 0.85 and full >= 0.90


def test_no_register_keeps_depth_as_recorded_and_says_so(tmp_path: Path) -> None:
    truth, measured = renders("finer")
    same_size = Camera(
        width=COLOUR.width, height=COLOUR.height, fx=300.0, fy=300.0, cx=161.3, cy=118.7,
        frame_id="camera_depth_optical_frame",
    )  # fmt: skip
    # A depth image of the colour size in its own frame: today's behaviour pairs it as it is.
    shrunk = [m[: COLOUR.height, : COLOUR.width] for m in measured]
    rgb = [np.zeros((COLOUR.height, COLOUR.width, 3), np.uint8) for _ in truth]
    bag = camera_bag(
        tmp_path / "d435", LAYOUTS["realsense"], COLOUR, same_size, colour_from_depth(),
        rgb, shrunk,
    )  # fmt: skip
    out = tmp_path / "kept.mcap"
    runner = CliRunner()
    res = runner.invoke(main, ["convert", str(bag), str(out), "--no-register", "-q"])
    assert res.exit_code == 0, res.output
    assert "depth NOT registered (--no-register)" in res.output
    with open_dataset(out) as ds:
        assert ds.metadata(DEPTH_METADATA_NAME)["registration"] == "none"
        np.testing.assert_array_equal(ds.read(0).depth_mm, shrunk[0])
    info = runner.invoke(main, ["info", str(out)])
    assert "kept as recorded (--no-register)" in info.output


def test_missing_extrinsic_is_one_line_naming_the_profile_key(tmp_path: Path) -> None:
    truth, measured = renders("coarser")
    rgb = [np.zeros((COLOUR.height, COLOUR.width, 3), np.uint8) for _ in truth]
    bag = camera_bag(
        tmp_path / "d435", LAYOUTS["realsense"], COLOUR, DEPTH["coarser"], colour_from_depth(),
        rgb, measured, tf_static=False,
    )  # fmt: skip
    res = CliRunner().invoke(main, ["convert", str(bag), str(tmp_path / "x.mcap"), "-q"])
    assert res.exit_code == 1
    line = res.output.strip()
    assert "\n" not in line
    assert "no tf from camera_depth_optical_frame to camera_color_optical_frame" in line
    assert "[camera] depth_to_colour" in line and "--no-register" in line
    assert not (tmp_path / "x.mcap").exists()
    # The profile key supplies it: the same bag converts, registered.
    t = colour_from_depth()
    x, y, z, w = Rotation.from_matrix(t[:3, :3]).as_quat()
    profile = tmp_path / "mine.toml"
    values = ", ".join(repr(float(v)) for v in (*t[:3, 3], x, y, z, w))
    profile.write_text(
        "[topics]\n"
        'rgb = ["/camera/camera/color/image_raw"]\n'
        'depth = ["/camera/camera/depth/image_rect_raw"]\n'
        'camera_info = ["/camera/camera/color/camera_info"]\n'
        f"[camera]\ndepth_to_colour = [{values}]\n"
    )
    out = tmp_path / "y.mcap"
    summary, _ = run_conversion(bag, out, options=ConvertOptions(profile=profile, quiet=True))
    assert summary.lines()[0] == f"profile: {profile} (--profile)"
    assert any("(profile [camera] depth_to_colour" in line for line in summary.lines())
    with open_dataset(out) as ds:
        r = ds.read(0).depth_mm.astype(np.int64)
    want = truth[0].astype(np.int64)
    both = (r > 0) & (want > 0)
    assert (np.abs(r - want) <= np.maximum(1, 0.01 * want))[both].mean() >= 0.98


def test_missing_depth_intrinsics_is_one_line_naming_the_profile_keys(tmp_path: Path) -> None:
    from dataclasses import replace

    truth, measured = renders("coarser")
    rgb = [np.zeros((COLOUR.height, COLOUR.width, 3), np.uint8) for _ in truth]
    layout = replace(LAYOUTS["realsense"], depth_info=None)
    bag = camera_bag(
        tmp_path / "d435", layout, COLOUR, DEPTH["coarser"], colour_from_depth(), rgb, measured
    )
    res = CliRunner().invoke(main, ["convert", str(bag), str(tmp_path / "x.mcap"), "-q"])
    assert res.exit_code == 1
    line = res.output.strip()
    assert "\n" not in line and "its intrinsics are missing" in line
    assert "/camera/camera/depth/camera_info" in line
    assert "[topics] depth_camera_info" in line and "depth_fx, depth_fy, depth_cx, depth_cy" in line
