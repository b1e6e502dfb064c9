"""Feature extractors: shapes, stride, determinism, weights round trip."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from rliac_data.errors import EvaluationError, RliacWarning
from rliac_eval.isl.features import FEATURES, FeatureMap, get_features
from rliac_eval.isl.features.cnn import CNNFeatures, build_googlenet_cam
from rliac_eval.isl.features.make3d import Make3DFeatures


def test_registry_lists_both_and_rejects_unknown() -> None:
    assert {"make3d", "cnn"} <= set(FEATURES.names())
    with pytest.raises(EvaluationError, match="Unknown feature extractor 'sift'"):
        get_features("sift")


@pytest.mark.parametrize(("stride", "size"), [(4, (160, 120)), (2, (64, 48)), (4, (90, 70))])
def test_make3d_shape_stride_dtype(make_scene: Any, stride: int, size: tuple[int, int]) -> None:
    w, h = size
    rgb = make_scene(3, width=w, height=h).rgb
    fmap = Make3DFeatures(stride=stride).extract(rgb)
    assert isinstance(fmap, FeatureMap)
    assert fmap.stride == stride
    assert fmap.shape == (h // stride, w // stride)
    assert fmap.n_features == Make3DFeatures.N_FEATURES == 87
    assert fmap.values.dtype == np.float32
    assert np.isfinite(fmap.values).all()


def test_make3d_deterministic_and_meaningful(make_scene: Any) -> None:
    rgb = make_scene(5).rgb
    a = Make3DFeatures().extract(rgb).values
    b = Make3DFeatures().extract(rgb.copy()).values
    np.testing.assert_array_equal(a, b)
    flat = np.full_like(rgb, 128)
    f = Make3DFeatures().extract(flat).values
    # a flat image has no texture: all Laws/edge energies (features 9..50) vanish
    np.testing.assert_allclose(f[:, :, 9:51], 0.0, atol=1e-6)
    # and its local-average Y equals the pixel's Y everywhere (feature 0)
    np.testing.assert_allclose(f[:, :, 0], 128 / 255, atol=1e-3)


def test_make3d_context_reads_the_neighbour() -> None:
    rgb = np.zeros((120, 160, 3), np.uint8)
    rgb[:, 80:] = 255  # right half white
    f = Make3DFeatures(stride=4).extract(rgb).values
    # context at 50 px of a 640-px image = 12.5 px here -> 3 cells; "right" Y is feature 54
    assert f[15, 10, 54] == pytest.approx(0.0, abs=1e-3)
    assert f[15, 18, 54] == pytest.approx(1.0, abs=1e-2)  # cell 18+3=21 is white (x >= 80)


def test_make3d_rejects_non_rgb() -> None:
    with pytest.raises(EvaluationError, match="HxWx3 uint8"):
        Make3DFeatures().extract(np.zeros((10, 10), np.uint8))


@pytest.fixture(scope="module")
def cam_weights(tmp_path_factory: pytest.TempPathFactory) -> Path:
    torch.manual_seed(0)
    net = build_googlenet_cam()
    path = tmp_path_factory.mktemp("w") / "cam.pt"
    torch.save(net.state_dict(), path)
    return path


def test_googlenet_cam_stride_16_1024_maps(make_scene: Any, cam_weights: Path) -> None:
    rgb = make_scene(1, width=128, height=96).rgb
    fmap = CNNFeatures(weights=cam_weights).extract(rgb)
    assert fmap.stride == 16
    assert fmap.shape == (96 // 16, 128 // 16)
    assert fmap.n_features == 1024
    assert fmap.values.dtype == np.float32
    assert (fmap.values >= 0).all()  # after CAM_conv's ReLU


def test_cnn_weights_round_trip_and_determinism(make_scene: Any, cam_weights: Path) -> None:
    rgb = make_scene(2, width=96, height=64).rgb
    a = CNNFeatures(weights=cam_weights).extract(rgb).values
    b = CNNFeatures(weights=cam_weights).extract(rgb).values
    np.testing.assert_array_equal(a, b)
    # a fresh random initialisation: said loudly, never silently
    with pytest.warns(RliacWarning, match="without a weights file"):
        other = CNNFeatures().extract(rgb).values
    assert not np.allclose(a, other)


class Tiny(torch.nn.Module):
    def __init__(self) -> None:
        super().__init__()
        self.body = torch.nn.Sequential(
            torch.nn.Conv2d(3, 8, 3, stride=2, padding=1),
            torch.nn.ReLU(),
            torch.nn.Conv2d(8, 5, 3, stride=2, padding=1),
        )
        self.head = torch.nn.Linear(5, 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.body(x).mean(dim=(2, 3)))


def test_any_module_and_named_layer(make_scene: Any, tmp_path: Path) -> None:
    torch.manual_seed(1)
    net = Tiny()
    path = tmp_path / "tiny.pt"
    torch.save(net.state_dict(), path)
    rgb = make_scene(4, width=64, height=48).rgb
    ext = CNNFeatures(weights=path, module=Tiny(), layer="body.2")
    fmap = ext.extract(rgb)
    assert fmap.shape == (12, 16)
    assert fmap.n_features == 5
    assert fmap.stride == 4
    x = rgb[:, :, ::-1].astype(np.float32) - np.array([104.0, 117.0, 123.0], np.float32)
    with torch.no_grad():
        ref = net.body(torch.from_numpy(x.transpose(2, 0, 1).copy())[None])[0]
    np.testing.assert_allclose(fmap.values, ref.permute(1, 2, 0).numpy(), rtol=1e-5, atol=1e-5)
    hidden = CNNFeatures(weights=path, module=Tiny(), layer="body.1").extract(rgb)
    assert hidden.n_features == 8 and (hidden.values >= 0).all()


def test_cnn_errors(make_scene: Any, tmp_path: Path) -> None:
    rgb = make_scene(4, width=64, height=48).rgb
    with pytest.raises(EvaluationError, match="does not exist"):
        CNNFeatures(weights=tmp_path / "none.pt").extract(rgb)
    bad = tmp_path / "bad.pt"
    torch.save(Tiny().state_dict(), bad)
    with pytest.raises(EvaluationError, match="do not fit the network"):
        CNNFeatures(weights=bad).extract(rgb)
    with pytest.raises(EvaluationError, match="no layer 'nope'"):
        CNNFeatures(module=Tiny(), layer="nope").extract(rgb)
    with pytest.raises(EvaluationError, match="cannot be saved"):
        CNNFeatures(module=Tiny()).get_params()
