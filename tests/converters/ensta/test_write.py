"""The ENSTA-style bag reads back with rosbags and matches its manifest; it holds no ground truth."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import CachedBuilding
from rosbags.highlevel import AnyReader

from rliac_data.converters import WRITERS, write_native
from rliac_data.converters.ensta import write as ensta_write
from rliac_data.errors import DatasetError
from rliac_data.geometry import invert
from rliac_data.manifest import array_digest, read_manifest
from rliac_data.mcap.images import (
    compressed_depth_mm_array,
    compressed_rgb_array,
    depth_mm_array,
    rgb_array,
)
from rliac_data.ros.tf import TfBuffer, stamp_to_ns
from rliac_data.synth import generate

FRAMES = 20


@cache
def office() -> CachedBuilding:
    return CachedBuilding(generate("office", frames=FRAMES, seed=3, size=(160, 120)))


def write_bag(building: Any, out: Path, **options: Any) -> Path:
    return write_native("ensta-rosbag", building, out, **options).path


def read_bag(path: Path) -> dict[str, list[tuple[str, int, Any]]]:
    """topic -> [(msgtype, log time, message)]."""
    out: dict[str, list[tuple[str, int, Any]]] = {}
    with AnyReader([path]) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append(
                (conn.msgtype, t, reader.deserialize(raw, conn.msgtype))
            )
    return out


def test_registered_as_a_format() -> None:
    assert WRITERS.get("ensta-rosbag") is ensta_write.write


def test_raw_bag_topics_stamps_images_and_tf_match_the_manifest(tmp_path: Path) -> None:
    b = office()
    written = ensta_write.write(b, tmp_path / "office.bag", quiet=True)
    bag = written.path
    assert bag == tmp_path / "office.bag"
    man = read_manifest(bag)
    # what the converter will call each frame, and the eval split under those names
    assert dict(written.frame_names) == {f["source_name"]: f["name"] for f in man["frames"]}
    assert list(written.eval_split) == man["eval_split"]
    # the bag is all there is: no ground-truth files beside it for a converter to find
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "office.bag",
        "office.bag.manifest.json",
        "office_eval_split.txt",
    ]
    assert man["format"] == "ensta-rosbag" and man["output"] == "office.bag"
    msgs = read_bag(bag)
    assert {t: len(v) for t, v in msgs.items() if t != "/map"} == {
        "/camera/rgb/image_color": FRAMES,
        "/camera/depth_registered/image_raw": FRAMES,
        "/camera/rgb/camera_info": FRAMES,
        "/tf": FRAMES,
        "/tf_static": 1,
        "/slam_out_pose": FRAMES,
    }
    # hector: a map at the start, every 2 s, and the full plan last.
    span_s = (man["frames"][-1]["stamp_ns"] - man["frames"][0]["stamp_ns"]) / 1e9
    assert len(msgs["/map"]) == int(span_s // 2) + 2
    last_map = msgs["/map"][-1][2]
    assert (
        array_digest(np.asarray(last_map.data, np.int8).reshape(b.grid.data.shape))
        == man["building"]["grid"]["data_sha256"]
    )
    first_map = np.asarray(msgs["/map"][0][2].data)
    assert (first_map == -1).sum() > (np.asarray(last_map.data) == -1).sum()
    # rgb is bgr8 at the frame stamp; depth 1..8 ms off it; both bit-exact.
    for k, entry in enumerate(man["frames"]):
        assert entry["name"] == f"office/office_{k}"
        _, t_rgb, rgb_msg = msgs["/camera/rgb/image_color"][k]
        _, t_depth, depth_msg = msgs["/camera/depth_registered/image_raw"][k]
        assert rgb_msg.encoding == "bgr8" and depth_msg.encoding == "16UC1"
        assert (
            stamp_to_ns(rgb_msg.header.stamp) == t_rgb == entry["stamp_ns"] == entry["rgb_stamp_ns"]
        )
        assert stamp_to_ns(depth_msg.header.stamp) == t_depth == entry["depth_stamp_ns"]
        assert 1_000_000 <= abs(entry["depth_stamp_ns"] - entry["stamp_ns"]) <= 8_000_000
        assert array_digest(rgb_array(rgb_msg)) == entry["rgb_sha256"]
        assert array_digest(depth_mm_array(depth_msg)) == entry["depth_sha256"]
    # tf chain map -> odom -> base_link -> camera_link -> optical equals the manifest pose.
    tf = TfBuffer()
    tf.add_message(msgs["/tf_static"][0][2], static=True)
    for _, _, m in msgs["/tf"]:
        tf.add_message(m)
    for entry in man["frames"]:
        pose = tf.lookup("map", "camera_rgb_optical_frame", entry["stamp_ns"])
        np.testing.assert_allclose(pose, np.array(entry["pose_map_camera"]), atol=1e-9)
    np.testing.assert_allclose(
        tf.lookup("base_link", "camera_rgb_optical_frame", 0), b.base_to_camera, atol=1e-12
    )
    # /slam_out_pose is base_link in map.
    slam = msgs["/slam_out_pose"][0][2]
    expected = np.array(man["frames"][0]["pose_map_camera"]) @ invert(b.base_to_camera)
    np.testing.assert_allclose(
        [slam.pose.position.x, slam.pose.position.y], expected[:2, 3], atol=1e-9
    )
    # eval split uses the bag's names; camera_info carries the intrinsics (ROS 1 K).
    by_source = {f["source_name"]: f["name"] for f in man["frames"]}
    assert man["eval_split"] == [by_source[n] for n in b.eval_split]
    info = msgs["/camera/rgb/camera_info"][0][2]
    np.testing.assert_allclose(info.K, b.camera.k.reshape(-1))


def test_folder_output_holds_the_sequence_bag_and_its_eval_split(tmp_path: Path) -> None:
    b = office()
    bag = write_bag(b, tmp_path / "release", quiet=True)
    assert bag == tmp_path / "release" / "ensta.bag"  # the office's one sequence is "ensta"
    split = (tmp_path / "release" / "eval_split.txt").read_text().split()
    names = sorted(p.name for p in (tmp_path / "release").iterdir())
    # the truth beside it is an annotation file, for `annotations commit`, not for a converter
    assert names == [
        "ensta.bag",
        "ensta.bag.annotations.json",
        "ensta.bag.manifest.json",
        "eval_split.txt",
    ]
    assert split == read_manifest(bag)["eval_split"] == list(b.eval_split)
    # one sequence: the bag's frame names are the generator's own
    assert [f["name"] for f in read_manifest(bag)["frames"]] == [v.frame.name for v in b.views()]
    with pytest.raises(DatasetError, match="exists"):
        write_bag(b, tmp_path / "release", quiet=True)


def test_stamps_in_time_order_and_latched_topics(tmp_path: Path) -> None:
    from rosbags.rosbag1 import Reader

    bag = write_bag(office(), tmp_path / "o.bag", quiet=True)
    with Reader(bag) as reader:
        latched = {c.topic: c.ext.latching for c in reader.connections}
        stamps = [t for _, t, _ in reader.messages()]
    assert latched["/tf_static"] == 1 and latched["/map"] == 1 and latched["/tf"] == 0
    assert stamps == sorted(stamps)


@pytest.mark.parametrize("compression", ["bz2", "lz4"])
def test_chunk_compression(tmp_path: Path, compression: str) -> None:
    bag = write_bag(office(), tmp_path / "c.bag", quiet=True, compression=compression)
    raw = bag.read_bytes()
    # Every chunk record header names its compression.
    assert f"compression={compression}".encode() in raw
    assert b"compression=none" not in raw
    assert len(read_bag(bag)["/camera/rgb/image_color"]) == FRAMES


def test_compressed_png_and_compressed_depth_are_lossless(tmp_path: Path) -> None:
    bag = write_bag(office(), tmp_path / "z.bag", quiet=True, compressed=True)
    man = read_manifest(bag)
    msgs = read_bag(bag)
    rgb = msgs["/camera/rgb/image_color/compressed"]
    depth = msgs["/camera/depth_registered/image_raw/compressedDepth"]
    assert rgb[0][0] == "sensor_msgs/msg/CompressedImage"
    assert depth[0][2].format == "16UC1; compressedDepth png"
    assert bytes(depth[0][2].data[12:16]) == b"\x89PNG"
    for entry, (_, _, r), (_, _, d) in zip(man["frames"], rgb, depth, strict=True):
        assert array_digest(compressed_rgb_array(r)) == entry["rgb_sha256"]
        assert array_digest(compressed_depth_mm_array(d)) == entry["depth_sha256"]


def test_ros2_bag_folder(tmp_path: Path) -> None:
    out = write_bag(office(), tmp_path / "office2", quiet=True, ros2=True)
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "annotations.json",
        "eval_split.txt",
        "manifest.json",
        "metadata.yaml",
        "office2.db3",
    ]
    assert (out / "office2.db3").is_file()  # named as ros2 bag record names it
    assert "- office2.db3\n" in (out / "metadata.yaml").read_text()
    msgs = read_bag(out)
    man = read_manifest(out)
    info = msgs["/camera/rgb/camera_info"][0][2]
    np.testing.assert_allclose(info.k, office().camera.k.reshape(-1))
    for entry, (_, _, m) in zip(man["frames"], msgs["/camera/rgb/image_color"], strict=True):
        assert array_digest(rgb_array(m)) == entry["rgb_sha256"]
    assert man["frames"][0]["name"] == "office2/office2_0"


def test_refuses_overwrite_and_leaves_nothing_on_failure(tmp_path: Path) -> None:
    bag = write_bag(office(), tmp_path / "o.bag", quiet=True)
    before = bag.read_bytes()
    with pytest.raises(DatasetError, match="exists"):
        write_bag(office(), bag, quiet=True)

    class Broken(CachedBuilding):
        def views(self) -> Any:
            yield from list(super().views())[:3]
            raise RuntimeError("renderer crashed")

    with pytest.raises(RuntimeError):
        write_bag(Broken(office()._b), bag, quiet=True, force=True)
    assert bag.read_bytes() == before
    leftovers = [p.name for p in tmp_path.rglob("*") if ".part" in p.name]
    assert leftovers == []
    with pytest.raises(DatasetError, match="bz2, lz4"):
        write_bag(office(), tmp_path / "x.bag", compression="zip")


def test_same_seed_gives_identical_bytes(tmp_path: Path) -> None:
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a = write_bag(office(), tmp_path / "a" / "o.bag", quiet=True, compression="lz4")
    b = write_bag(office(), tmp_path / "b" / "o.bag", quiet=True, compression="lz4")
    assert a.read_bytes() == b.read_bytes()
