"""Superpixel upsampling rules against hand-computed cases, and SEEDS itself."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from rliac_data.errors import EvaluationError
from rliac_eval.isl.superpixels import (
    Superpixels,
    centroid_cells,
    superpixel_count,
    superpixel_values,
    upsample,
)

# a 4x6 image, stride 2 -> 2x3 cells; cell (i, j) covers rows 2i..2i+1, cols 2j..2j+1
LOWRES = np.array([[0.0, 0.5, 1.0], [0.2, 0.4, 0.6]], np.float32)
LABELS = np.array(
    [
        [0, 0, 0, 1, 1, 1],
        [0, 0, 0, 1, 1, 1],
        [2, 2, 2, 2, 1, 1],
        [2, 2, 2, 2, 1, 1],
    ],
    np.int32,
)


def test_centroid_rule_by_hand() -> None:
    # label 0: pixels rows 0-1, cols 0-2 -> centroid (0.5, 1.0) -> cell (0, 0)
    #   (cell centres at 0.5 + 2i, 0.5 + 2j: col 1.0 is nearer 0.5 than 2.5)
    # label 1: rows 0-1 cols 3-5 and rows 2-3 cols 4-5: centroid y = (6*0.5 + 4*2.5)/10 = 1.3,
    #   x = (2*(3+4+5) + 2*(4+5))/10 = 4.2 -> cell (round(0.4), round(1.85)) = (0, 2)
    # label 2: rows 2-3 cols 0-3: centroid (2.5, 1.5) -> cell (1, round(0.5)=0)
    cells = centroid_cells(LABELS, 2, (2, 3))
    np.testing.assert_array_equal(cells, [[0, 0], [0, 2], [1, 0]])
    np.testing.assert_allclose(superpixel_values(LOWRES, LABELS, 2, "centroid"), [0.0, 1.0, 0.2])


def test_mean_rule_by_hand() -> None:
    # label 0: cells (0,0) x4 px, (0,1) x2 px -> (4*0 + 2*0.5)/6
    # label 1: (0,1) x2, (0,2) x4, (1,2) x4 -> (2*0.5 + 4*1.0 + 4*0.6)/10
    # label 2: (1,0) x4, (1,1) x4 -> (4*0.2 + 4*0.4)/8
    expected = [1.0 / 6.0, 7.4 / 10.0, 0.3]
    np.testing.assert_allclose(superpixel_values(LOWRES, LABELS, 2, "mean"), expected, rtol=1e-6)
    full = upsample(LOWRES, LABELS, 2, "mean")
    assert full.shape == LABELS.shape and full.dtype == np.float32
    assert full[3, 0] == pytest.approx(0.3)


def test_upsample_paints_superpixels_and_rejects_unknown_rule() -> None:
    full = upsample(LOWRES, LABELS, 2)
    np.testing.assert_allclose(full[LABELS == 1], 1.0)
    with pytest.raises(EvaluationError, match="rule"):
        upsample(LOWRES, LABELS, 2, "max")  # type: ignore[arg-type]


def test_unused_labels_and_ragged_border() -> None:
    labels = np.zeros((5, 5), np.int32)
    labels[:, 3:] = 3  # labels 1 and 2 unused; image not a multiple of the stride
    low = np.array([[1.0, 2.0], [3.0, 4.0]], np.float32)
    values = superpixel_values(low, labels, 2, "mean")
    assert values.shape == (4,)
    # label 3: cols 3-4 -> cell col 1 (col 4 is beyond the last cell: clamped), rows 0-1 ->
    # cell row 0 (value 2), rows 2-4 -> cell row 1 (value 4, row 4 clamped): (4*2 + 6*4) / 10
    assert values[3] == pytest.approx(3.2)
    assert values[1] == values[2] == 0.0


def test_superpixel_count_scales_with_area() -> None:
    assert superpixel_count(640, 480) == 350
    assert superpixel_count(320, 240) == 88
    assert superpixel_count(1280, 960) == 1400
    assert superpixel_count(4, 4) == 1


def test_seeds_labels_deterministic(make_scene: Any) -> None:
    rgb = make_scene(7, width=320, height=240).rgb
    a = Superpixels().segment(rgb)
    b = Superpixels().segment(rgb)
    np.testing.assert_array_equal(a, b)
    assert a.shape == (240, 320) and a.dtype == np.int32
    n = len(np.unique(a))
    assert 40 <= n <= 120  # about 88 requested; SEEDS rounds to its block grid
