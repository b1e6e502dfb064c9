"""Per-frame labelled pixels at feature resolution, computed once per environment.

The semi-simulated loop revisits the same frames thousands of times, so the
features and labels of every frame are computed once and cached (``.npz``
under the output folder), then shared by every run and strategy:

- training frames: labels from the depth segmentation (255 salient -> 1,
  0 not salient -> 0, 75 / 125 -> unused), the learning signal;
- evaluation frames: labels from the ground truth (255 -> 1, 0 -> 0, 128
  ignored), for the overall error; or, for a recording without ground truth
  (``reference="segmentation"``), from their segmentation as above.

At most ``max_pixels`` labelled pixels per frame are kept (a fixed random
subset, in random order so that every prefix is a random subset too),
stored as ``features`` FxKxD float32 and ``labels`` FxK int8 with -1
padding. The cells of the reference code's fixed 20x20 sampling grid
(:func:`rliac_eval.isl.learner.reference_grid`) are kept too
(``grid_features`` FxGxD, ``grid_labels`` FxG, -1 where unlabelled), the
samples the reference variant learns from.
"""

from __future__ import annotations

import hashlib
import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from rliac_data.errors import EvaluationError, RliacWarning
from rliac_data.files import atomic_path
from rliac_data.frame import Frame
from rliac_data.schema import GT_NOT_SALIENT, GT_SALIENT, NOT_SALIENT, SALIENT
from rliac_eval.isl.learner import reference_grid

#: Computes an hxwxD feature map (float) from one frame.
FeatureFn = Callable[[Frame], np.ndarray]
#: Computes an HxW segmentation mask (0/75/125/255) of one frame.
SegmentFn = Callable[[Frame], np.ndarray]


@dataclass(frozen=True, eq=False)
class PixelCache:
    """Labelled pixel samples of every frame of an environment.

    Attributes:
        frame_names: frame of each row, in environment order.
        features: FxKxD float32 feature vectors.
        labels: FxK int8, 1 salient, 0 not salient, -1 none (padding).
        feature_name: name of the feature extractor (provenance).
        grid_features: FxGxD features of the reference sampling grid's cells, or None.
        grid_labels: FxG int8 labels of those cells (-1 unlabelled), or None.
        warnings: the :class:`~rliac_data.errors.RliacWarning` messages raised
            while the cache was computed (e.g. CNN features without weights),
            kept so that every report built on the cache repeats them.
        key: what the cache was computed from (a :func:`cache_key`; "" when
            unknown), recorded by every run that uses it.
    """

    frame_names: tuple[str, ...]
    features: np.ndarray
    labels: np.ndarray
    feature_name: str = ""
    grid_features: np.ndarray | None = None
    grid_labels: np.ndarray | None = None
    warnings: tuple[str, ...] = ()
    key: str = ""

    def __post_init__(self) -> None:
        f, k = self.labels.shape
        if self.features.shape[:2] != (f, k) or len(self.frame_names) != f:
            msg = (
                f"Expected features of shape ({f}, {k}, D) for {len(self.frame_names)} frames, "
                f"but got {self.features.shape}"
            )
            raise EvaluationError(msg)
        if (self.grid_features is None) != (self.grid_labels is None) or (
            self.grid_labels is not None
            and self.grid_features is not None
            and self.grid_features.shape[:2] != self.grid_labels.shape
        ):
            msg = "Expected grid features and labels of matching shapes, or neither"
            raise EvaluationError(msg)

    def samples(self, frame: int) -> tuple[np.ndarray, np.ndarray]:
        """(X, y) of one frame: NxD features and N booleans (salient)."""
        keep = self.labels[frame] >= 0
        return self.features[frame][keep], self.labels[frame][keep] == 1

    def grid_samples(self, frame: int) -> tuple[np.ndarray, np.ndarray]:
        """(X, y) of the labelled cells of one frame's reference sampling grid.

        Raises:
            EvaluationError: the cache holds no grid samples.
        """
        if self.grid_features is None or self.grid_labels is None:
            msg = "This pixel cache holds no reference grid samples; rebuild it"
            raise EvaluationError(msg)
        keep = self.grid_labels[frame] >= 0
        return self.grid_features[frame][keep], self.grid_labels[frame][keep] == 1

    def save(self, path: Path) -> None:
        """Write to ``path`` (.npz), atomically."""
        arrays: dict[str, Any] = {
            "frame_names": np.array(self.frame_names, dtype=object),
            "features": self.features,
            "labels": self.labels,
            "feature_name": np.array(self.feature_name),
            "warnings": np.array(self.warnings, dtype=object),
            "key": np.array(self.key),
        }
        if self.grid_features is not None and self.grid_labels is not None:
            arrays.update(grid_features=self.grid_features, grid_labels=self.grid_labels)
        with atomic_path(path, suffix=".npz") as tmp:
            np.savez(tmp, **arrays)

    @classmethod
    def load(cls, path: Path) -> PixelCache:
        """Read a cache written by :meth:`save`."""
        try:
            with np.load(Path(path), allow_pickle=True) as data:
                has_grid = "grid_features" in data.files
                return cls(
                    frame_names=tuple(str(n) for n in data["frame_names"]),
                    features=data["features"],
                    labels=data["labels"],
                    feature_name=str(data["feature_name"]),
                    grid_features=data["grid_features"] if has_grid else None,
                    grid_labels=data["grid_labels"] if has_grid else None,
                    warnings=tuple(str(w) for w in data["warnings"])
                    if "warnings" in data.files
                    else (),
                    key=str(data["key"]) if "key" in data.files else "",
                )
        except (OSError, KeyError, ValueError) as err:
            msg = f"{path}: not a pixel cache ({err})"
            raise EvaluationError(msg) from err


