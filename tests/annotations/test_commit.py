"""An annotation file committed as a ground-truth layer, read beside its dataset."""

from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import make_frames

from rliac_data import Camera, DatasetWriter, open_dataset
from rliac_data.annotations.commit import commit
from rliac_data.annotations.file import AnnotationFile, DatasetRef, FrameAnnotation
from rliac_data.cli import main
from rliac_data.errors import DatasetError, RliacWarning
from rliac_data.frame import Box
from rliac_data.verify import verify


def _bare(path: Path, n: int = 5, *, seed: int = 0) -> Path:
    """A recording that came alone: frames, no ground truth, no areas, no eval split."""
    camera = Camera.kinect(64, 48)
    with DatasetWriter(path, dataset_name="small", camera=camera, force=True) as w:
        for f in make_frames(n, seed=seed):
            w.write_frame(replace(f, gt_saliency=None, gt_boxes=None, area=None))
    return path


def _annotations(names: list[str], *, status: str = "done") -> AnnotationFile:
    ann = AnnotationFile(DatasetRef("small", 64, 48), eval_split=tuple(names[:2]))
    for i, name in enumerate(names):
        mask = np.zeros((48, 64), np.uint8)
        mask[5 + i : 20 + i, 10:30] = 255
        mask[0, :] = 128
        boxes = [Box(10, 5 + i, 30, 20 + i, "box")] if i else []
        ann.put(
            FrameAnnotation(name).with_mask(
                mask, status=status, who="ana", boxes=boxes, area="lab" if i % 2 else "hall"
            )
        )
    return ann


def test_commit_gives_masks_boxes_areas_and_split(tmp_path: Path) -> None:
    base = _bare(tmp_path / "rec.mcap")
    names = ["seq/seq_1", "seq/seq_2", "seq/seq_4"]
    ann = _annotations(names)
    ann.put(FrameAnnotation("seq/seq_3"))  # still todo: not committed
    ann.save(tmp_path / "ANN.json")
    summary = commit(tmp_path / "ANN.json", base, tmp_path / "gt.mcap")
    assert (summary.frames, summary.with_boxes, summary.eval_split) == (3, 3, 2)
    assert summary.skipped["todo"] == 1
    # a layer has no images of its own: verify knows it from the metadata, which comes last
    report = verify(tmp_path / "gt.mcap")
    assert report.ok and report.frames == 3, report.problems
    with open_dataset(base) as alone:
        assert alone.info.ground_truth == "" and alone[1].gt_saliency is None
    with open_dataset([base, tmp_path / "gt.mcap"]) as ds:
        assert ds.info.ground_truth == "layer" and ds.info.ground_truth_hash
        assert ds.eval_split == ("seq/seq_1", "seq/seq_2")
        assert set(ds.info.areas) == {"lab", "hall"}
        for frame in ds:
            if frame.name in names:
                expected = ann[frame.name]
                assert np.array_equal(frame.gt_saliency, expected.mask())
                assert frame.gt_boxes == expected.boxes and frame.area == expected.area
            else:
                assert frame.gt_saliency is None and frame.gt_boxes is None
        assert ds["seq/seq_1"].gt_boxes == ()  # annotated, no object


def test_layer_truth_over_base_truth_is_said_once(tmp_path: Path, write_dataset) -> None:
    base = write_dataset(5)  # has ground truth and an eval split of its own
    commit(_annotations(["seq/seq_0", "seq/seq_1"]), base, tmp_path / "gt.mcap")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = open_dataset([base, tmp_path / "gt.mcap"])
    ours = [w for w in caught if issubclass(w.category, RliacWarning)]
    assert len([w for w in ours if "replaces the ground truth" in str(w.message)]) == 1
    assert any("replaces that of the dataset" in str(w.message) for w in ours)
    assert ds.eval_split == ("seq/seq_0", "seq/seq_1")
    ds.close()


def test_another_dataset_or_version_is_refused(tmp_path: Path) -> None:
    base = _bare(tmp_path / "rec.mcap")
    with pytest.raises(DatasetError, match="first: other/other_0"):
        commit(_annotations(["seq/seq_1", "other/other_0"]), base, tmp_path / "gt.mcap")
    wrong_size = AnnotationFile(DatasetRef("small", 32, 24))
    with pytest.raises(DatasetError, match=r"32x24 images, but .* has 64x48"):
        commit(wrong_size, base, tmp_path / "gt.mcap")
    bound = _annotations(["seq/seq_1"])
    bound.dataset = replace(bound.dataset, content_hash="0" * 64)
    with pytest.raises(DatasetError, match="another version"):
        commit(bound, base, tmp_path / "gt.mcap")
    with pytest.raises(DatasetError, match="no frame is ready"):
        commit(_annotations(["seq/seq_1"], status="bootstrapped"), base, tmp_path / "gt.mcap")
    assert not (tmp_path / "gt.mcap").exists()


def test_a_layer_of_another_dataset_version_is_refused(tmp_path: Path) -> None:
    base = _bare(tmp_path / "rec.mcap")
    commit(_annotations(["seq/seq_1"]), base, tmp_path / "gt.mcap")
    _bare(tmp_path / "rec.mcap", seed=1)  # a new version under the same name
    with pytest.raises(DatasetError, match="another version of the dataset"):
        open_dataset([tmp_path / "rec.mcap", tmp_path / "gt.mcap"])


def test_cli_commit_prints_one_line_and_errors_cleanly(tmp_path: Path) -> None:
    base = _bare(tmp_path / "rec.mcap")
    _annotations(["seq/seq_1", "seq/seq_2"]).save(tmp_path / "ANN.json")
    runner = CliRunner()
    args = ["annotations", "commit", str(tmp_path / "ANN.json"), "--dataset", str(base)]
    ok = runner.invoke(main, [*args, "-o", str(tmp_path / "gt.mcap")])
    assert ok.exit_code == 0, ok.output
    assert "2 frames of ground truth" in ok.output
    again = runner.invoke(main, [*args, "-o", str(tmp_path / "gt.mcap")])
    assert again.exit_code == 1 and again.output.startswith("error:") and "--force" in again.output
