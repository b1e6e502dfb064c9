"""Our files read back by independent readers: rosbags, mcap + mcap_ros2, Foxglove's TypeScript."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
from conftest import make_frames
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from rliac_data import schema
from rliac_data.frame import Box
from rliac_data.mcap.reader import open_dataset
from rliac_data.mcap.writer import DatasetWriter

INTEROP = Path(__file__).resolve().parents[1] / "interop"


def _full_dataset(tmp_path: Path, small_camera) -> Path:
    """A dataset plus derived topics in one file: every topic of the schema."""
    path = tmp_path / "full.mcap"
    frames = make_frames(4, width=64, height=48)
    from rliac_data.grid import OccupancyGrid

    with DatasetWriter(path, dataset_name="full", camera=small_camera) as w:
        w.write_map(OccupancyGrid(np.zeros((6, 7), np.int8), 0.05))
        for f in frames:
            seg = np.where(f.gt_saliency == 255, 255, 0).astype(np.uint8)
            from dataclasses import replace

            w.write_frame(
                replace(
                    f,
                    segmentation=seg,
                    seg_boxes=(Box(1, 2, 10, 12, "object"),),
                    saliency={"bms": seg},
                )
            )
    return path


def test_rosbags_anyreader_reads_every_message(tmp_path: Path, small_camera) -> None:
    path = _full_dataset(tmp_path, small_camera)
    counts: dict[str, int] = {}
    with AnyReader([path]) as reader:
        for connection, timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            header = getattr(msg, "header", None)
            if header is not None:
                assert header.stamp.sec * 10**9 + header.stamp.nanosec == timestamp
            if connection.topic == schema.RGB.name:
                assert msg.encoding == "rgb8" and (msg.width, msg.height) == (64, 48)
            if connection.topic == schema.GT_BOXES.name:
                assert msg.detections[0].results[0].hypothesis.class_id == "mug"
    assert counts[schema.RGB.name] == 4
    assert counts[schema.TF_STATIC.name] == 1
    assert counts[schema.SEG_BOXES_ANNOTATIONS.name] == 4
    assert counts["/saliency/bms"] == 4


def test_mcap_ros2_decoder_and_channel_metadata(tmp_path: Path, small_camera) -> None:
    path = _full_dataset(tmp_path, small_camera)
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.chunk_indexes and all(c.compression == "zstd" for c in summary.chunk_indexes)
        for channel in summary.channels.values():
            assert channel.message_encoding == "cdr"
            assert channel.metadata["topic_type_hash"].startswith("RIHS01_")
            qos = channel.metadata["offered_qos_profiles"]
            latched = channel.topic in (schema.TF_STATIC.name, schema.MAP.name)
            assert ("durability: 1" in qos) == latched and ("depth: 1\n" in qos) == latched
        for sch in summary.schemas.values():
            assert sch.encoding == "ros2msg"
        n = 0
        for _, channel, message, decoded in reader.iter_decoded_messages():
            n += 1
            if channel.topic == schema.DEPTH.name:
                depth = np.frombuffer(bytes(decoded.data), "<u2").reshape(48, 64)
                assert depth.shape == (48, 64)
            assert message.log_time == message.publish_time
        assert n == summary.statistics.message_count
        names = {m.name for m in reader.iter_metadata()}
        assert {"rliac", "rliac.index"} <= names
        detection_schema = next(
            s for s in summary.schemas.values() if s.name == "vision_msgs/msg/Detection2DArray"
        )
        text = detection_schema.data.decode()
        assert ("=" * 80 + "\nMSG: vision_msgs/Detection2D") in text


def test_foxglove_typescript_libraries_decode_every_message(tmp_path: Path, small_camera) -> None:
    node = shutil.which("node")
    assert node is not None, "node is needed: make test installs the interop packages"
    assert (INTEROP / "node_modules" / "@mcap" / "core").is_dir(), "run scripts/setup.sh"
    path = _full_dataset(tmp_path, small_camera)
    out = subprocess.run(
        [node, str(INTEROP / "decode_mcap.mjs"), str(path)],
        check=True,
        capture_output=True,
        text=True,
        timeout=120,
    )
    report = json.loads(out.stdout)
    assert report["problems"] == []
    assert report["profile"] == "ros2"
    ds = open_dataset(path)
    assert report["counts"][schema.RGB.name] == len(ds)
    assert sum(report["counts"].values()) == ds.files[0].summary.statistics.message_count
    assert report["samples"][schema.RGB.name]["encoding"] == "rgb8"
    assert report["samples"][schema.GT_BOXES.name]["detections"] == [["mug", 20, 10]]
    assert report["samples"][schema.GT_BOXES_ANNOTATIONS.name]["rectangles"] == 1
    assert report["samples"][schema.MAP.name]["grid"] == [7, 6]
    assert report["samples"][schema.FRAME.name]["text"] == "seq/seq_0"
    assert "rliac" in report["metadata"]
