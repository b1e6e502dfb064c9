"""Built-in methods and the registry."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from rliac_data.errors import EvaluationError
from rliac_data.frame import Frame
from rliac_eval.methods import (
    METHODS,
    SaliencyMethod,
    get_method,
    ready_methods,
)
from rliac_eval.methods.segmentation_method import DepthSegmentation, mask_to_saliency
from rliac_eval.metrics import roc_auc


def _scene(seed: int = 0, size: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """A bright square of ``size`` px on a noisy grey background, and its mask."""
    rng = np.random.default_rng(seed)
    rgb = np.clip(rng.normal(100, 5, (120, 160, 3)), 0, 255).astype(np.uint8)
    target = np.zeros((120, 160), bool)
    target[40 : 40 + size, 60 : 60 + size] = True
    rgb[target] = (230, 230, 60)
    return rgb, target


def _frame(rgb: np.ndarray, **kw: object) -> Frame:
    depth = np.zeros(rgb.shape[:2], np.uint16)
    return Frame(name="a/b", stamp_ns=0, rgb=rgb, depth_mm=depth, **kw)  # type: ignore[arg-type]


def test_builtins_registered() -> None:
    assert set(ready_methods()) == {"bms", "spectral", "finegrained", "segmentation"}
    assert set(ready_methods()) < set(METHODS.names())
    with pytest.raises(EvaluationError, match=r"expected one of: .*bms"):
        get_method("nope")


def test_register_a_user_method() -> None:
    @METHODS.register("test-constant-half")
    class Half(SaliencyMethod):
        def __init__(self, value: float = 0.5) -> None:
            self.value = value

        def predict(self, frame: Frame) -> np.ndarray:
            return np.full(frame.rgb.shape[:2], self.value, np.float32)

    try:
        method = get_method("test-constant-half", value=0.25)
        assert method.get_params() == {"value": 0.25}
        assert METHODS.get("test-constant-half") is Half
        with pytest.raises(EvaluationError, match="already registered"):
            METHODS.register("bms")(Half)
    finally:  # the registry is process-wide: later tests (the CLI help in docs/cli.md) list it
        METHODS.remove("test-constant-half")


# Spectral residual finds small objects (its spectrum is taken at 64x64); BMS's
# opening of 13 iterations removes objects under 27 px, so it gets a larger one.
@pytest.mark.parametrize(("name", "size"), [("bms", 40), ("spectral", 20), ("finegrained", 20)])
def test_rgb_methods_find_the_object(name: str, size: int) -> None:
    rgb, target = _scene(size=size)
    smap = get_method(name).predict(_frame(rgb))
    assert smap.shape == target.shape
    assert smap.dtype == np.float32
    assert smap.min() >= 0.0 and smap.max() <= 1.0
    assert roc_auc(smap, target) > 0.75


def test_bms_by_hand_surroundedness() -> None:
    # A square of another colour surrounded by background: only it is surrounded.
    rgb = np.full((60, 80, 3), 90, np.uint8)
    rgb[20:40, 30:50] = (220, 220, 220)
    smap = get_method("bms", opening=0, dilation=0).predict(_frame(rgb))
    inside = smap[20:40, 30:50]
    assert inside.min() == 1.0
    assert smap[:, :25].max() == 0.0
    variants = [get_method("bms", variant=v).predict(_frame(rgb)) for v in ("paper", "reference")]
    assert all(v.shape == (60, 80) for v in variants)
    with pytest.raises(EvaluationError, match="variant"):
        get_method("bms", variant="x").predict(_frame(rgb))


def test_bms_opening_removes_small_objects_closing_keeps_them() -> None:
    rgb, target = _scene(size=20)
    assert roc_auc(get_method("bms").predict(_frame(rgb)), target) < 0.75
    assert roc_auc(get_method("bms", variant="reference").predict(_frame(rgb)), target) > 0.9


def test_bms_max_side_keeps_frame_size() -> None:
    rgb, target = _scene(1)
    smap = get_method("bms", max_side=80, opening=5).predict(_frame(rgb))
    assert smap.shape == target.shape
    assert roc_auc(smap, target) > 0.75


def test_segmentation_method_counts_unknown_as_not_salient() -> None:
    mask = np.array([[255, 0, 125, 75]], np.uint8)
    np.testing.assert_array_equal(mask_to_saliency(mask), [[255, 0, 0, 0]])
    rgb = np.zeros((1, 4, 3), np.uint8)
    method = DepthSegmentation()
    out = method.predict(_frame(rgb, segmentation=mask))
    np.testing.assert_array_equal(out, [[255, 0, 0, 0]])
    clone = pickle.loads(pickle.dumps(method))
    assert clone.get_params() == method.get_params()


def test_segmentation_method_segments_depth() -> None:
    from rliac_data.camera import Camera

    # A floor-less wall at 2 m: whatever the segmenter decides, the map is 0/255.
    camera = Camera.kinect(160, 120)
    depth = np.full((120, 160), 2000, np.uint16)
    frame = Frame(name="x", stamp_ns=0, rgb=np.zeros((120, 160, 3), np.uint8), depth_mm=depth)
    out = DepthSegmentation(camera=camera, profile="floor", use_stored=False).predict(frame)
    assert out.shape == (120, 160)
    assert set(np.unique(out)) <= {0, 255}
