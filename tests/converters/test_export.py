"""``rliac-data export``: PNG frames for external methods and the reference folder layout."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

import rliac_data.converters.png.write as png_writer
from rliac_data.cli import main
from rliac_data.converters import export
from rliac_data.converters.png.write import safe_relative
from rliac_data.converters.rliac_folder.files import read_frames_file
from rliac_data.converters.rliac_folder.write import segmentation_from_gt
from rliac_data.errors import DatasetError
from rliac_data.mcap.reader import open_dataset
from rliac_data.regions import read_input_region_map, read_region_map


def test_png_export_makes_subfolders_and_is_lossless(
    write_dataset: Callable[..., Path], tmp_path: Path
) -> None:
    src = write_dataset(4)
    summary = export(src, tmp_path / "frames", format="png", quiet=True)
    assert summary.frames == 4
    with open_dataset(src) as ds:
        for frame in ds:
            path = tmp_path / "frames" / f"{frame.name}.png"  # seq/seq_0.png
            assert path.parent.name == "seq"
            np.testing.assert_array_equal(cv2.imread(str(path))[:, :, ::-1], frame.rgb)
    assert sorted(p.name for p in (tmp_path / "frames").iterdir()) == ["seq"]


def test_rliac_folder_export_writes_the_reference_layout(
    write_dataset: Callable[..., Path], tmp_path: Path
) -> None:
    src = write_dataset(3)
    out = tmp_path / "ref"
    summary = export(src, out, format="rliac-folder", quiet=True)
    assert (summary.frames, summary.segmentation_masks, summary.regions) == (3, 3, 1)
    with open_dataset(src) as ds:
        for k, frame in enumerate(ds):
            stem = out / "image_data" / f"img{k:03d}"
            depth = cv2.imread(f"{stem}_depth.png", cv2.IMREAD_UNCHANGED)
            seg = cv2.imread(f"{stem}_GT.png", cv2.IMREAD_UNCHANGED)
            np.testing.assert_array_equal(depth, frame.depth_mm)
            np.testing.assert_array_equal(seg, segmentation_from_gt(frame.gt_saliency))
        split = ds.eval_split
    assert read_input_region_map(out / "input_region_map.dat") == {
        f"image_data/img{k:03d}.png": 0 for k in range(3)
    }
    nodes = read_region_map(out / "region_map.dat")
    assert list(nodes) == [0] and nodes[0].neighbour("left") is None
    lines = read_frames_file(out / "rliac_frames.txt")
    assert [line.name for line in lines.values()] == ["seq/seq_0", "seq/seq_1", "seq/seq_2"]
    assert [line.name for line in lines.values() if line.eval] == list(split)


def test_segmentation_from_gt_by_hand() -> None:
    gt = np.array([[0, 128, 255, 3]], dtype=np.uint8)
    np.testing.assert_array_equal(segmentation_from_gt(gt), [[0, 125, 255, 0]])


def test_existing_output_needs_force_and_a_crash_leaves_it_alone(
    write_dataset: Callable[..., Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    src = write_dataset(3)
    out = tmp_path / "frames"
    out.mkdir()
    (out / "keep.txt").write_text("old")
    with pytest.raises(DatasetError, match="not empty"):
        export(src, out, quiet=True)
    calls = {"n": 0}
    real = png_writer.write_png

    def failing(path: Path, image: np.ndarray) -> None:
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        real(path, image)

    monkeypatch.setattr(png_writer, "write_png", failing)
    with pytest.raises(KeyboardInterrupt):
        export(src, out, force=True, quiet=True)
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames", "small.mcap"]
    monkeypatch.setattr(png_writer, "write_png", real)
    export(src, out, force=True, quiet=True)
    assert not (out / "keep.txt").exists() and (out / "seq" / "seq_2.png").is_file()


def test_frame_names_cannot_leave_the_folder() -> None:
    assert safe_relative("a/b_1") == "a/b_1"
    for bad in ("../x", "/abs", "a//b", "a/./b", ""):
        with pytest.raises(DatasetError, match="cannot be used as a path"):
            safe_relative(bad)


def test_cli_export(write_dataset: Callable[..., Path], tmp_path: Path) -> None:
    src = write_dataset(2)
    runner = CliRunner()
    result = runner.invoke(main, ["export", str(src), str(tmp_path / "f"), "-q"])
    assert result.exit_code == 0, result.output
    assert "wrote 2 frames" in result.output
    result = runner.invoke(main, ["export", str(src), str(tmp_path / "f")])
    assert result.exit_code == 1
    assert result.output.startswith("error: ") and "not empty" in result.output
    result = runner.invoke(
        main, ["export", str(src), str(tmp_path / "r"), "--format", "rliac-folder", "-q"]
    )
    assert result.exit_code == 0 and "2 _GT masks, 1 regions" in result.output
    assert "Example" in runner.invoke(main, ["export", "--help"]).output


def test_rliac_folder_export_takes_segmentation_from_a_layer(
    write_dataset: Callable[..., Path], tmp_path: Path
) -> None:
    from rliac_data.mcap.writer import DatasetWriter

    src = write_dataset(3)
    layer = tmp_path / "seg.mcap"
    with open_dataset(src) as ds, DatasetWriter.layer(layer, source=ds, layer_name="seg") as w:
        masks = {}
        for k, frame in enumerate(ds):
            mask = np.full((48, 64), 75, np.uint8)
            mask[k : k + 10, 5:20] = 255
            masks[frame.name] = mask
            w.write_layer(frame.name, frame.stamp_ns, segmentation=mask)
    export([src, layer], tmp_path / "ref", format="rliac-folder", quiet=True)
    lines = read_frames_file(tmp_path / "ref" / "rliac_frames.txt")
    for stem, line in lines.items():
        seg = cv2.imread(
            str(tmp_path / "ref" / "image_data" / f"{stem}_GT.png"), cv2.IMREAD_UNCHANGED
        )
        np.testing.assert_array_equal(seg, masks[line.name])
