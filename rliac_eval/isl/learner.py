"""Incremental saliency learning (ISL): the learner the exploration simulator drives.

Per observed frame (PAPER.md sections 2-4): features of the RGB image, the
depth segmentation as labels (resized to the feature map, nearest), the
cells labelled salient (255) or not salient (0) as samples; each update
retrains part of the online forest; a prediction is the forest's salient
probability at low resolution, brought to full resolution by SEEDS
superpixels. The error of a frame is ``1 - F1`` against its segmentation
(PAPER.md section 7).
"""

from __future__ import annotations

import json
from collections import OrderedDict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from rliac_data import __version__
from rliac_data.camera import Camera
from rliac_data.errors import EvaluationError
from rliac_data.files import atomic_path
from rliac_data.frame import Frame
from rliac_data.schema import NOT_SALIENT, SALIENT
from rliac_eval.isl.features import FeatureExtractor, FeatureMap, get_features
from rliac_eval.isl.forest import OnlineForest
from rliac_eval.isl.superpixels import Superpixels, centroid_cells, superpixel_values
from rliac_eval.metrics.f1 import f1_error

#: Model file format written by :meth:`IncrementalSaliencyLearner.save`.
MODEL_FORMAT = "rliac-isl-model"
MODEL_VERSION = 1

#: Cells of the fixed sampling grid of the reference code (per axis).
REFERENCE_GRID = 20

Segment = Callable[[np.ndarray], np.ndarray]


def reference_grid(shape: tuple[int, int]) -> np.ndarray:
    """HxW mask of the reference code's fixed sampling grid on a feature map of ``shape``.

    :data:`REFERENCE_GRID` rows and columns (fewer on a smaller map), evenly
    spread from the first to the last cell.
    """
    hc, wc = shape
    rows = np.linspace(0, hc - 1, min(REFERENCE_GRID, hc)).round().astype(np.int64)
    cols = np.linspace(0, wc - 1, min(REFERENCE_GRID, wc)).round().astype(np.int64)
    grid = np.zeros((hc, wc), dtype=bool)
    grid[np.ix_(rows, cols)] = True
    return grid


class ModelFileError(EvaluationError):
    """A saved ISL model cannot be read: not a model, or another format version."""


