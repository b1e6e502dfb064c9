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
        import cv2  # 10x numpy's reversed-stride copy, and it releases the GIL

        code = cv2.COLOR_BGR2RGB if encoding == "bgr8" else cv2.COLOR_BGRA2RGB
        return np.asarray(cv2.cvtColor(np.ascontiguousarray(pixels), code))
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


# -- sensor_msgs/CompressedImage (image_transport "compressed" / "compressedDepth") --

#: Length of the compressedDepth config header: int32 format, float32 depthParam[2].
COMPRESSED_DEPTH_HEADER_BYTES = 12
_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
_JPEG_MAGIC = b"\xff\xd8"


def _imdecode(data: np.ndarray | bytes | memoryview, flags: int, what: str) -> np.ndarray:
    import cv2

    buf = np.frombuffer(data, dtype=np.uint8) if not isinstance(data, np.ndarray) else data
    image = cv2.imdecode(buf.reshape(-1).view(np.uint8), flags) if buf.size else None
    if image is None:
        msg = f"Cannot decode the {what}: {buf.size} bytes are not a readable PNG or JPEG"
        raise DatasetError(msg)
    return np.asarray(image)


def compressed_rgb_array(msg: Any) -> np.ndarray:
    """HxWx3 uint8 RGB pixels of a sensor_msgs/CompressedImage (jpeg or png).

    The ``format`` field (``"bgr8; jpeg compressed bgr8"``, ``"png"``, ...) names
    the codec; cv2 decodes to BGR, mono images are expanded to three channels.
    """
    import cv2

    fmt = str(msg.format).lower()
    data = np.asarray(msg.data, dtype=np.uint8)
    head = data[:8].tobytes()
    if not (
        "jpeg" in fmt or "jpg" in fmt or "png" in fmt or head.startswith((_PNG_MAGIC, _JPEG_MAGIC))
    ):
        msg_ = f"Unknown CompressedImage format {msg.format!r}; expected jpeg or png"
        raise DatasetError(msg_)
    image = _imdecode(data, cv2.IMREAD_UNCHANGED, f"compressed image ({msg.format})")
    if image.dtype != np.uint8:
        msg_ = f"Expected an 8-bit colour CompressedImage, but got {image.dtype} pixels"
        raise DatasetError(msg_)
    if image.ndim == 2:
        return np.repeat(image[:, :, None], 3, axis=2)
    if image.shape[2] == 4:
        image = image[:, :, :3]
    return np.ascontiguousarray(image[:, :, ::-1])


def compressed_depth_mm_array(msg: Any) -> np.ndarray:
    """HxW uint16 depth (mm, 0 = no reading) of a ``compressedDepth`` CompressedImage.

    The payload is a 12-byte config header followed by a 16-bit PNG (format
    ``"16UC1; compressedDepth"`` or ``"16UC1; compressedDepth png"``). The
    inverse-depth 32FC1 variant is not supported.
    """
    import cv2

    fmt = str(msg.format)
    if "compressedDepth" not in fmt or not fmt.strip().startswith(("16UC1", "mono16")):
        msg_ = f"Unknown compressedDepth format {fmt!r}; expected '16UC1; compressedDepth'"
        raise DatasetError(msg_)
    data = np.asarray(msg.data, dtype=np.uint8)
    payload = data[COMPRESSED_DEPTH_HEADER_BYTES:]
    if payload[:8].tobytes() != _PNG_MAGIC:
        # Some drivers omit the config header: accept a bare PNG too.
        payload = data if data[:8].tobytes() == _PNG_MAGIC else payload
    depth = _imdecode(payload, cv2.IMREAD_UNCHANGED, f"compressedDepth image ({fmt})")
    if depth.dtype != np.uint16 or depth.ndim != 2:
        msg_ = f"Expected a 16-bit one-channel depth PNG, but got {depth.dtype} {depth.shape}"
        raise DatasetError(msg_)
    return depth


def encode_compressed_rgb(
    rgb: np.ndarray, codec: str = "png", *, jpeg_quality: int = 95
) -> tuple[str, np.ndarray]:
    """``(format, data)`` fields of a CompressedImage of HxWx3 uint8 RGB pixels.

    Args:
        rgb: HxWx3 uint8, RGB order.
        codec: ``png`` (lossless) or ``jpeg``.
        jpeg_quality: 0..100 for jpeg.
    """
    import cv2

    if codec not in ("png", "jpeg"):
        msg = f"Expected codec png or jpeg, but got {codec!r}"
        raise DatasetError(msg)
    bgr = np.ascontiguousarray(rgb[:, :, ::-1])
    params = (
        [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality]
        if codec == "jpeg"
        else [cv2.IMWRITE_PNG_COMPRESSION, 1]
    )
    ok, buf = cv2.imencode(".jpg" if codec == "jpeg" else ".png", bgr, params)
    if not ok:
        msg = f"cv2 could not encode a {rgb.shape} image as {codec}"
        raise DatasetError(msg)
    return f"bgr8; {codec} compressed bgr8", np.asarray(buf, dtype=np.uint8).reshape(-1)


def encode_compressed_depth(depth_mm: np.ndarray) -> tuple[str, np.ndarray]:
    """``(format, data)`` fields of a compressedDepth CompressedImage of uint16 mm depth.

    The data is the 12-byte config header (format PNG = 1, two unused float
    parameters) followed by a 16-bit PNG, as image_transport's plugin writes it.
    """
    import cv2

    if depth_mm.dtype != np.uint16 or depth_mm.ndim != 2:
        msg = f"Expected HxW uint16 depth (mm), but got {depth_mm.dtype} {depth_mm.shape}"
        raise DatasetError(msg)
    ok, buf = cv2.imencode(".png", depth_mm, [cv2.IMWRITE_PNG_COMPRESSION, 1])
    if not ok:
        msg = f"cv2 could not encode a {depth_mm.shape} depth image as PNG"
        raise DatasetError(msg)
    header = np.array([1], dtype="<i4").tobytes() + np.zeros(2, dtype="<f4").tobytes()
    data = np.concatenate(
        [np.frombuffer(header, dtype=np.uint8), np.asarray(buf, np.uint8).reshape(-1)]
    )
    return "16UC1; compressedDepth png", data


__all__ = [
    "COMPRESSED_DEPTH_HEADER_BYTES",
    "compressed_depth_mm_array",
    "compressed_rgb_array",
    "depth_mm_array",
    "encode_compressed_depth",
    "encode_compressed_rgb",
    "image_array",
    "image_fields",
    "rgb_array",
]
