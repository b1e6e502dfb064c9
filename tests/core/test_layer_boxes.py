"""Box topics of a layer (``write_layer(boxes=...)``), read back with rosbags."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from rliac_data import schema
from rliac_data.errors import DatasetError
from rliac_data.frame import Box
from rliac_data.mcap.reader import open_dataset
from rliac_data.mcap.writer import DatasetWriter


def test_box_topics_and_their_mirrors(write_dataset: Callable[..., Path], tmp_path: Path) -> None:
    base = write_dataset(3)
    layer = tmp_path / "proposals.mcap"
    topic = schema.proposals_topic("eb+isl+sb")
    assert topic.name == "/proposals/eb_isl_sb"
    with (
        open_dataset(base) as ds,
        DatasetWriter.layer(layer, source=ds, layer_name="proposals") as w,
    ):
        for name in ds.names:
            boxes = [Box(1, 2, 11, 22, "object", 0.9, "1"), Box(0, 0, 5, 5, "", 0.25, "2")]
            w.write_layer(name, ds.stamp_ns(name), boxes={topic.name: boxes, "/proposals/eb": []})
    with AnyReader([layer]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types[topic.name] == "vision_msgs/msg/Detection2DArray"
        assert types[topic.name + "/annotations"] == "foxglove_msgs/msg/ImageAnnotations"
        conns = [c for c in reader.connections if c.topic == topic.name]
        msgs = [
            reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=conns)
        ]
    assert len(msgs) == 3
    det = msgs[0].detections
    assert [d.id for d in det] == ["1", "2"]
    assert [d.results[0].hypothesis.score for d in det] == [0.9, 0.25]
    assert (det[0].bbox.center.position.x, det[0].bbox.size_y) == (6.0, 20.0)
    with open_dataset([base, layer]) as ds:
        assert "/proposals/eb/annotations" in ds.info.layers


@pytest.mark.parametrize(
    ("name", "why"),
    [
        ("/proposals/eb+isl", "not a boxes topic name"),
        ("proposals/eb", "not a boxes topic name"),
        ("/proposals/9eb", "not a boxes topic name"),
        ("/proposals/eb/annotations", "not a boxes topic name"),
        ("/ground_truth/boxes", "fixed topic"),
    ],
)
def test_bad_box_topics_write_nothing(
    write_dataset: Callable[..., Path], tmp_path: Path, name: str, why: str
) -> None:
    base = write_dataset(2)
    layer = tmp_path / "bad.mcap"
    with open_dataset(base) as ds, DatasetWriter.layer(layer, source=ds, layer_name="x") as w:
        first = ds.names[0]
        with pytest.raises(DatasetError, match=why):
            w.write_layer(first, ds.stamp_ns(first), boxes={name: []})
        w.write_layer(first, ds.stamp_ns(first))  # the frame was not half-written
    with open_dataset([base, layer]) as ds:
        assert ds.info.frame_count == 2


def test_proposal_topic_names() -> None:
    assert schema.proposals_topic("selective-search+bms").name == "/proposals/selective_search_bms"
    assert schema.proposals_topic("eb++isl").name == "/proposals/eb_isl"
    with pytest.raises(ValueError, match="starting with a letter"):
        schema.proposals_topic("+")
    assert (
        schema.annotations_topic(schema.proposals_topic("eb")).name == "/proposals/eb/annotations"
    )
