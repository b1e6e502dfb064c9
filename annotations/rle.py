"""COCO run-length encoding of binary masks, the codec of the annotation file.

The encoding is the one of the COCO API (``pycocotools.mask``): runs over
the mask in column-major (Fortran) order, alternating 0 and 1 and starting
with a run of zeros (possibly empty); *compressed* RLE writes the counts as
a string, each count after the second as the difference to the count two
before, in 5-bit groups offset into printable ASCII. It is written here (a
few lines of numpy) instead of depending on pycocotools, whose wheels lag
behind Python releases; the tests check it against pycocotools.

An RLE is a dict ``{"size": [height, width], "counts": str}`` (compressed) or
with ``counts`` a list of ints (uncompressed; read, never written).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from rliac_data.errors import DatasetError


def runs(mask: np.ndarray) -> list[int]:
    """Run lengths of a binary HxW mask in column-major order, zeros first."""
    flat = np.asarray(mask, dtype=bool).ravel(order="F")
    if flat.size == 0:
        return []
    changes = np.flatnonzero(flat[1:] != flat[:-1]) + 1
    bounds = np.concatenate(([0], changes, [flat.size]))
    counts = np.diff(bounds).tolist()
    return [0, *counts] if flat[0] else counts


def _counts_to_string(counts: Sequence[int]) -> str:
    out: list[str] = []
    for i, count in enumerate(counts):
        x = int(count) - (int(counts[i - 2]) if i > 2 else 0)
        more = True
        while more:
            c = x & 0x1F
            x >>= 5  # arithmetic shift: negative differences end in all ones
            more = x != -1 if c & 0x10 else x != 0
            if more:
                c |= 0x20
            out.append(chr(c + 48))
    return "".join(out)


def _counts_from_string(text: str) -> list[int]:
    counts: list[int] = []
    p = 0
    while p < len(text):
        x = k = 0
        more = True
        while more:
            if p >= len(text):
                msg = f"Expected a COCO RLE string, but it ends inside a count ({text[:40]!r})"
                raise DatasetError(msg)
            c = ord(text[p]) - 48
            if not 0 <= c < 64:
                msg = f"Expected a COCO RLE string, but found the character {text[p]!r}"
                raise DatasetError(msg)
            x |= (c & 0x1F) << (5 * k)
            more = bool(c & 0x20)
            p += 1
            k += 1
            if not more and c & 0x10:
                x |= -1 << (5 * k)
        if len(counts) > 2:
            x += counts[-2]
        counts.append(x)
    return counts


def encode(mask: np.ndarray) -> dict[str, Any]:
    """Compressed COCO RLE of a binary HxW mask (any non-zero value is 1)."""
    mask = np.asarray(mask)
    if mask.ndim != 2:
        msg = f"Expected an HxW mask, but got shape {mask.shape}"
        raise DatasetError(msg)
    h, w = mask.shape
    return {"size": [int(h), int(w)], "counts": _counts_to_string(runs(mask))}


def decode(rle: Mapping[str, Any]) -> np.ndarray:
    """The HxW boolean mask of a COCO RLE (compressed or not).

    Raises:
        DatasetError: not an RLE, or its runs do not fill ``size``.
    """
    try:
        h, w = (int(v) for v in rle["size"])
        raw = rle["counts"]
    except (KeyError, TypeError, ValueError) as err:
        msg = f"Expected a COCO RLE with 'size' [h, w] and 'counts', but got {str(rle)[:80]}"
        raise DatasetError(msg) from err
    if isinstance(raw, bytes):
        raw = raw.decode("ascii")
    counts = _counts_from_string(raw) if isinstance(raw, str) else [int(c) for c in raw]
    if any(c < 0 for c in counts) or sum(counts) != h * w:
        msg = f"Expected COCO RLE runs covering {h}x{w} = {h * w} pixels, but they cover {sum(counts)}"
        raise DatasetError(msg)
    values = np.arange(len(counts)) % 2 == 1
    flat = np.repeat(values, counts)
    return flat.reshape((h, w), order="F")


def area(rle: Mapping[str, Any]) -> int:
    """Number of pixels set in ``rle``."""
    raw = rle["counts"]
    counts = _counts_from_string(raw) if isinstance(raw, str) else [int(c) for c in raw]
    return int(sum(counts[1::2]))


__all__ = ["area", "decode", "encode", "runs"]
