"""Built-in sensor profiles, found by the bag's topics: one bag per driver, written by rosbags.

Each driver's layout (:data:`foreign.camera_bags.LAYOUTS`: its documented
topics, frames and encodings) holds a plane 2 m in front of the camera. The
converter must name the driver in the summary's first line, and either pass
the depth as recorded (drivers that register it: ZED, OAK-D, Kinect v2,
openni) or register it (RealSense, Azure Kinect and Orbbec depth in its own
optical frame), which for a plane facing the cameras, 2 m away, is 2000 mm
wherever the depth camera saw it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from foreign.camera_bags import LAYOUTS, camera_bag

from rliac_data.camera import Camera
from rliac_data.cli import main
from rliac_data.converters import ConvertOptions
from rliac_data.converters.ensta.profiles import (
    BUILTIN,
    builtin,
    load_profile,
    recognise,
    to_toml,
)
from rliac_data.converters.run import run_conversion
from rliac_data.errors import ConversionError
from rliac_data.mcap.reader import open_dataset
from rliac_data.schema import DEPTH_METADATA_NAME

COLOUR = Camera(width=64, height=48, fx=60.0, fy=60.0, cx=31.5, cy=23.5)
OTHER = Camera(width=80, height=60, fx=55.0, fy=55.0, cx=40.2, cy=29.1)  # the depth camera's own
#: Drivers whose depth topic is in its own optical frame (registered by the converter).
UNREGISTERED = ("realsense", "azure-kinect", "orbbec")
FRAMES = 3


def _baseline() -> np.ndarray:
    t = np.eye(4)
    t[0, 3] = -0.015  # 1.5 cm, as a RealSense D435's depth-to-colour offset
    return t


def driver_bag(tmp_path: Path, name: str) -> tuple[Path, list[np.ndarray]]:
    """The bag of driver ``name`` and the depth images it holds (mm)."""
    layout = LAYOUTS[name]
    own = name in UNREGISTERED
    depth_cam = OTHER if own else COLOUR
    rng = np.random.default_rng(3)
    if own:  # a plane facing the cameras, 2 m away
        depth = [np.full((depth_cam.height, depth_cam.width), 2000, np.uint16)] * FRAMES
    else:
        depth = [rng.integers(400, 4000, (48, 64)).astype(np.uint16) for _ in range(FRAMES)]
    rgb = [rng.integers(0, 256, (48, 64, 3), dtype=np.uint8) for _ in range(FRAMES)]
    path = tmp_path / ("rec" if layout.ros2 else "rec.bag")
    camera_bag(path, layout, COLOUR, depth_cam, _baseline(), rgb, depth)
    return path, depth


@pytest.mark.parametrize("name", BUILTIN)
def test_each_driver_is_recognised_by_its_topics(tmp_path: Path, name: str) -> None:
    bag, depth = driver_bag(tmp_path, name)
    out = tmp_path / "out.mcap"
    summary, _ = run_conversion(bag, out, options=ConvertOptions(quiet=True))
    assert summary.lines()[0] == f"recognised: {builtin(name).label}"
    assert summary.frames_written == FRAMES
    with open_dataset(out) as ds:
        record = ds.metadata(DEPTH_METADATA_NAME)
        assert record is not None and record["depth_topic"] == LAYOUTS[name].depth
        got = [ds.read(i).depth_mm for i in range(len(ds))]
    if name in UNREGISTERED:
        assert record["registration"] == "rliac"
        assert record["depth_frame"] == LAYOUTS[name].depth_frame
        for registered in got:
            assert registered.shape == (48, 64)
            seen = registered > 0
            assert seen.mean() > 0.8
            np.testing.assert_array_equal(registered[seen], 2000)
    else:
        assert record["registration"] == "source"
        for registered, recorded in zip(got, depth, strict=True):
            np.testing.assert_array_equal(registered, recorded)


def test_the_issues_realsense_bag_is_recognised_and_registered(tmp_path: Path) -> None:
    """realsense-ros 4.x before 4.54: /camera/color/..., /camera/depth/image_rect_raw."""
    from dataclasses import replace

    layout = replace(
        LAYOUTS["realsense"],
        rgb="/camera/color/image_raw",
        rgb_info="/camera/color/camera_info",
        depth="/camera/depth/image_rect_raw",
        depth_info="/camera/depth/camera_info",
    )
    depth = [np.full((OTHER.height, OTHER.width), 2000, np.uint16)] * FRAMES
    rgb = [np.zeros((48, 64, 3), np.uint8)] * FRAMES
    bag = camera_bag(tmp_path / "rec", layout, COLOUR, OTHER, _baseline(), rgb, depth)
    res = CliRunner().invoke(main, ["convert", str(bag), str(tmp_path / "o.mcap"), "-q"])
    assert res.exit_code == 0, res.output
    lines = res.output.splitlines()
    summary = lines[lines.index(f"wrote {tmp_path / 'o.mcap'}") + 1 :]
    assert summary[0] == "recognised: RealSense (realsense-ros 4.x topics)"
    assert (
        "depth registered to rgb: camera_depth_optical_frame -> camera_color_optical_frame "
        "(tf, baseline 1.5 cm; depth 80x60 fx 55.0 px -> rgb 64x48 fx 60.0 px)"
    ) in summary


def test_recognise_prefers_the_driver_whose_topics_are_there() -> None:
    assert recognise(["/camera/color/image_raw", "/camera/depth/image_rect_raw"])[0] == "realsense"  # type: ignore[index]
    assert recognise(["/camera/color/image_raw", "/camera/depth/image_raw"])[0] == "orbbec"  # type: ignore[index]
    assert recognise(["/camera/rgb/image_raw", "/camera/depth/image_raw"])[0] == "openni"  # type: ignore[index]
    assert recognise(["/front/image", "/front/depth"]) is None


def test_every_builtin_profile_round_trips_through_show(tmp_path: Path) -> None:
    runner = CliRunner()
    listing = runner.invoke(main, ["profiles"])
    assert listing.exit_code == 0, listing.output
    assert [line.split()[0] for line in listing.output.splitlines()] == list(BUILTIN)
    for name in BUILTIN:
        res = runner.invoke(main, ["profiles", "show", name])
        assert res.exit_code == 0, res.output
        path = tmp_path / f"{name}.toml"
        path.write_text(res.output)
        assert load_profile(path) == builtin(name)
    assert to_toml(builtin("openni")).startswith('[profile]\ntitle = "Kinect"')


def test_profile_name_picks_a_builtin_and_a_path_picks_a_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    bag, _ = driver_bag(tmp_path, "orbbec")
    out = tmp_path / "out.mcap"
    summary, _ = run_conversion(
        bag, out, options=ConvertOptions(profile=Path("orbbec"), quiet=True)
    )
    assert (
        summary.lines()[0]
        == "profile: Orbbec (OrbbecSDK_ROS2 / OrbbecSDK_ROS1 topics) (--profile orbbec)"
    )
    with pytest.raises(ConversionError, match=r"no rgb topic .*rliac-data profiles"):
        run_conversion(bag, out, options=ConvertOptions(profile=Path("zed")), force=True)
    runner = CliRunner()
    res = runner.invoke(main, ["convert", str(bag), str(out), "--profile", "d435", "--force"])
    assert res.exit_code == 1
    assert "Unknown profile 'd435'" in res.output and "rliac-data profiles" in res.output
    monkeypatch.chdir(tmp_path)
    Path("orbbec").write_text("[dataset]\nname = 'mine'\n")
    res = runner.invoke(main, ["convert", str(bag), str(out), "--profile", "orbbec", "--force"])
    assert res.exit_code == 1
    line = res.output.strip()
    assert "\n" not in line
    assert "the built-in profile 'orbbec'" in line and "the file ./orbbec" in line
    res = runner.invoke(
        main, ["convert", str(bag), str(out), "--profile", "./orbbec", "--force", "-q"]
    )
    assert res.exit_code == 1  # openni's topics over the file: no rgb topic in an Orbbec bag
    assert "no rgb topic" in res.output


def test_an_unknown_layout_is_refused_naming_the_profiles_command(tmp_path: Path) -> None:
    from dataclasses import replace

    layout = replace(LAYOUTS["realsense"], rgb="/front/image", depth="/front/depth")
    rgb = [np.zeros((48, 64, 3), np.uint8)]
    depth = [np.full((48, 64), 1000, np.uint16)]
    bag = camera_bag(tmp_path / "rec", layout, COLOUR, COLOUR, np.eye(4), rgb, depth)
    res = CliRunner().invoke(main, ["convert", str(bag), str(tmp_path / "o.mcap")])
    assert res.exit_code == 1
    line = res.output.strip()
    assert "\n" not in line and "no rgb topic" in line and "/front/image" in line
    assert "rliac-data profiles" in line and "converters/ensta/profile.toml" not in line


def test_a_builtin_name_given_to_a_folder_format_says_it_takes_a_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from rliac_data.converters import washington

    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConversionError) as err:
        washington.load_profile(Path("realsense"))
    line = str(err.value)
    assert "\n" not in line and "Cannot read the profile realsense" in line
    assert "built-in profile of ROS bags" in line and "./name.toml" in line
    with pytest.raises(ConversionError) as err:
        washington.load_profile(Path("missing.toml"))
    assert "built-in" not in str(err.value)  # a file value: only the read error


def test_profiles_show_of_an_unknown_name_lists_the_builtins_in_one_line() -> None:
    res = CliRunner().invoke(main, ["profiles", "show", "d435"])
    assert res.exit_code != 0
    line = res.output.strip().splitlines()[-1]
    assert "d435" in line and all(name in line for name in BUILTIN)
    assert "path separator" not in line  # show takes names only
