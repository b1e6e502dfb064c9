"""Our COCO RLE codec against pycocotools, the COCO API itself."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rliac_data.annotations import rle
from rliac_data.errors import DatasetError

mask_api = pytest.importorskip("pycocotools.mask")


def _coco(mask: np.ndarray) -> dict:
    out = mask_api.encode(np.asfortranarray(mask.astype(np.uint8)))
    return {"size": list(out["size"]), "counts": out["counts"].decode("ascii")}


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
@settings(max_examples=60, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 40), st.integers(1, 40))))
def test_encode_equals_pycocotools_and_round_trips(mask: np.ndarray) -> None:
    ours = rle.encode(mask)
    assert ours == _coco(mask)
    assert np.array_equal(rle.decode(ours), mask)
    assert np.array_equal(mask_api.decode({**ours, "counts": ours["counts"].encode()}), mask)
    assert rle.area(ours) == int(mask.sum()) == int(mask_api.area(_coco_bytes(ours)))


def _coco_bytes(r: dict) -> dict:
    return {"size": r["size"], "counts": r["counts"].encode("ascii")}


def test_large_runs_and_negative_differences() -> None:
    mask = np.zeros((480, 640), bool)
    mask[100:380, 3:600] = True  # long runs: several 5-bit groups
    mask[0, 0] = True  # starts with a 1: an empty first run of zeros
    mask[479, 639] = True
    assert rle.encode(mask) == _coco(mask)
    assert np.array_equal(rle.decode(rle.encode(mask)), mask)


def test_uncompressed_counts_are_read() -> None:
    mask = np.array([[0, 1], [1, 1]], bool)  # column-major: 0, 1 | 1, 1
    assert np.array_equal(rle.decode({"size": [2, 2], "counts": [1, 3]}), mask)
    assert rle.runs(mask) == [1, 3]


def test_bad_rle_is_a_dataset_error() -> None:
    with pytest.raises(DatasetError, match=r"covering 3x3 = 9 pixels, but they cover 4"):
        rle.decode({"size": [3, 3], "counts": [1, 3]})
    with pytest.raises(DatasetError, match="size"):
        rle.decode({"counts": "abc"})
    with pytest.raises(DatasetError, match="character"):
        rle.decode({"size": [2, 2], "counts": "\x01"})