class IncrementalSaliencyLearner:
    """Online saliency model learnt from depth segmentation, predicting from RGB.

    Args:
        features: a :class:`FeatureExtractor` or a registered name ("make3d", "cnn").
        forest: the online forest; default ``OnlineForest(random_state=seed)``.
        superpixels: the upsampling; default SEEDS with the paper's rule, or the
            reference rule ("mean") when the forest's variant is "reference".
        seed: seed of the sample draws (and of the default forest).
        segmenter: callable depth_mm -> HxW mask used when a frame has no
            ``segmentation``; default a ``rliac_data.segmentation.Segmenter``
            with ``camera`` (default Kinect intrinsics at the frame size) and
            ``profile``, reset whenever the sequence (frame name up to the
            last "/") changes.
        profile: segmentation profile of the default segmenter ("floor" or "tabletop").
        camera: intrinsics of the default segmenter.
        sampling: "random" (paper: the forest keeps ``samples_per_frame`` random
            labelled cells) or "grid" (reference: a fixed 20x20 grid); None
            follows the forest's variant.
    """

    def __init__(
        self,
        features: FeatureExtractor | str = "make3d",
        forest: OnlineForest | None = None,
        superpixels: Superpixels | None = None,
        seed: int | None = 0,
        *,
        segmenter: Segment | None = None,
        profile: str = "floor",
        sampling: str | None = None,
        camera: Camera | None = None,
    ) -> None:
        self.features = get_features(features) if isinstance(features, str) else features
        self.forest = forest if forest is not None else OnlineForest(random_state=seed)
        reference = self.forest.variant == "reference"
        if superpixels is None:
            superpixels = Superpixels(rule="mean" if reference else "centroid")
        self.superpixels = superpixels
        self.seed = seed
        self.segmenter = segmenter
        self.profile = profile
        self.camera = camera
        self.sampling = sampling if sampling is not None else ("grid" if reference else "random")
        if self.sampling not in ("random", "grid"):
            msg = f"Expected sampling 'random' or 'grid', but got {self.sampling!r}"
            raise EvaluationError(msg)
        self._pending: list[tuple[np.ndarray, np.ndarray]] = []
        self._cache: OrderedDict[tuple[str, int], tuple[FeatureMap, np.ndarray | None]] = (
            OrderedDict()
        )
        self._default_segmenter: Any = None
        self.n_observed_ = 0

    # -- inputs -----------------------------------------------------------

    def _features(self, frame: Frame) -> FeatureMap:
        key = (frame.name, frame.stamp_ns)
        if key in self._cache:
            return self._cache[key][0]
        fmap = self.features.extract(frame.need("rgb"))
        self._cache[key] = (fmap, None)
        while len(self._cache) > 2:
            self._cache.popitem(last=False)
        return fmap

    def segmentation(self, frame: Frame) -> np.ndarray:
        """The frame's labels: its ``segmentation`` layer, else the segmenter on its depth."""
        if frame.segmentation is not None:
            return frame.segmentation
        key = (frame.name, frame.stamp_ns)
        cached = self._cache.get(key)
        if cached is not None and cached[1] is not None:
            return cached[1]
        if frame.depth_mm is None:
            msg = f"Frame {frame.name}: no segmentation layer and no depth to segment"
            raise EvaluationError(msg)
        mask = self._segment(frame)
        if cached is not None:
            self._cache[key] = (cached[0], mask)
        return mask

    def _segment(self, frame: Frame) -> np.ndarray:
        if self.segmenter is not None:
            return np.asarray(self.segmenter(frame.need("depth_mm")))
        from rliac_data.segmentation import SegmentationParams, SequenceSegmenter

        h, w = frame.need("depth_mm").shape
        seg = self._default_segmenter
        if seg is None or seg.camera.size != (w, h):
            camera = self.camera if self.camera is not None else Camera.kinect(w, h)
            if camera.size != (w, h):
                camera = camera.scaled(w, h)
            seg = SequenceSegmenter(camera, SegmentationParams.profile(self.profile))
            self._default_segmenter = seg
        return np.asarray(seg(frame).mask)

    def samples(self, fmap: FeatureMap, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Labelled samples of one frame: (n x C features, n labels in {0, 1}).

        ``labels`` (HxW segmentation) is resized to the map by nearest
        neighbour; only salient / not salient cells are kept.
        """
        hc, wc = fmap.shape
        small = cv2.resize(labels.astype(np.uint8), (wc, hc), interpolation=cv2.INTER_NEAREST)
        if self.sampling == "grid":
            keep = reference_grid((hc, wc)) & ((small == SALIENT) | (small == NOT_SALIENT))
        else:
            keep = (small == SALIENT) | (small == NOT_SALIENT)
        X = fmap.values[keep]
        y = (small[keep] == SALIENT).astype(np.uint8)
        return X, y

    # -- the loop the simulator drives -------------------------------------

    def observe(self, frame: Frame, labels: np.ndarray | None = None) -> int:
        """Compute the frame's features and labels and queue its samples for :meth:`update`.

        Args:
            frame: the frame (rgb; depth_mm or segmentation when ``labels`` is None).
            labels: HxW segmentation to learn from instead of the frame's.

        Returns:
            Number of labelled cells found (before the per-frame sampling).
        """
        fmap = self._features(frame)
        mask = self.segmentation(frame) if labels is None else labels
        if mask.shape != (frame.height, frame.width):
            msg = f"Frame {frame.name}: labels of {mask.shape}, expected {(frame.height, frame.width)}"
            raise EvaluationError(msg)
        X, y = self.samples(fmap, mask)
        self._pending.append((X, y))
        self.n_observed_ += 1
        return int(y.size)

    def update(self) -> IncrementalSaliencyLearner:
        """Add the queued frames' samples to the forest and retrain it once."""
        if not self._pending:
            return self
        for X, y in self._pending:
            self.forest.add_samples(X, y)
        self._pending.clear()
        self.forest.retrain()
        return self

    @property
    def is_fitted(self) -> bool:
        """Whether the forest has at least one tree."""
        return bool(self.forest.fitted_trees_)

    def predict_lowres(self, frame: Frame) -> FeatureMap:
        """The salient probability of every feature cell (H' x W' x 1) with its stride."""
        fmap = self._features(frame)
        hc, wc = fmap.shape
        if not self.is_fitted:
            return FeatureMap(np.zeros((hc, wc, 1), np.float32), fmap.stride)
        proba = self.forest.predict_proba(fmap.values.reshape(hc * wc, -1))[:, 1]
        return FeatureMap(proba.reshape(hc, wc, 1).astype(np.float32), fmap.stride)

    def predict(self, frame: Frame) -> np.ndarray:
        """Saliency of the frame from its RGB image: HxW float32 in [0, 1].

        A learner that has not been updated yet predicts 0 everywhere.
        """
        fmap = self._features(frame)
        labels = self.superpixels.segment(frame.need("rgb"))
        if not self.is_fitted:
            return np.zeros(labels.shape, dtype=np.float32)
        if self.superpixels.rule == "centroid":
            # only the cells nearest to the centroids are needed
            cells = centroid_cells(labels, fmap.stride, fmap.shape)
            X = fmap.values[cells[:, 0], cells[:, 1]]
            values = self.forest.predict_proba(X)[:, 1].astype(np.float32)
        else:
            low = self.predict_lowres(frame).values[:, :, 0]
            values = superpixel_values(low, labels, fmap.stride, "mean")
        return values[labels]

    def error(self, frame: Frame, labels: np.ndarray | None = None) -> float:
        """``1 - F1(O, E)`` of the prediction against the frame's segmentation (or ``labels``).

        O are the pixels the segmentation labels salient (255) or not salient
        (0), other labels are ignored; E is the prediction at those pixels,
        binarised at 0.5 (PAPER.md section 7).
        """
        mask = self.segmentation(frame) if labels is None else labels
        saliency = self.predict(frame)
        if saliency.shape != mask.shape:
            msg = f"{frame.name}: expected labels of {saliency.shape}, but got {mask.shape}"
            raise EvaluationError(msg)
        observed = (mask == SALIENT) | (mask == NOT_SALIENT)
        return f1_error(mask[observed] == SALIENT, saliency[observed] >= 0.5)

    # -- persistence --------------------------------------------------------

    def save(self, path: str | Path) -> Path:
        """Write the model (configuration, forest, dataset) to an ``.npz`` file."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        forest_meta, arrays = self.forest.get_state()
        meta = {
            "format": MODEL_FORMAT,
            "version": MODEL_VERSION,
            "rliac_version": __version__,
            "features": {"name": self.features.name, "params": self.features.get_params()},
            "forest": {"params": self.forest.get_params(), "state": forest_meta},
            "superpixels": self.superpixels.get_params(),
            "learner": {
                "seed": self.seed,
                "profile": self.profile,
                "sampling": self.sampling,
                "n_observed": self.n_observed_,
            },
        }
        payload: dict[str, Any] = {"meta": np.array(json.dumps(meta)), **arrays}
        with atomic_path(path, suffix=".npz") as tmp:
            np.savez(tmp, **payload)
        return path

    @classmethod
    def load(
        cls,
        path: str | Path,
        *,
        segmenter: Segment | None = None,
        feature_overrides: dict[str, Any] | None = None,
    ) -> IncrementalSaliencyLearner:
        """Read a model written by :meth:`save`.

        Args:
            path: the ``.npz`` model file.
            segmenter: as in the constructor (not saved).
            feature_overrides: extractor parameters to replace (e.g. ``weights``
                when the weights file moved).

        Raises:
            ModelFileError: not an ISL model, or written in another format version.
        """
        path = Path(path)
        if not path.is_file():
            msg = f"Model file {path} does not exist"
            raise ModelFileError(msg)
        try:
            with np.load(path, allow_pickle=False) as data:
                meta = json.loads(str(data["meta"]))
                arrays = {k: data[k] for k in data.files if k != "meta"}
        except (OSError, ValueError, KeyError) as err:
            msg = f"{path} is not an ISL model file (.npz with a 'meta' record): {err}"
            raise ModelFileError(msg) from err
        if meta.get("format") != MODEL_FORMAT:
            msg = f"{path} is not an ISL model (format {meta.get('format')!r})"
            raise ModelFileError(msg)
        if meta.get("version") != MODEL_VERSION:
            msg = (
                f"{path} is an ISL model of format version {meta.get('version')} "
                f"(written by rliac {meta.get('rliac_version')}), but this rliac "
                f"({__version__}) reads version {MODEL_VERSION}; retrain it"
            )
            raise ModelFileError(msg)
        fparams = dict(meta["features"]["params"]) | dict(feature_overrides or {})
        if "mean_bgr" in fparams and isinstance(fparams["mean_bgr"], list):
            fparams["mean_bgr"] = tuple(fparams["mean_bgr"])
        features = get_features(meta["features"]["name"], **fparams)
        forest = OnlineForest(**meta["forest"]["params"]).set_state(meta["forest"]["state"], arrays)
        lm = meta["learner"]
        learner = cls(
            features,
            forest,
            Superpixels(**meta["superpixels"]),
            seed=lm["seed"],
            segmenter=segmenter,
            profile=lm["profile"],
            sampling=lm["sampling"],
        )
        learner.n_observed_ = int(lm["n_observed"])
        return learner


__all__ = [
    "MODEL_FORMAT",
    "MODEL_VERSION",
    "REFERENCE_GRID",
    "IncrementalSaliencyLearner",
    "ModelFileError",
    "reference_grid",
]
