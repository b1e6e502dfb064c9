"""The generator's exact truth reaches a converted recording through the annotation door."""

from __future__ import annotations

import warnings
from functools import cache
from pathlib import Path

import pytest
from conftest import CachedBuilding

from rliac_data.annotations.commit import commit
from rliac_data.annotations.file import AnnotationFile
from rliac_data.annotations.truth import sidecar_path
from rliac_data.converters import write_native
from rliac_data.converters.run import run_conversion
from rliac_data.errors import RliacWarning
from rliac_data.frame import Box
from rliac_data.manifest import array_digest, read_manifest
from rliac_data.mcap.reader import open_dataset
from rliac_data.synth import generate


@cache
def office() -> CachedBuilding:
    return CachedBuilding(generate("office", frames=20, seed=2, size=(160, 120)))


@pytest.mark.parametrize("fmt", ["ensta-rosbag", "washington-v1"])
def test_native_output_has_its_truth_beside_and_commit_restores_it(
    fmt: str, tmp_path: Path
) -> None:
    out = write_native(fmt, office(), tmp_path / "native")
    ann_path = sidecar_path(out.path)
    ann = AnnotationFile.load(ann_path)
    assert ann.counts()["done"] == office().frame_count
    assert set(ann.eval_split) == set(out.eval_split) and ann.eval_split
    assert all(h.who == "generator" for f in ann.frames.values() for h in f.history)
    converted = tmp_path / "converted.mcap"
    run_conversion(out.path, converted)
    with open_dataset(converted) as alone:  # the converter read nothing of the sidecar
        assert alone.eval_split == () and all(f.gt_saliency is None for f in alone)
        # a robot bag holds no truth; Washington v1 holds its boxes (the .mat files)
        assert alone.info.ground_truth == ("dataset" if fmt == "washington-v1" else "")
    commit(ann_path, converted, tmp_path / "gt.mcap")
    manifest = read_manifest(out.path)
    truth = {f["name"]: f for f in manifest["frames"]}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RliacWarning)  # the layer's boxes replace the .mat's
        ds = open_dataset([converted, tmp_path / "gt.mcap"])
    with ds:
        assert ds.info.ground_truth == "layer"
        assert set(ds.eval_split) == set(out.eval_split)
        for frame in ds:
            entry = truth[frame.name]
            assert array_digest(frame.gt_saliency) == entry["gt_sha256"]
            assert frame.gt_boxes == tuple(Box.from_json(b) for b in entry["boxes"])
            assert frame.area == entry["area"]
