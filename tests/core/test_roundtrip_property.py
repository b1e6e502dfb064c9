"""Property test: any frame the writer accepts comes back identical."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from rliac_data.camera import Camera
from rliac_data.frame import Box, Frame
from rliac_data.mcap.messages import MAX_STAMP_NS
from rliac_data.mcap.reader import open_dataset
from rliac_data.mcap.writer import DatasetWriter

sizes = st.tuples(st.integers(1, 40), st.integers(1, 30))


@st.composite
def frames(draw: st.DrawFn) -> tuple[Camera, list[Frame]]:
    w, h = draw(sizes)
    n = draw(st.integers(1, 4))
    stamps = sorted(
        draw(st.lists(st.integers(0, MAX_STAMP_NS), min_size=n, max_size=n, unique=True))
    )
    out = []
    for i, stamp in enumerate(stamps):
        pose = None
        if draw(st.booleans()):
            pose = np.eye(4)
            pose[:3, :3] = Rotation.from_rotvec(
                draw(arrays(np.float64, 3, elements=st.floats(-3, 3)))
            ).as_matrix()
            pose[:3, 3] = draw(arrays(np.float64, 3, elements=st.floats(-1e3, 1e3)))
        gt = draw(st.none() | arrays(np.uint8, (h, w)))
        boxes = tuple(
            Box(float(x), float(y), float(x + bw), float(y + bh), label, 1.0, "")
            for x, y, bw, bh, label in draw(
                st.lists(
                    st.tuples(
                        st.integers(0, w),
                        st.integers(0, h),
                        st.integers(1, 50),
                        st.integers(1, 50),
                        st.text("abcxyz_", min_size=1, max_size=8),
                    ),
                    max_size=3,
                )
            )
        )
        out.append(
            Frame(
                name=f"s/s_{i}",
                stamp_ns=stamp,
                rgb=draw(arrays(np.uint8, (h, w, 3))),
                depth_mm=draw(arrays(np.uint16, (h, w))),
                pose_map_camera=pose,
                gt_saliency=gt,
                gt_boxes=boxes,
                area=draw(st.none() | st.sampled_from(["lab", "hall"])),
            )
        )
    return Camera.kinect(w, h), out


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(frames())
def test_round_trip(case: tuple[Camera, list[Frame]]) -> None:
    camera, written = case
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "p.mcap"
        with DatasetWriter(path, dataset_name="p", camera=camera) as w:
            for f in written:
                w.write_frame(f)
        with open_dataset(path) as ds:
            assert len(ds) == len(written)
            for want in written:
                got = ds[want.name]
                assert got.stamp_ns == want.stamp_ns
                np.testing.assert_array_equal(got.rgb, want.rgb)
                np.testing.assert_array_equal(got.depth_mm, want.depth_mm)
                if want.pose_map_camera is None:
                    assert got.pose_map_camera is None
                else:
                    assert got.pose_map_camera is not None
                    np.testing.assert_allclose(
                        got.pose_map_camera, want.pose_map_camera, atol=1e-9 * 1e3
                    )
                if want.gt_saliency is None:
                    assert got.gt_saliency is None
                else:
                    np.testing.assert_array_equal(got.gt_saliency, want.gt_saliency)
                assert got.gt_boxes == want.gt_boxes
                assert got.area == want.area
