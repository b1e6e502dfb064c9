"""Image decoding of bag messages: raw encodings, CompressedImage and compressedDepth."""

from __future__ import annotations

from types import SimpleNamespace

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rliac_data.errors import DatasetError
from rliac_data.mcap.images import (
    compressed_depth_mm_array,
    compressed_rgb_array,
    depth_mm_array,
    encode_compressed_depth,
    encode_compressed_rgb,
    image_fields,
    rgb_array,
)


def image(array: np.ndarray, encoding: str) -> SimpleNamespace:
    return SimpleNamespace(**image_fields(array, encoding))


@settings(max_examples=25, deadline=None)
@given(arrays(np.uint8, st.tuples(st.integers(1, 9), st.integers(1, 9), st.just(3))))
def test_png_rgb_roundtrip_is_lossless(rgb: np.ndarray) -> None:
    fmt, data = encode_compressed_rgb(rgb, "png")
    assert "png" in fmt
    np.testing.assert_array_equal(compressed_rgb_array(SimpleNamespace(format=fmt, data=data)), rgb)


@settings(max_examples=25, deadline=None)
@given(arrays(np.uint16, st.tuples(st.integers(1, 9), st.integers(1, 9))))
def test_compressed_depth_roundtrip_is_lossless(depth: np.ndarray) -> None:
    fmt, data = encode_compressed_depth(depth)
    assert fmt.startswith("16UC1; compressedDepth") and data[:4].tobytes() == b"\x01\0\0\0"
    np.testing.assert_array_equal(
        compressed_depth_mm_array(SimpleNamespace(format=fmt, data=data)), depth
    )


def test_compressed_depth_matches_cv2_png_after_the_12_byte_header() -> None:
    depth = (np.arange(48, dtype=np.uint16) * 1000).reshape(6, 8)
    _, data = encode_compressed_depth(depth)
    ref = cv2.imdecode(data[12:], cv2.IMREAD_UNCHANGED)
    np.testing.assert_array_equal(ref, depth)
    # A bare PNG (some drivers omit the header) decodes too.
    ok, png = cv2.imencode(".png", depth)
    assert ok
    bare = SimpleNamespace(format="16UC1; compressedDepth", data=png.reshape(-1))
    np.testing.assert_array_equal(compressed_depth_mm_array(bare), depth)


def test_jpeg_and_raw_encodings() -> None:
    y, x = np.mgrid[0:32, 0:40]
    # A smooth image (jpeg's chroma subsampling blurs sharp colour edges).
    rgb = np.dstack([x * 6, y * 7, 255 - x * 3]).astype(np.uint8)
    fmt, data = encode_compressed_rgb(rgb, "jpeg", jpeg_quality=98)
    decoded = compressed_rgb_array(SimpleNamespace(format=fmt, data=data))
    assert np.abs(decoded.astype(int) - rgb.astype(int)).mean() < 3.0
    np.testing.assert_array_equal(rgb_array(image(rgb[:, :, ::-1].copy(), "bgr8")), rgb)
    np.testing.assert_array_equal(rgb_array(image(rgb, "rgb8")), rgb)
    grey = rgb[:, :, 0].copy()
    np.testing.assert_array_equal(rgb_array(image(grey, "mono8")), np.dstack([grey] * 3))
    mm = np.array([[0, 1, 4500], [65535, 1234, 7]], dtype=np.uint16)
    metres = mm.astype(np.float32) / np.float32(1000)
    metres[0, 0] = np.nan
    np.testing.assert_array_equal(depth_mm_array(image(metres, "32FC1")), mm)


def test_unreadable_payloads_raise_dataset_errors() -> None:
    with pytest.raises(DatasetError, match="Cannot decode"):
        compressed_rgb_array(SimpleNamespace(format="png", data=np.zeros(20, np.uint8)))
    with pytest.raises(DatasetError, match="Unknown CompressedImage format"):
        compressed_rgb_array(SimpleNamespace(format="theora", data=np.zeros(20, np.uint8)))
    with pytest.raises(DatasetError, match="Unknown compressedDepth format"):
        compressed_depth_mm_array(
            SimpleNamespace(format="32FC1; compressedDepth", data=np.zeros(20, np.uint8))
        )
