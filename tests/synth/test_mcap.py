"""The unified-schema MCAP of a generated building equals its manifest."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rosbags.highlevel import AnyReader

from rliac_data.camera import Camera
from rliac_data.converters import WRITERS
from rliac_data.errors import DatasetError
from rliac_data.frame import Box
from rliac_data.manifest import (
    array_digest,
    read_manifest,
)
from rliac_data.mcap.reader import open_dataset
from rliac_data.regions import RegionLayout
from rliac_data.synth import generate
from rliac_data.synth import mcap as mcap_format
from rliac_data.verify import verify


def test_frames_grid_split_and_regions_equal_the_manifest(tmp_path: Path) -> None:
    assert WRITERS.get("mcap") is mcap_format.write
    b = generate("short-corridor", frames=None, seed=1, size=(80, 60))
    written = mcap_format.write(b, tmp_path / "sc.mcap", quiet=True)
    out = written.path
    man = read_manifest(out)
    # the unified schema keeps the generator's names
    assert dict(written.frame_names) == {n: n for s in b.sequences for n in s.frame_names}
    assert written.eval_split == tuple(b.eval_split)
    assert man["format"] == "mcap" and len(man["frames"]) == b.frame_count
    with open_dataset(out) as ds:
        assert len(ds) == b.frame_count
        assert list(ds.eval_split) == list(b.eval_split) == man["eval_split"]
        assert set(ds.info.areas) >= set(b.areas)
        assert ds.info.source_format == "synthetic" and ds.info.poses == "measured"
        for frame, entry in zip(ds, man["frames"], strict=True):
            assert frame.name == entry["name"] and frame.stamp_ns == entry["stamp_ns"]
            assert array_digest(frame.rgb) == entry["rgb_sha256"]
            assert array_digest(frame.depth_mm) == entry["depth_sha256"]
            assert frame.gt_saliency is not None
            assert array_digest(frame.gt_saliency) == entry["gt_sha256"]
            np.testing.assert_allclose(frame.pose_map_camera, entry["pose_map_camera"], atol=1e-9)
            assert frame.gt_boxes == tuple(Box.from_json(x) for x in entry["boxes"])
            assert frame.area == entry["area"]
        grid = ds.occupancy_grid()
        assert (
            grid is not None and array_digest(grid.data) == man["building"]["grid"]["data_sha256"]
        )
        regions = ds.metadata("rliac.regions")
    assert b.regions is not None
    assert RegionLayout.from_json(regions["json"]).to_json() == b.regions.to_json()
    assert man["building"]["regions"] == json.loads(b.regions.to_json())
    assert verify(out).problems == []
    # rosbags reads the same file: base_link -> camera on /tf_static.
    with AnyReader([out]) as reader:
        conns = [c for c in reader.connections if c.topic == "/tf_static"]
        msg = next(reader.deserialize(r, c.msgtype) for c, _, r in reader.messages(conns))
    assert msg.transforms[0].header.frame_id == "base_link"


def test_refuses_to_overwrite(tmp_path: Path) -> None:
    b = generate("room", frames=None, seed=0, size=(64, 48))
    out = mcap_format.write(b, tmp_path / "room.mcap", quiet=True).path
    with pytest.raises(DatasetError, match="exists"):
        mcap_format.write(b, out, quiet=True)
    (tmp_path / "other").mkdir()
    mcap_format.write(b, tmp_path / "other" / "room.mcap", quiet=True, force=True)


@settings(max_examples=50, deadline=None)
@given(
    st.floats(-1e4, 1e4),
    st.floats(-1e4, 1e4),
    st.floats(0.001, 1e3),
    st.floats(0.001, 1e3),
    st.text(max_size=12),
    st.text(max_size=12),
)
def test_manifest_box_and_camera_json_roundtrip(
    x: float, y: float, w: float, h: float, label: str, instance: str
) -> None:
    box = Box(x, y, x + w, y + h, label=label, instance=instance, score=0.5)
    assert Box.from_json(json.loads(json.dumps(box.to_json()))) == box
    cam = Camera(width=int(w) + 1, height=int(h) + 1, fx=w, fy=h, cx=x, cy=y)
    assert Camera.from_dict(json.loads(json.dumps(cam.to_dict()))) == cam
