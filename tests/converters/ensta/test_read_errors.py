"""Bad bags get a clear error (or a counted skip) and never a damaged output."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag1 import Writer
from scipy.spatial.transform import Rotation

from rliac_data.converters import ConvertOptions, write_native
from rliac_data.converters.ensta.write import BagMessages
from rliac_data.converters.run import recognise, run_conversion
from rliac_data.errors import ConversionError
from rliac_data.geometry import invert, make_transform
from rliac_data.mcap.reader import open_dataset

T0 = 1_600_000_000 * 10**9


def rot_z(deg: float) -> np.ndarray:
    return Rotation.from_euler("z", deg, degrees=True).as_matrix()


PERIOD = 200_000_000
W, H = 32, 24


def craft_bag(
    path: Path,
    *,
    frames: int = 5,
    rgb_encoding: str = "rgb8",
    depth_size: tuple[int, int] = (W, H),
    truncated: tuple[int, ...] = (),
    with_depth: bool = True,
    with_camera_info: bool = False,
    tf_every: int = 1,
    tf_delay_ns: int = 0,
    mount: np.ndarray | None = None,
    compression: str = "none",
    chunk_bytes: int | None = None,
) -> Path:
    """A small ROS 1 bag with openni topic names, written with rosbags."""
    from rliac_data.camera import Camera

    m = BagMessages(1, "tf2_msgs/msg/TFMessage")
    image = m.t["sensor_msgs/msg/Image"]
    rng = np.random.default_rng(0)
    writer = Writer(path)
    if compression != "none":
        writer.set_compression(Writer.CompressionFormat[compression.upper()])
    if chunk_bytes is not None:
        writer.chunk_threshold = chunk_bytes  # rosbags has no setter; default 1 MiB
    with writer as w:
        c_rgb = w.add_connection(
            "/camera/rgb/image_color", "sensor_msgs/msg/Image", typestore=m.store
        )
        c_depth = w.add_connection(
            "/camera/depth_registered/image_raw", "sensor_msgs/msg/Image", typestore=m.store
        )
        c_tf = w.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=m.store)
        c_info = w.add_connection(
            "/camera/rgb/camera_info", "sensor_msgs/msg/CameraInfo", typestore=m.store
        )
        for i in range(frames):
            t = T0 + i * PERIOD
            pose = make_transform(rot_z(10.0 * i), np.array([0.1 * i, 0.0, 0.0]))
            if i % tf_every == 0:
                edges = [("map", "camera_rgb_optical_frame", pose)]
                if mount is not None:  # pre-tf2 style: the mounting repeated on /tf
                    edges = [
                        ("map", "base_link", pose @ invert(mount)),
                        ("base_link", "camera_rgb_optical_frame", mount),
                    ]
                tf = m.tf(edges, t)
                # the log time may lag the stamp: tf arrives after later images
                w.write(c_tf, t + tf_delay_ns, m.serialize(tf, "tf2_msgs/msg/TFMessage"))
            channels = 1 if rgb_encoding == "mono8" else 3
            pixels = rng.integers(0, 255, (H, W * channels), dtype=np.uint8).reshape(-1)
            if i in truncated:
                pixels = pixels[: pixels.size // 2]
            rgb = image(
                header=m.header(t, "camera_rgb_optical_frame", "rgb"),
                height=H,
                width=W,
                encoding=rgb_encoding,
                is_bigendian=0,
                step=W * channels,
                data=pixels,
            )
            w.write(c_rgb, t, m.serialize(rgb, "sensor_msgs/msg/Image"))
            if with_camera_info:
                info = m.camera_info(Camera.kinect(W, H), t)
                w.write(c_info, t, m.serialize(info, "sensor_msgs/msg/CameraInfo"))
            if with_depth:
                dw, dh = depth_size
                depth = rng.integers(0, 5000, (dh, dw), dtype=np.uint16)
                msg = m.image(depth, "16UC1", t + 2_000_000, "camera_rgb_optical_frame", "depth")
                w.write(c_depth, t + 2_000_000, m.serialize(msg, "sensor_msgs/msg/Image"))
    return path


def convert(bag: Path, out: Path, **options: object) -> object:
    return run_conversion(bag, out, options=ConvertOptions(quiet=True, **options))  # type: ignore[arg-type]


def test_small_crafted_bag_converts_without_camera_info(tmp_path: Path) -> None:
    bag = craft_bag(tmp_path / "ok.bag", rgb_encoding="mono8")
    summary, _ = convert(bag, tmp_path / "ok.mcap")  # type: ignore[misc]
    assert summary.frames_written == 5
    with open_dataset(tmp_path / "ok.mcap") as ds:
        assert ds.camera.size == (W, H)  # Kinect intrinsics scaled from the profile
        frame = ds[0]
        assert (frame.rgb[:, :, 0] == frame.rgb[:, :, 2]).all()  # mono8 expanded to grey rgb
        np.testing.assert_allclose(ds[3].pose_map_camera[:3, 3], [0.3, 0.0, 0.0], atol=1e-9)


def test_late_and_sparse_tf_is_waited_for_and_interpolated(tmp_path: Path) -> None:
    # tf at every other frame, logged 500 ms after its stamp (behind 2 later images)
    bag = craft_bag(tmp_path / "late.bag", frames=7, tf_every=2, tf_delay_ns=500_000_000)
    summary, _ = convert(bag, tmp_path / "late.mcap")  # type: ignore[misc]
    assert summary.frames_written == 7
    with open_dataset(tmp_path / "late.mcap") as ds:
        for i, frame in enumerate(ds):
            # linear in x and in yaw: interpolation between tf samples is exact
            np.testing.assert_allclose(frame.pose_map_camera[:3, 3], [0.1 * i, 0, 0], atol=1e-9)
            np.testing.assert_allclose(frame.pose_map_camera[:3, :3], rot_z(10.0 * i), atol=1e-9)
    # the last frame lies past the last tf sample: skipped, not extrapolated
    bag = craft_bag(tmp_path / "short.bag", frames=6, tf_every=2)
    summary, _ = convert(bag, tmp_path / "short.mcap")  # type: ignore[misc]
    assert summary.frames_written == 5
    assert [(s.name, s.reason) for s in summary.skipped] == [
        ("short/short_5", "no pose at the rgb stamp")
    ]


def test_mounting_published_on_tf_only_is_found(tmp_path: Path) -> None:
    from rosbags.highlevel import AnyReader

    from rliac_data.ros.tf import TfBuffer

    mount = make_transform(rot_z(-90.0), np.array([0.2, 0.0, 1.0]))
    bag = craft_bag(tmp_path / "old.bag", frames=4, mount=mount)
    out = tmp_path / "old.mcap"
    summary, _ = convert(bag, out)  # type: ignore[misc]
    assert summary.frames_written == 4
    with open_dataset(out) as ds:
        np.testing.assert_allclose(ds[2].pose_map_camera[:3, 3], [0.2, 0, 0], atol=1e-9)
    with AnyReader([out]) as reader:
        conns = [c for c in reader.connections if c.topic == "/tf_static"]
        buffer = TfBuffer()
        for c, _, raw in reader.messages(conns):
            buffer.add_message(reader.deserialize(raw, c.msgtype), static=True)
    np.testing.assert_allclose(
        buffer.lookup("base_link", "camera_rgb_optical_frame", 0), mount, atol=1e-9
    )


def test_missing_topic_lists_what_the_bag_has(tmp_path: Path) -> None:
    bag = craft_bag(tmp_path / "nodepth.bag", with_depth=False)
    with pytest.raises(ConversionError) as err:
        convert(bag, tmp_path / "o.mcap")
    text = str(err.value)
    assert "no depth topic" in text and "/camera/depth_registered/image_raw" in text
    assert "/camera/rgb/image_color (sensor_msgs/msg/Image, 5 messages)" in text
    assert "/camera/depth_registered/image_raw (sensor_msgs/msg/Image, 0 messages)" in text
    assert "/tf (tf2_msgs/msg/TFMessage, 5 messages)" in text and "--profile" in text
    assert not (tmp_path / "o.mcap").exists()


def test_unknown_encoding_fails_naming_topic_and_frame(tmp_path: Path) -> None:
    bag = craft_bag(tmp_path / "yuv.bag", rgb_encoding="yuv422")
    with pytest.raises(
        ConversionError, match=r"unknown rgb encoding 'yuv422' on /camera/rgb/image_color"
    ):
        convert(bag, tmp_path / "o.mcap")
    assert not (tmp_path / "o.mcap").exists()


def test_truncated_image_is_skipped_and_named_or_fails_with_strict(tmp_path: Path) -> None:
    bag = craft_bag(tmp_path / "trunc.bag", truncated=(2,))
    summary, _ = convert(bag, tmp_path / "o.mcap")  # type: ignore[misc]
    assert summary.frames_written == 4
    assert [(s.name, s.reason) for s in summary.skipped] == [("trunc/trunc_2", "unreadable rgb")]
    assert "bytes" in summary.skipped[0].detail
    assert any("1 x unreadable rgb: trunc/trunc_2" in line for line in summary.lines())
    with pytest.raises(ConversionError, match="trunc/trunc_2: unreadable rgb"):
        convert(bag, tmp_path / "strict.mcap", strict=True)
    assert not (tmp_path / "strict.mcap").exists()


def test_rgb_depth_size_mismatch(tmp_path: Path) -> None:
    bag = craft_bag(tmp_path / "size.bag", depth_size=(16, 12))
    with pytest.raises(ConversionError, match=r"rgb is 32x24 .* depth is 16x12 .*registered"):
        convert(bag, tmp_path / "o.mcap")


@pytest.mark.parametrize("compression", ["none", "bz2", "lz4"])
def test_cut_and_unindexed_bags_are_read_up_to_the_cut_as_reindex_would(
    tmp_path: Path, compression: str
) -> None:
    bag = craft_bag(tmp_path / "full.bag", frames=12, compression=compression, chunk_bytes=6000)
    summary, _ = convert(bag, tmp_path / "full.mcap")  # type: ignore[misc]
    with open_dataset(tmp_path / "full.mcap") as ds:
        full = list(ds)
    data = bag.read_bytes()
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    summary, _ = convert(cut, tmp_path / "cut.mcap")  # type: ignore[misc]
    notes = " ".join(summary.notes)
    assert "cut short" in notes and "as `rosbag reindex` would" in notes
    with open_dataset(tmp_path / "cut.mcap") as ds:
        part = list(ds)
    # the frames up to the cut, each as the whole bag gives it
    assert 0 < len(part) < len(full)
    for a, b in zip(part, full, strict=False):
        assert a.name.rsplit("_", 1)[1] == b.name.rsplit("_", 1)[1] and a.stamp_ns == b.stamp_ns
        np.testing.assert_array_equal(a.rgb, b.rgb)
        np.testing.assert_array_equal(a.depth_mm, b.depth_mm)
        np.testing.assert_allclose(a.pose_map_camera, b.pose_map_camera)
    # rosbags itself reads the messages of the whole chunks before the cut
    from rosbags.rosbag1 import Reader

    with Reader(bag) as whole:
        starts = [c.pos for c in whole.chunk_infos]
        ends = [*starts[1:], len(data)]  # a chunk ends where the next record starts, or later
        whole_chunks = [
            info
            for info, end in zip(whole.chunk_infos, ends, strict=True)
            if end <= len(data) * 0.6
        ]
        at_least = sum(sum(i.connection_counts.values()) for i in whole_chunks)
    from rliac_data.converters.ensta.reindex import ReindexingReader

    with ReindexingReader(cut) as reader:
        assert reader.cut
        assert reader.message_count >= at_least
    # A recorder killed before closing leaves index_pos = 0 in the bag header.
    pos = data.index(b"index_pos=") + len(b"index_pos=")
    unindexed = tmp_path / "unindexed.bag"
    unindexed.write_bytes(data[:pos] + bytes(8) + data[pos + 8 :])
    summary, _ = convert(unindexed, tmp_path / "unindexed.mcap")  # type: ignore[misc]
    assert any("not indexed" in n for n in summary.notes)
    with open_dataset(tmp_path / "unindexed.mcap") as ds:
        assert [f.stamp_ns for f in ds] == [f.stamp_ns for f in full]


def test_bags_with_nothing_readable_say_how_to_reindex(tmp_path: Path) -> None:
    bag = craft_bag(tmp_path / "full.bag", frames=8)
    data = bag.read_bytes()
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[:200])  # the bag header and nothing else
    with pytest.raises(
        ConversionError, match=rf"cut.bag: cannot read the bag .*rosbag reindex {cut.resolve()}"
    ):
        convert(cut, tmp_path / "o.mcap")
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"not a bag at all")
    with pytest.raises(ConversionError, match="not a ROS 1 bag"):
        convert(junk, tmp_path / "o.mcap")
    assert not (tmp_path / "o.mcap").exists()


def test_existing_output_needs_force(tmp_path: Path) -> None:
    bag = craft_bag(tmp_path / "a.bag")
    out = tmp_path / "a.mcap"
    out.write_bytes(b"old content")
    with pytest.raises(ConversionError, match="exists; pass --force"):
        convert(bag, out)
    assert out.read_bytes() == b"old content"
    run_conversion(bag, out, options=ConvertOptions(quiet=True), force=True)
    with open_dataset(out) as ds:
        assert len(ds) == 5


@pytest.mark.parametrize("exc", [KeyboardInterrupt, RuntimeError])
def test_interrupt_or_crash_mid_way_keeps_old_target_and_no_temp_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, exc: type[BaseException]
) -> None:
    from rliac_data.mcap.writer import DatasetWriter

    bag = craft_bag(tmp_path / "a.bag", frames=6)
    out = tmp_path / "a.mcap"
    out.write_bytes(b"old content")
    fresh = tmp_path / "fresh.mcap"
    real = DatasetWriter.write_frame
    calls = {"n": 0}

    def flaky(self: DatasetWriter, frame: object) -> None:
        calls["n"] += 1
        if calls["n"] == 3:
            raise exc("stop")
        real(self, frame)  # type: ignore[arg-type]

    monkeypatch.setattr(DatasetWriter, "write_frame", flaky)
    with pytest.raises(exc):
        run_conversion(bag, out, options=ConvertOptions(quiet=True), force=True)
    assert out.read_bytes() == b"old content"
    calls["n"] = 0
    with pytest.raises(exc):
        run_conversion(bag, fresh, options=ConvertOptions(quiet=True))
    assert not fresh.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bag", "a.mcap"]


def test_empty_or_unknown_source(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConversionError, match="empty"):
        recognise(tmp_path / "empty")
    with pytest.raises(ConversionError, match="no such file"):
        recognise(tmp_path / "missing.bag")
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(ConversionError, match="--from"):
        recognise(tmp_path / "notes.txt")


def test_corrupt_ros2_bag_says_how_to_reindex(tmp_path: Path) -> None:
    from rliac_data.synth import generate

    building = generate("office", frames=20, seed=0, size=(32, 24))
    bag = write_native("ensta-rosbag", building, tmp_path / "r2", ros2=True, quiet=True).path
    db = bag / "r2.db3"
    db.write_bytes(db.read_bytes()[: db.stat().st_size // 3])
    hint = rf"cannot read the bag .*ros2 bag reindex {bag.resolve()}"
    with pytest.raises(ConversionError, match=hint) as err:
        convert(bag, tmp_path / "o.mcap")
    assert "rosbag reindex" not in str(err.value)  # the ROS 1 command would not help
    assert not (tmp_path / "o.mcap").exists()
