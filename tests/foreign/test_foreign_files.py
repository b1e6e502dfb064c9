"""Files no one here wrote, through the CLI as a user runs it: converted right, or one clear line.

Every recording comes from another library (``foreign_writers``); each is
either converted and compared with what was written (pixel-exact images,
intrinsics, poses, grids) or refused with one ``error:`` line naming why,
and never with a traceback.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner, Result
from foreign.foreign_writers import (
    FX,
    FY,
    Recorded,
    foreign_ros2_mcap,
    foxglove_mcap,
    js_tool_bag,
    ros2_bag_record,
    rosbag_record,
)

from rliac_data.cli import main
from rliac_data.mcap.reader import open_dataset


def run(*args: object) -> Result:
    result = CliRunner().invoke(main, [str(a) for a in args])
    assert "Traceback" not in result.output
    assert result.exit_code in (0, 1, 2), result.output  # 2: click usage errors
    if result.exit_code == 1 and args[0] != "verify":  # verify lists its problems
        errors = [line for line in result.output.splitlines() if line.startswith("error:")]
        assert len(errors) == 1, result.output
    return result


def error_of(result: Result) -> str:
    assert result.exit_code == 1, result.output
    return next(line for line in result.output.splitlines() if line.startswith("error:"))


def check_converted(
    out: Path, rec: Recorded, *, poses: bool = True, exact_rgb: bool = True
) -> None:
    with open_dataset(out) as ds:
        assert len(ds) == len(rec.rgb)
        for frame, rgb, depth, stamp in zip(ds, rec.rgb, rec.depth_mm, rec.stamps_ns, strict=True):
            assert frame.stamp_ns == stamp
            if exact_rgb:
                np.testing.assert_array_equal(frame.rgb, rgb)
            np.testing.assert_array_equal(frame.depth_mm, depth)
        if poses:
            for frame, pose in zip(ds, rec.poses, strict=True):
                np.testing.assert_allclose(frame.pose_map_camera, pose, atol=1e-9)


@pytest.mark.parametrize("compression", [None, "bz2", "lz4"])
def test_rosbag_record_bag(tmp_path: Path, compression: str | None) -> None:
    rec = rosbag_record(tmp_path / "robot.bag", compression=compression)
    res = run("convert", rec.path, tmp_path / "robot.mcap")
    assert res.exit_code == 0, res.output
    assert "recognised: ROS 1 bag robot.bag" in res.output
    # the crashed mapper's zero-resolution grid is skipped, counted and named
    stamp = rec.extra["bad_map_stamp"]
    assert f"1 grids skipped as unreadable (first: /map at {stamp} ns" in res.output
    check_converted(tmp_path / "robot.mcap", rec)
    with open_dataset(tmp_path / "robot.mcap") as ds:
        assert (ds.camera.fx, ds.camera.fy) == pytest.approx((FX, FY))
        assert ds.info.intrinsics == "calibrated"
        grid = ds.occupancy_grid()
        assert grid is not None and grid.resolution_m == pytest.approx(0.05)
        np.testing.assert_array_equal(grid.data, rec.extra["grid_cells"])
    strict = run("convert", rec.path, tmp_path / "strict.mcap", "--strict")
    assert f"/map at {stamp} ns: " in error_of(strict) and "resolution" in error_of(strict)
    assert not (tmp_path / "strict.mcap").exists()
    assert run("verify", tmp_path / "robot.mcap").exit_code == 0


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_ros2_bag_record_with_service_events(tmp_path: Path, storage: str) -> None:
    rec = ros2_bag_record(tmp_path / "rec", storage=storage)
    res = run("convert", rec.path, tmp_path / "rec.mcap")
    assert res.exit_code == 0, res.output
    assert "recognised: ROS 2 bag folder rec" in res.output
    assert "topic /add_two_ints/_service_event left out: " in res.output
    assert "service event" in res.output
    check_converted(tmp_path / "rec.mcap", rec)


def test_bare_ros2_mcap_file_is_recognised(tmp_path: Path) -> None:
    rec = ros2_bag_record(tmp_path / "rec", storage="mcap")
    bare = tmp_path / "drive.mcap"
    shutil.copy(next(rec.path.glob("*.mcap")), bare)
    res = run("convert", bare, tmp_path / "out.mcap")
    assert res.exit_code == 0, res.output
    assert "recognised: ROS 2 bag file drive.mcap (MCAP storage" in res.output
    check_converted(tmp_path / "out.mcap", rec)
    # a converted file is not converted again
    again = run("convert", tmp_path / "out.mcap", tmp_path / "again.mcap")
    assert "already a unified rliac dataset" in error_of(again)


def test_empty_ros2_bags_are_empty_not_corrupt(tmp_path: Path) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    for plugin in (StoragePlugin.SQLITE3, StoragePlugin.MCAP):
        bag = tmp_path / f"empty_{plugin.name.lower()}"
        with Writer(bag, version=9, storage_plugin=plugin) as w:
            w.add_connection("/camera/rgb/image_color", "sensor_msgs/msg/Image", typestore=store)
        line = error_of(run("convert", bag, tmp_path / "o.mcap"))
        assert "holds no messages" in line and "reindex" not in line and "corrupt" not in line


def test_js_tool_bag_with_compressed_unstamped_images(tmp_path: Path) -> None:
    rec = js_tool_bag(tmp_path / "web.bag")
    res = run("convert", rec.path, tmp_path / "web.mcap")
    assert res.exit_code == 0, res.output
    check_converted(tmp_path / "web.mcap", rec, poses=False)  # jpeg as decoded by OpenCV
    with open_dataset(tmp_path / "web.mcap") as ds:
        assert ds.info.intrinsics == "assumed" and ds.info.poses == "none"
    info = run("info", tmp_path / "web.mcap")
    assert "(assumed: no calibration in the source" in info.output


def test_foxglove_mcap_is_refused_with_the_reason(tmp_path: Path) -> None:
    path = foxglove_mcap(tmp_path / "studio.mcap")
    line = error_of(run("convert", path, tmp_path / "o.mcap"))
    assert "without ROS 2 (cdr) messages" in line and "/camera (json)" in line
    verify = run("verify", path)
    assert verify.exit_code == 1
    first = verify.output.splitlines()[0]
    assert "no 'rliac' metadata record" in first


def test_verify_reads_a_foreign_mcap_with_its_own_schemas(tmp_path: Path) -> None:
    path = foreign_ros2_mcap(tmp_path / "basic.mcap")
    res = run("verify", path)
    lines = res.output.splitlines()
    assert res.exit_code == 1
    assert "no 'rliac' metadata record" in lines[0]  # the reason comes first
    assert not any("does not decode" in line for line in lines), res.output
    assert lines[-1].endswith("4 messages: 1 problem(s)")


def test_unparsable_schema_is_one_problem_not_one_per_message(tmp_path: Path) -> None:
    from mcap.writer import Writer

    path = tmp_path / "bad.mcap"
    with path.open("wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="test")
        sid = w.register_schema(name="x_msgs/msg/Bad", encoding="ros2msg", data=b"int32[ bad")
        cid = w.register_channel(topic="/bad", message_encoding="cdr", schema_id=sid)
        for i in range(3):
            w.add_message(cid, log_time=i, data=b"\x00\x01\x00\x00" + bytes(4), publish_time=i)
        w.finish()
    lines = run("verify", path).output.splitlines()
    assert sum("x_msgs/msg/Bad" in line for line in lines) == 1


@pytest.mark.parametrize("compression", ["lz4", "none"])
def test_compression_and_chunk_size_options(tmp_path: Path, compression: str) -> None:
    from mcap.reader import make_reader

    rec = rosbag_record(tmp_path / "robot.bag", frames=6)
    out = tmp_path / "o.mcap"
    res = run("convert", rec.path, out, "--compression", compression, "--chunk-size", "0.01")
    assert res.exit_code == 0, res.output
    check_converted(out, rec)
    with out.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    assert {c.compression for c in summary.chunk_indexes} == {
        "" if compression == "none" else compression
    }
    assert all(c.uncompressed_size < 0.01 * 2**20 + 12_000 for c in summary.chunk_indexes)
    assert len(summary.chunk_indexes) > 3
    assert run("verify", out).exit_code == 0
    bad = run("convert", rec.path, tmp_path / "b.mcap", "--compression", "gzip")
    assert bad.exit_code == 2 and "gzip" in bad.output  # click refuses it before anything runs
