"""Learn ISL online over a dataset's training frames and write the eval frames' maps.

The library side of ``rliac-eval isl``: the training frames (every frame not
in the eval split) are observed one by one, in recorded or shuffled order,
with one learner update per frame (as in the paper); the maps of the eval
frames are written as ``<out>/<frame name>.png`` (uint8), and after
``checkpoints`` training frames as ``<out>/checkpoint_<n>/<frame name>.png``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_data.files import write_png
from rliac_data.progress import progress
from rliac_data.schema import SEG_MASK
from rliac_data.segmentation.dataset import choose_profile
from rliac_eval.isl.features import get_features
from rliac_eval.isl.forest import OnlineForest
from rliac_eval.isl.learner import IncrementalSaliencyLearner

TRAIN_FIELDS = ("rgb", "depth_mm", "pose_map_camera", "segmentation")


@dataclass(frozen=True)
class IslRun:
    """What :func:`learn_and_export` did.

    Attributes:
        n_train: training frames learnt from.
        n_eval: eval frames whose maps were written.
        checkpoints: training-frame counts at which maps were also written.
        model: path of the saved model, or None.
        mean_error: mean ``1 - F1`` of the eval frames against their segmentation
            (None when no eval frame has one).
        profile: segmentation profile of the frames segmented on the fly.
    """

    n_train: int
    n_eval: int
    checkpoints: tuple[int, ...]
    model: Path | None
    mean_error: float | None
    profile: str = ""


def training_order(
    names: Sequence[str], eval_split: Sequence[str], order: str, seed: int | None
) -> list[str]:
    """Training frame names (eval split excluded), recorded or shuffled with ``seed``."""
    held_out = set(eval_split)
    train = [n for n in names if n not in held_out]
    if order == "shuffled":
        rng = np.random.default_rng(seed)
        train = [train[i] for i in rng.permutation(len(train))]
    elif order != "recorded":
        msg = f"Expected order 'recorded' or 'shuffled', but got {order!r}"
        raise EvaluationError(msg)
    return train


def check_weights(features: str, weights: str | None) -> None:
    """The one rule of the commands: ``cnn`` features need a weights file, others take none.

    Raises:
        EvaluationError: ``cnn`` without ``weights``, or ``weights`` with other features.
    """
    if features == "cnn" and weights is None:
        msg = (
            "--features cnn needs --weights PATH (a local GoogLeNet-CAM state_dict; "
            "weights are never downloaded, and random ones give meaningless features)"
        )
        raise EvaluationError(msg)
    if features != "cnn" and weights is not None:
        msg = f"--weights applies to cnn features, not {features!r}"
        raise EvaluationError(msg)


def build_learner(
    features: str = "make3d",
    *,
    weights: str | None = None,
    variant: str = "paper",
    seed: int | None = 0,
    profile: str = "floor",
    camera: Any = None,
) -> IncrementalSaliencyLearner:
    """A new learner with the named features and forest variant."""
    check_weights(features, weights)
    params: dict[str, Any] = {} if weights is None else {"weights": weights}
    extractor = get_features(features, **params)
    forest = OnlineForest(variant=variant, random_state=seed)  # type: ignore[arg-type]
    return IncrementalSaliencyLearner(extractor, forest, seed=seed, profile=profile, camera=camera)


def write_maps(
    learner: IncrementalSaliencyLearner,
    dataset: Any,
    names: Sequence[str],
    out_dir: Path,
    *,
    quiet: bool = True,
    desc: str = "maps",
) -> float | None:
    """Predict ``names`` of ``dataset`` and write them as PNGs; returns their mean error."""

    from rliac_eval.maps import map_path, to_png_array

    errors = []
    for name in progress(names, total=len(names), desc=desc, quiet=quiet):
        frame = dataset.read(name, ("rgb", "segmentation"))
        smap = learner.predict(frame)
        if frame.segmentation is not None and frame.segmentation.size:
            errors.append(learner.error(frame))
        write_png(map_path(out_dir, name), to_png_array(smap, 8))
    return float(np.mean(errors)) if errors else None


def learn_and_export(
    dataset_paths: Sequence[str | os.PathLike[str]],
    out_dir: str | os.PathLike[str],
    *,
    features: str = "make3d",
    weights: str | None = None,
    variant: str = "paper",
    order: str = "recorded",
    seed: int | None = 0,
    checkpoints: Sequence[int] = (),
    save: str | os.PathLike[str] | None = None,
    model: str | os.PathLike[str] | None = None,
    train: bool | None = None,
    profile: str | None = None,
    quiet: bool = True,
) -> IslRun:
    """Learn online over the training frames, then write the eval frames' maps.

    Args:
        dataset_paths: the dataset file(s) (base and layer files, e.g. a
            precomputed segmentation layer).
        out_dir: folder of the maps (created).
        features, weights, variant, seed: of a new learner.
        profile: segmentation profile of frames without a segmentation layer;
            None takes the dataset's hint, else floor (the rule of
            ``rliac-data segment``: :func:`rliac_data.segmentation.dataset.choose_profile`).
        order: "recorded" or "shuffled" training order.
        checkpoints: training-frame counts after which the eval maps are also
            written to ``checkpoint_<n>/``.
        save: where to save the model after training.
        model: a saved model to start from instead of a new learner.
        train: learn over the training frames; default True without ``model``,
            False with it.
        quiet: no progress bars.
    """
    from rliac_data.mcap.reader import open_dataset

    out = Path(out_dir)
    do_train = (model is None) if train is None else train
    with open_dataset([str(p) for p in dataset_paths]) as ds:
        ds.need_metric_depth(
            "ISL's on-the-fly segmentation", unless_topic=SEG_MASK.name, error=EvaluationError
        )
        eval_names = [n for n in ds.names if n in set(ds.eval_split)]
        if not eval_names:
            msg = f"{dataset_paths[0]}: the dataset has no eval split to write maps for"
            raise EvaluationError(msg)
        chosen = choose_profile(profile, ds.info.segmentation_profile)
        if model is not None:
            learner = IncrementalSaliencyLearner.load(Path(model))
            learner.camera = ds.camera
            learner.profile = chosen
        else:
            learner = build_learner(
                features, weights=weights, variant=variant, seed=seed, profile=chosen,
                camera=ds.camera,
            )  # fmt: skip
        train_names = training_order(ds.names, ds.eval_split, order, seed) if do_train else []
        wanted = sorted({int(c) for c in checkpoints if 0 < int(c) <= len(train_names)})
        if order == "recorded":
            frames = ds.iter_frames(TRAIN_FIELDS, names=train_names)
        else:
            frames = (ds.read(n, TRAIN_FIELDS) for n in train_names)
        done: list[int] = []
        for i, frame in enumerate(
            progress(frames, total=len(train_names), desc="isl", quiet=quiet), start=1
        ):
            learner.observe(frame)
            learner.update()
            if wanted and i == wanted[0]:
                write_maps(learner, ds, eval_names, out / f"checkpoint_{i}", quiet=True)
                done.append(wanted.pop(0))
        mean_error = write_maps(learner, ds, eval_names, out, quiet=quiet, desc="eval maps")
        saved = learner.save(Path(save)) if save is not None else None
    return IslRun(len(train_names), len(eval_names), tuple(done), saved, mean_error, chosen)


__all__ = [
    "TRAIN_FIELDS",
    "IslRun",
    "build_learner",
    "check_weights",
    "learn_and_export",
    "training_order",
    "write_maps",
]
