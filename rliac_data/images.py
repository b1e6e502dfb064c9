"""sensor_msgs Image messages <-> numpy arrays.

Colour arrays are HxWx3 uint8 in RGB order whatever the wire encoding; depth
arrays keep the wire unit (16UC1: uint16 mm, 32FC1: float32 m).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rliac_data.errors import DatasetError

#: encoding -> (numpy dtype, channels)
_ENCODINGS: dict[str, tuple[str, int]] = {
    "rgb8": ("u1", 3),
    "bgr8": ("u1", 3),
    "rgba8": ("u1", 4),
    "bgra8": ("u1", 4),
    "mono8": ("u1", 1),
    "8UC1": ("u1", 1),
    "mono16": ("u2", 1),
    "16UC1": ("u2", 1),
    "32FC1": ("f4", 1),
}


def image_array(msg: Any) -> np.ndarray:
    """Pixels of a sensor_msgs/Image as an array in the wire encoding's channel order.

    Returns:
        HxW (one channel) or HxWxC array of the encoding's dtype, native endian.
    """
    try:
        kind, channels = _ENCODINGS[msg.encoding]
    except KeyError:
        known = ", ".join(sorted(_ENCODINGS))
        msg_ = f"Unknown image encoding {msg.encoding!r}; expected one of: {known}"
        raise DatasetError(msg_) from None
    dtype = np.dtype(("> " if msg.is_bigendian else "<").strip() + kind)
    itemsize = dtype.itemsize * channels
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    data = np.asarray(msg.data, dtype=np.uint8)
    if step < width * itemsize or data.size < step * height:
        msg_ = (
            f"Expected {height} rows of {step} bytes for a {width}x{height} {msg.encoding} "
            f"image, but got {data.size} bytes"
        )
        raise DatasetError(msg_)
    rows = data[: step * height].reshape(height, step)[:, : width * itemsize]
    pixels = np.ascontiguousarray(rows).view(dtype).reshape(height, width, channels)
    pixels = pixels.astype(dtype.newbyteorder("="), copy=False)
    return pixels[:, :, 0] if channels == 1 else pixels


def rgb_array(msg: Any) -> np.ndarray:
    """HxWx3 uint8 RGB pixels of a colour or mono sensor_msgs/Image."""
    pixels = image_array(msg)
    encoding = msg.encoding
    if encoding in ("rgb8", "rgba8"):
        return np.ascontiguousarray(pixels[:, :, :3])
    if encoding in ("bgr8", "bgra8"):
        return np.ascontiguousarray(pixels[:, :, 2::-1])
    if pixels.ndim == 2 and pixels.dtype == np.uint8:
        return np.repeat(pixels[:, :, None], 3, axis=2)
    msg_ = f"Expected a colour image (rgb8, bgr8, mono8), but got {encoding!r}"
    raise DatasetError(msg_)


def depth_mm_array(msg: Any, *, scale_m: float = 1.0) -> np.ndarray:
    """HxW uint16 depth (mm, 0 = no reading) of a 16UC1 or 32FC1 sensor_msgs/Image.

    Args:
        msg: the image; 16UC1/mono16 is taken as mm, 32FC1 as ``scale_m`` metres.
        scale_m: metres per unit of a float image.
    """
    pixels = image_array(msg)
    if pixels.dtype == np.uint16:
        return pixels
    if pixels.dtype == np.float32:
        mm = pixels.astype(np.float64) * (scale_m * 1000.0)
        valid = np.isfinite(mm) & (mm > 0) & (mm < 65535.5)
        return np.where(valid, np.rint(np.where(valid, mm, 0.0)), 0).astype(np.uint16)
    msg_ = f"Expected a depth image (16UC1, mono16, 32FC1), but got {msg.encoding!r}"
    raise DatasetError(msg_)


def image_fields(array: np.ndarray, encoding: str) -> dict[str, Any]:
    """Fields ``height, width, encoding, is_bigendian, step, data`` of a sensor_msgs/Image."""
    kind, channels = _ENCODINGS[encoding]
    expected = np.dtype("<" + kind)
    if array.dtype.kind != expected.kind or array.dtype.itemsize != expected.itemsize:
        msg = f"Expected {expected} pixels for {encoding}, but got {array.dtype}"
        raise DatasetError(msg)
    shape_ok = array.ndim == 2 if channels == 1 else array.ndim == 3 and array.shape[2] == channels
    if not shape_ok:
        msg = f"Expected {channels} channel(s) for {encoding}, but got shape {array.shape}"
        raise DatasetError(msg)
    height, width = array.shape[:2]
    data = np.ascontiguousarray(array, dtype=expected).reshape(-1).view(np.uint8)
    return {
        "height": height,
        "width": width,
        "encoding": encoding,
        "is_bigendian": 0,
        "step": width * channels * expected.itemsize,
        "data": data,
    }


__all__ = ["depth_mm_array", "image_array", "image_fields", "rgb_array"]
