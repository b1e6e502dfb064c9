"""CNN features: GoogLeNet-CAM (Zhou et al. 2016) or any torch module and layer.

torch is imported only when an extractor is built, so the rest of ISL (and
every ``--help``) works without it. Weights always come from a local file
(a ``state_dict`` read with ``torch.load(weights_only=True)``); nothing is
ever downloaded.

The GoogLeNet-CAM network follows the Caffe model of Zhou et al.: GoogLeNet
(Szegedy et al. 2015) up to ``inception_4e`` (pool4 and inception 5 removed),
then ``CAM_conv`` (3x3, 1024 maps, 2 groups, ReLU), global average pooling and
``CAM_fc`` (1000 ImageNet classes). Caffe's ceil-mode pooling is kept, so a
WxH image gives ceil-ish W/16 x H/16 maps (40x30 for 640x480). Inputs are BGR
0..255 minus the Caffe mean (104, 117, 123), fed at their own size. Caffe
weights must be converted to this module's ``state_dict`` names (see
``GoogLeNetCAM``) by the user.
"""

from __future__ import annotations

import importlib
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.errors import EvaluationError, RliacWarning
from rliac_eval.isl.features.base import FEATURES, FeatureExtractor, FeatureMap, check_rgb

#: Caffe ImageNet mean in BGR order (0..255).
CAFFE_MEAN_BGR = (104.0, 117.0, 123.0)

#: Inception blocks of GoogLeNet up to 4e: (name, in, 1x1, 3x3 reduce, 3x3, 5x5 reduce, 5x5, pool proj).
INCEPTION_SPECS: tuple[tuple[str, int, int, int, int, int, int, int], ...] = (
    ("inception_3a", 192, 64, 96, 128, 16, 32, 32),
    ("inception_3b", 256, 128, 128, 192, 32, 96, 64),
    ("inception_4a", 480, 192, 96, 208, 16, 48, 64),
    ("inception_4b", 512, 160, 112, 224, 24, 64, 64),
    ("inception_4c", 512, 128, 128, 256, 24, 64, 64),
    ("inception_4d", 512, 112, 144, 288, 32, 64, 64),
    ("inception_4e", 528, 256, 160, 320, 32, 128, 128),
)


def build_googlenet_cam(n_classes: int = 1000, cam_channels: int = 1024) -> Any:
    """A new (randomly initialised) GoogLeNet-CAM ``torch.nn.Module``."""
    from torch import nn

    class Inception(nn.Module):
        def __init__(self, c_in: int, c1: int, c3r: int, c3: int, c5r: int, c5: int, cp: int):
            super().__init__()
            relu = nn.ReLU(inplace=True)
            self.b1 = nn.Sequential(nn.Conv2d(c_in, c1, 1), relu)
            self.b3 = nn.Sequential(
                nn.Conv2d(c_in, c3r, 1), relu, nn.Conv2d(c3r, c3, 3, padding=1), relu
            )
            self.b5 = nn.Sequential(
                nn.Conv2d(c_in, c5r, 1), relu, nn.Conv2d(c5r, c5, 5, padding=2), relu
            )
            self.bp = nn.Sequential(
                nn.MaxPool2d(3, 1, padding=1, ceil_mode=True), nn.Conv2d(c_in, cp, 1), relu
            )

        def forward(self, x: Any) -> Any:
            import torch

            return torch.cat([self.b1(x), self.b3(x), self.b5(x), self.bp(x)], dim=1)

    class GoogLeNetCAM(nn.Module):
        """GoogLeNet to inception_4e, then cam_conv (conv + ReLU), GAP and cam_fc."""

        def __init__(self) -> None:
            super().__init__()
            self.conv1 = nn.Sequential(
                nn.Conv2d(3, 64, 7, stride=2, padding=3), nn.ReLU(inplace=True)
            )
            self.pool1 = nn.MaxPool2d(3, 2, ceil_mode=True)
            self.norm1 = nn.LocalResponseNorm(5, alpha=1e-4, beta=0.75)
            self.conv2_reduce = nn.Sequential(nn.Conv2d(64, 64, 1), nn.ReLU(inplace=True))
            self.conv2 = nn.Sequential(nn.Conv2d(64, 192, 3, padding=1), nn.ReLU(inplace=True))
            self.norm2 = nn.LocalResponseNorm(5, alpha=1e-4, beta=0.75)
            self.pool2 = nn.MaxPool2d(3, 2, ceil_mode=True)
            for name, *spec in INCEPTION_SPECS[:2]:
                self.add_module(name, Inception(*spec))
            self.pool3 = nn.MaxPool2d(3, 2, ceil_mode=True)
            for name, *spec in INCEPTION_SPECS[2:]:
                self.add_module(name, Inception(*spec))
            self.cam_conv = nn.Sequential(
                nn.Conv2d(832, cam_channels, 3, padding=1, groups=2), nn.ReLU(inplace=True)
            )
            self.cam_fc = nn.Linear(cam_channels, n_classes)

        def features(self, x: Any) -> Any:
            x = self.norm1(self.pool1(self.conv1(x)))
            x = self.pool2(self.norm2(self.conv2(self.conv2_reduce(x))))
            for i, (name, *_) in enumerate(INCEPTION_SPECS):
                if i == 2:
                    x = self.pool3(x)
                x = getattr(self, name)(x)
            return self.cam_conv(x)

        def forward(self, x: Any) -> Any:
            return self.cam_fc(self.features(x).mean(dim=(2, 3)))

    return GoogLeNetCAM()