def _labels_of(mask: np.ndarray, positive: int, negative: int, size: tuple[int, int]) -> np.ndarray:
    """hxw int8 labels (1 / 0 / -1) of a full-resolution mask resized (nearest) to ``size``."""
    small = cv2.resize(mask, size, interpolation=cv2.INTER_NEAREST)
    out = np.full(small.shape, -1, dtype=np.int8)
    out[small == positive] = 1
    out[small == negative] = 0
    return out


def frame_pixels(
    features: np.ndarray, labels: np.ndarray, max_pixels: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Up to ``max_pixels`` labelled pixels of one frame: (KxD features, K labels), padded."""
    _h, _w, d = features.shape
    flat_labels = labels.reshape(-1)
    keep = np.flatnonzero(flat_labels >= 0)
    # Random order, so that any prefix of the kept pixels is a random subset too.
    keep = rng.permutation(keep)[:max_pixels]
    x = np.zeros((max_pixels, d), dtype=np.float32)
    y = np.full(max_pixels, -1, dtype=np.int8)
    x[: keep.size] = features.reshape(-1, d)[keep]
    y[: keep.size] = flat_labels[keep]
    return x, y


def build_pixel_cache(
    frames: Iterable[Frame] | Callable[[], Iterable[Frame]],
    eval_names: Sequence[str],
    *,
    feature_fn: FeatureFn,
    segment_fn: SegmentFn | None = None,
    feature_name: str = "",
    max_pixels: int = 1000,
    seed: int = 0,
    reference: str = "ground-truth",
    on_frame: Callable[[int], None] | None = None,
) -> PixelCache:
    """Compute the cache of every frame.

    Args:
        frames: the frames in environment order (or a callable giving them).
        eval_names: held-out frames, labelled from their ``reference``.
        feature_fn: hxwxD feature map of a frame.
        segment_fn: segmentation of a frame lacking ``frame.segmentation``.
        feature_name: provenance name of the features.
        max_pixels: labelled pixels kept per frame.
        seed: seed of the pixel subsets.
        reference: ``ground-truth`` (held-out frames need ``gt_saliency``) or
            ``segmentation`` (they are labelled as the training frames).
        on_frame: called with each frame index (progress).
    """
    if reference not in ("ground-truth", "segmentation"):
        msg = f"Expected reference 'ground-truth' or 'segmentation', but got {reference!r}"
        raise EvaluationError(msg)
    rng = np.random.default_rng(seed)
    held = set(eval_names)
    names: list[str] = []
    xs: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    gxs: list[np.ndarray] = []
    gys: list[np.ndarray] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for i, frame in enumerate(frames() if callable(frames) else frames):
            feats = np.asarray(feature_fn(frame), dtype=np.float32)
            if feats.ndim != 3:
                msg = f"frame {frame.name}: expected an hxwxD feature map, but got {feats.shape}"
                raise EvaluationError(msg)
            size = (feats.shape[1], feats.shape[0])
            if frame.name in held and reference == "ground-truth":
                if frame.gt_saliency is None:
                    msg = f"frame {frame.name}: an evaluation frame needs ground-truth saliency"
                    raise EvaluationError(msg)
                labels = _labels_of(frame.gt_saliency, GT_SALIENT, GT_NOT_SALIENT, size)
            else:
                seg = frame.segmentation
                if seg is None or seg.size == 0:
                    if segment_fn is None:
                        msg = f"frame {frame.name}: no segmentation and no segmenter given"
                        raise EvaluationError(msg)
                    seg = segment_fn(frame)
                labels = _labels_of(seg, SALIENT, NOT_SALIENT, size)
            x, y = frame_pixels(feats, labels, max_pixels, rng)
            grid = reference_grid(labels.shape)
            names.append(frame.name)
            xs.append(x)
            ys.append(y)
            gxs.append(feats[grid])
            gys.append(labels[grid])
            if on_frame is not None:
                on_frame(i)
    if not names:
        msg = "Expected at least one frame to build the pixel cache"
        raise EvaluationError(msg)
    noted: dict[str, None] = {}
    for w in caught:  # shown as they would have been, and the library's own ones kept
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        if issubclass(w.category, RliacWarning):
            noted.setdefault(str(w.message), None)
    if len({g.shape[0] for g in gys}) != 1:
        msg = "Expected every frame's feature map to have one size, but they differ"
        raise EvaluationError(msg)
    return PixelCache(
        tuple(names),
        np.stack(xs),
        np.stack(ys),
        feature_name,
        grid_features=np.stack(gxs),
        grid_labels=np.stack(gys),
        warnings=tuple(noted),
    )


def cache_key(*parts: str) -> str:
    """Short stable key of the inputs of a cache (for its file name)."""
    return hashlib.sha256("\x00".join(parts).encode()).hexdigest()[:16]


__all__ = ["FeatureFn", "PixelCache", "SegmentFn", "build_pixel_cache", "cache_key", "frame_pixels"]
