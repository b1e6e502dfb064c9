"""Edge maps for EdgeBoxes: Dollar's triangle filter and gradient, depth jumps, OpenCV's NMS."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rliac_data.errors import EvaluationError
from rliac_data.frame import Frame
from rliac_eval.boxes import EdgeDetector, EdgeSettings
from rliac_eval.boxes.edges import (
    depth_jump_edges,
    forest_detector,
    gradient_edges,
    options_only_detector,
    triangle_kernel,
    triangle_smooth,
)

#: A one-tree, one-leaf forest in OpenCV's model format: every patch predicts two edge bins.
TINY_FOREST = """%YAML:1.0
---
options:
   stride: 2
   shrinkNumber: 2
   patchSize: 32
   patchInnerSize: 16
   numberOfGradientOrientations: 4
   gradientSmoothingRadius: 0
   regFeatureSmoothingRadius: 2
   ssFeatureSmoothingRadius: 8
   gradientNormalizationRadius: 4
   selfsimilarityGridSize: 5
   numberOfTrees: 1
   numberOfTreesToEvaluate: 1
childs:
   - [ 0 ]
featureIds:
   - [ 0 ]
thresholds:
   - [ 0. ]
edgeBoundaries:
   - [ 0, 2 ]
edgeBins:
   - [ 0, 17 ]