def _build_module(architecture: str) -> Any:
    if architecture == "googlenet-cam":
        return build_googlenet_cam()
    mod_name, sep, attr = architecture.partition(":")
    if not sep:
        msg = (
            "Expected architecture 'googlenet-cam' or 'package.module:Factory', "
            f"but got {architecture!r}"
        )
        raise EvaluationError(msg)
    try:
        factory = getattr(importlib.import_module(mod_name), attr)
    except (ImportError, AttributeError) as err:
        msg = f"Cannot import network {architecture!r}: {err}"
        raise EvaluationError(msg) from err
    return factory()


def load_weights(module: Any, weights: str | Path) -> None:
    """Load a local ``state_dict`` file into ``module`` (strict key match)."""
    import torch

    path = Path(weights)
    if not path.is_file():
        msg = f"Weights file {path} does not exist (weights are never downloaded)"
        raise EvaluationError(msg)
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:
        msg = f"Cannot read weights {path} as a torch state_dict: {err}"
        raise EvaluationError(msg) from err
    try:
        module.load_state_dict(state)
    except RuntimeError as err:
        first = str(err).splitlines()[0]
        msg = f"Weights {path} do not fit the network: {first}"
        raise EvaluationError(msg) from err


@FEATURES.register("cnn")
class CNNFeatures(FeatureExtractor):
    """Maps of one layer of a torch network (default: GoogLeNet-CAM ``cam_conv``).

    Args:
        weights: local state_dict file; None keeps the random initialisation
            (tests only: random features are meaningless), and building the
            GoogLeNet-CAM network then warns (:class:`~rliac_data.errors.RliacWarning`).
        architecture: "googlenet-cam" or "package.module:Factory" (a callable
            returning a ``torch.nn.Module``).
        layer: name of the submodule (as in ``named_modules``) whose output
            is the feature map.
        stride: image px per map cell; None = 16 for GoogLeNet-CAM, else
            measured from the first image.
        mean_bgr: value subtracted from the BGR 0..255 input.
        module: an already built ``torch.nn.Module`` (overrides
            ``architecture``; such an extractor cannot be saved with a model).
    """

    def __init__(
        self,
        weights: str | Path | None = None,
        architecture: str = "googlenet-cam",
        layer: str = "cam_conv",
        stride: int | None = None,
        mean_bgr: tuple[float, float, float] = CAFFE_MEAN_BGR,
        module: Any = None,
    ) -> None:
        self.weights = None if weights is None else str(weights)
        self.architecture = architecture
        self.layer = layer
        self.stride = stride
        self.mean_bgr = tuple(float(v) for v in mean_bgr)
        self.module = module
        self._net: Any = None
        self._captured: list[Any] = []

    def get_params(self) -> dict[str, Any]:
        """Hyperparameters by name (not ``module``: it cannot be serialised)."""
        if self.module is not None:
            msg = "A CNN extractor built from a module object cannot be saved; use architecture"
            raise EvaluationError(msg)
        return {
            "weights": self.weights,
            "architecture": self.architecture,
            "layer": self.layer,
            "stride": self.stride,
            "mean_bgr": list(self.mean_bgr),
        }

    def network(self) -> Any:
        """The torch module, built and loaded on first use (eval mode)."""
        if self._net is None:
            net = self.module if self.module is not None else _build_module(self.architecture)
            if self.weights is not None:
                load_weights(net, self.weights)
            elif self.module is None and self.architecture == "googlenet-cam":
                msg = (
                    "CNN features (googlenet-cam) without a weights file: the network keeps "
                    "its random initialisation and its features are meaningless; give "
                    "weights=PATH (--weights) for real features"
                )
                warnings.warn(msg, RliacWarning, stacklevel=3)
            net.eval()
            layers = dict(net.named_modules())
            if self.layer not in layers:
                msg = f"Network has no layer {self.layer!r}; layers: {', '.join(list(layers)[1:20])}..."
                raise EvaluationError(msg)
            layers[self.layer].register_forward_hook(lambda _m, _i, out: self._captured.append(out))
            self._net = net
        return self._net

    def forward(self, rgb: np.ndarray) -> tuple[Any, Any]:
        """(layer maps 1 x C x H' x W', network output) of an RGB image, as torch tensors."""
        import torch

        check_rgb(rgb)
        net = self.network()
        bgr = rgb[:, :, ::-1].astype(np.float32) - np.asarray(self.mean_bgr, dtype=np.float32)
        x = torch.from_numpy(np.ascontiguousarray(bgr.transpose(2, 0, 1)))[None]
        self._captured.clear()
        with torch.inference_mode():
            out = net(x)
        if not self._captured:
            msg = f"Layer {self.layer!r} was not run by the network's forward()"
            raise EvaluationError(msg)
        return self._captured[-1], out

    def extract_stride(self, rgb: np.ndarray, map_shape: tuple[int, ...]) -> int:
        """Image px per map cell for maps of ``map_shape`` (H', W', ...) of ``rgb``."""
        if self.stride is not None:
            return int(self.stride)
        if self.architecture == "googlenet-cam" and self.module is None:
            return 16
        return max(1, round(rgb.shape[0] / map_shape[0]))

    def extract(self, rgb: np.ndarray) -> FeatureMap:
        """The layer's maps as H' x W' x C float32 with their stride (px)."""
        maps, _ = self.forward(rgb)
        values = maps[0].permute(1, 2, 0).contiguous().numpy().astype(np.float32, copy=False)
        return FeatureMap(values=values, stride=self.extract_stride(rgb, values.shape))


__all__ = [
    "CAFFE_MEAN_BGR",
    "INCEPTION_SPECS",
    "CNNFeatures",
    "build_googlenet_cam",
    "load_weights",
]