"""


def frame_of(rgb: np.ndarray, depth: np.ndarray | None = None) -> Frame:
    return Frame("s/s_0", 0, rgb=rgb, depth_mm=depth)


def test_triangle_kernel_is_dollars_convtri() -> None:
    np.testing.assert_allclose(triangle_kernel(4), np.array([1, 2, 3, 4, 5, 4, 3, 2, 1]) / 25)
    # Separable smoothing preserves a constant image and the mean of a random one.
    image = np.random.default_rng(0).random((40, 50)).astype(np.float32)
    assert triangle_smooth(np.full((9, 9), 3.0, np.float32), 4) == pytest.approx(3.0)
    assert float(triangle_smooth(image, 2)[10:30, 10:40].mean()) == pytest.approx(
        float(image[10:30, 10:40].mean()), abs=0.02
    )


def test_gradient_peaks_on_colour_steps_and_is_scaled_to_one() -> None:
    rgb = np.full((40, 60, 3), 100, np.uint8)
    rgb[:, 30:, 2] = 200  # a step in the blue channel only
    edges = gradient_edges(rgb)
    assert edges.dtype == np.float32 and edges.max() == pytest.approx(1.0)
    assert set(np.argmax(edges, axis=1).tolist()) <= {29, 30}
    assert edges[:, :20].max() < 1e-6 and edges[:, 40:].max() < 1e-6


def test_depth_jumps_are_relative_ignore_holes_and_slopes() -> None:
    depth = np.full((40, 80), 2000, np.uint16)
    depth[:, 40:] = 4000  # doubling: a jump of 1
    depth[:5, :] = 0  # no reading: not a jump to 0
    jump = depth_jump_edges(depth, depth_jump=0.05)
    assert jump[20, 39] == 1.0 and jump[20, 40] == 1.0 and jump[20, 10] == 0.0
    assert jump[5, 10] == 0.0  # beside the hole
    half = depth_jump_edges((depth // 2).astype(np.uint16), depth_jump=0.05)
    np.testing.assert_array_equal(jump, half)  # relative: the same at half the distance
    # A floor seen at a slant: 0.5 % a row is no edge; a 7.5 % step on it is one.
    floor = np.repeat(1000 * 1.005 ** np.arange(60), 50).reshape(60, 50).astype(np.uint16)
    assert depth_jump_edges(floor, depth_jump=0.05).max() == 0.0
    floor[30:] = (floor[30:] * 1.075).astype(np.uint16)
    step = 1.075 * 1.005**2 - 1  # max / min - 1 over the 3 rows around the step
    assert depth_jump_edges(floor, depth_jump=0.05)[30, 10] == pytest.approx(step / 0.1, abs=0.01)


def test_rgbd_finds_an_object_of_the_background_colour() -> None:
    rgb = np.full((60, 80, 3), 120, np.uint8)
    depth = np.full((60, 80), 3000, np.uint16)
    depth[20:40, 30:50] = 1500
    grey = EdgeDetector(EdgeSettings("gradient")).magnitude(frame_of(rgb, depth))
    rgbd = EdgeDetector(EdgeSettings("rgbd")).magnitude(frame_of(rgb, depth))
    assert float(grey.max()) == 0.0
    assert rgbd[30, 29] > 0.5 and rgbd[30, 10] == 0.0


def test_nms_thins_edges_and_orientation_is_in_range() -> None:
    rgb = np.full((60, 80, 3), 60, np.uint8)
    rgb[:, 40:] = 200
    thin, orientation = EdgeDetector(EdgeSettings())(frame_of(rgb))
    wide = gradient_edges(rgb)
    row = 30
    assert np.count_nonzero(wide[row] > 0.1) >= 6
    assert np.count_nonzero(thin[row] > 0.1) <= 2
    assert float(orientation.min()) >= 0.0 and float(orientation.max()) < np.pi
    # Dollar's convention: the orientation of the gradient (the edge's normal), mod pi.
    assert min(orientation[row, 39], np.pi - orientation[row, 39]) < 0.05
    # A horizontal edge: pi / 2, once noise makes the mixed derivative non-zero (with an
    # exactly zero one, OpenCV's formula, like Dollar's, multiplies by sign(0) and gives 0).
    noise = np.random.default_rng(2).integers(-2, 3, rgb.shape)
    flipped = np.ascontiguousarray(rgb.transpose(1, 0, 2) + noise.transpose(1, 0, 2), np.uint8)
    _, across = EdgeDetector(EdgeSettings())(frame_of(flipped))
    assert across[39, row] == pytest.approx(np.pi / 2, abs=0.05)


def test_options_only_detector_and_a_user_forest(tmp_path: Path) -> None:
    assert options_only_detector(4) is not None
    model = tmp_path / "forest.yml"
    model.write_text(TINY_FOREST)
    rgb = np.random.default_rng(1).integers(0, 255, (64, 80, 3), dtype=np.uint8)
    detector = EdgeDetector(EdgeSettings("sed", sed_model=str(model)))
    edges = detector.magnitude(frame_of(rgb))
    assert edges.shape == (64, 80) and np.isfinite(edges).all() and edges.max() > 0
    thin, _ = detector(frame_of(rgb))
    assert thin.shape == (64, 80)


def test_bad_sed_models_fail_in_one_line(tmp_path: Path) -> None:
    with pytest.raises(EvaluationError, match="no such file"):
        forest_detector(tmp_path / "none.yml.gz")
    empty = tmp_path / "options.yml"
    empty.write_text(
        TINY_FOREST.split("childs:")[0].replace("numberOfTrees: 1", "numberOfTrees: 0")
    )
    with pytest.raises(EvaluationError, match="not a structured-edge forest"):
        forest_detector(empty)
    junk = tmp_path / "junk.yml"
    junk.write_text("this is not yaml: [")
    with pytest.raises(EvaluationError, match="sed-model"):
        forest_detector(junk)


def test_settings_are_checked() -> None:
    with pytest.raises(EvaluationError, match="--sed-model"):
        EdgeSettings("sed").check()
    with pytest.raises(EvaluationError, match="only used with --edges sed"):
        EdgeSettings("gradient", sed_model="m.yml.gz").check()
    with pytest.raises(EvaluationError, match="expected one of: gradient, rgbd, canny, sed"):
        EdgeSettings("sobel").check()
    with pytest.raises(EvaluationError, match="depth_jump"):
        EdgeSettings("rgbd", depth_jump=0).check()
    assert EdgeSettings("rgbd").fields == ("rgb", "depth_mm")
