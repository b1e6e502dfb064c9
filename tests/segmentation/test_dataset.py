"""`rliac-data segment` and segment_dataset on real MCAP files (writer + reader)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from segmentation.seg_scenes import Scene

from rliac_data.camera import Camera
from rliac_data.cli import main
from rliac_data.errors import SegmentationError
from rliac_data.frame import Frame
from rliac_data.mcap.reader import open_dataset
from rliac_data.mcap.writer import DatasetWriter
from rliac_data.schema import SALIENT
from rliac_data.segmentation import SegmentationParams, Segmenter, up_from_pose
from rliac_data.segmentation.dataset import (
    METADATA_NAME,
    choose_profile,
    plan_chunks,
    segment_dataset,
)

CAMERA = Camera.kinect(160, 120)
SCENES = {
    "hall": Scene(boxes=((-0.6, 1.8, 0.0, -0.2, 2.2, 0.4), (0.3, 2.0, 0.0, 0.6, 2.3, 0.6))),
    "lab": Scene(tilt_deg=15.0, boxes=((-0.2, 2.0, 0.0, 0.2, 2.4, 0.5),)),
}


def write_dataset(path: Path, *, depth_metric: bool = True, profile: str | None = None) -> None:
    stamp = 1_000_000_000
    with DatasetWriter(
        path,
        dataset_name="analytic",
        camera=CAMERA,
        depth_metric=depth_metric,
        segmentation_profile=profile,
    ) as w:
        for seq, scene in SCENES.items():
            depth, _ = scene.render(CAMERA)
            for i in range(3):
                rgb = np.zeros((CAMERA.height, CAMERA.width, 3), np.uint8)
                d = depth.copy()
                if seq == "lab" and i == 1:
                    d[:] = 0  # a frame without depth: a warning, not a crash
                w.write_frame(
                    Frame(
                        f"{seq}/{seq}_{i}", stamp, rgb, d, pose_map_camera=scene.pose_map_camera()
                    )
                )
                stamp += 200_000_000


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("seg") / "analytic.mcap"
    write_dataset(path)
    return path


def test_cli_writes_a_layer_that_merges_with_the_source(dataset: Path, tmp_path: Path) -> None:
    out = tmp_path / "analytic.seg.mcap"
    res = CliRunner().invoke(main, ["segment", str(dataset), "-o", str(out), "--json", "-q"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.output)
    assert summary["frames"] == 6
    assert summary["profile"] == "floor"
    assert summary["warnings"] == {"no valid depth within range": 1}
    assert summary["frames_without_plane"] == 1
    assert summary["kept"] >= 3 * 2 + 2 * 1  # every box; a grazing side face may split off
    with open_dataset([dataset, out]) as ds:
        assert ds.metadata(METADATA_NAME)["profile"] == "floor"  # type: ignore[index]
        segmenters = {seq: Segmenter(CAMERA, SegmentationParams.profile("floor")) for seq in SCENES}
        for frame in ds:
            assert frame.segmentation is not None and frame.pose_map_camera is not None
            seq = frame.name.split("/")[0]
            scene = SCENES[seq]
            # the same sequence segmented in order, the up direction from the pose
            up = up_from_pose(frame.pose_map_camera)
            expected = segmenters[seq](frame.depth_mm, up_camera=up)
            assert np.array_equal(frame.segmentation, expected.mask)
            assert [b.as_xyxy() for b in frame.seg_boxes] == [b.as_xyxy() for b in expected.boxes]
            assert [b.label for b in frame.seg_boxes] == [b.label for b in expected.boxes]
            if frame.depth_mm.any():
                assert (frame.segmentation == SALIENT).any(), scene
    # the plain-text summary names the warning and its count
    again = CliRunner().invoke(main, ["segment", str(dataset), "-o", str(out), "--force", "-q"])
    assert again.exit_code == 0, again.output
    assert "warning: no valid depth within range: 1 frames" in again.output
    refused = CliRunner().invoke(main, ["segment", str(dataset), "-o", str(out), "-q"])
    assert refused.exit_code == 1
    assert "exists" in refused.output


def test_parallel_jobs_give_the_same_layer(dataset: Path, tmp_path: Path) -> None:
    one = segment_dataset(dataset, tmp_path / "one.mcap", quiet=True)
    two = segment_dataset(dataset, tmp_path / "two.mcap", jobs=2, quiet=True)
    assert one.chunks == two.chunks == 2
    assert (one.frames, one.kept, dict(one.warnings)) == (two.frames, two.kept, dict(two.warnings))
    with (
        open_dataset([dataset, tmp_path / "one.mcap"]) as a,
        open_dataset([dataset, tmp_path / "two.mcap"]) as b,
    ):
        for fa, fb in zip(
            a.iter_frames(("segmentation",)), b.iter_frames(("segmentation",)), strict=True
        ):
            assert np.array_equal(fa.segmentation, fb.segmentation)


def test_non_metric_depth_is_refused(tmp_path: Path) -> None:
    src = tmp_path / "normalised.mcap"
    write_dataset(src, depth_metric=False)
    with pytest.raises(SegmentationError, match="not metric"):
        segment_dataset(src, tmp_path / "out.mcap", quiet=True)
    res = CliRunner().invoke(main, ["segment", str(src), "-o", str(tmp_path / "o.mcap"), "-q"])
    assert res.exit_code == 1
    assert res.output.startswith("error: ") and "not metric" in res.output
    assert not (tmp_path / "o.mcap").exists()


def test_profile_from_the_dataset_hint(tmp_path: Path) -> None:
    src = tmp_path / "room.mcap"
    write_dataset(src, profile="tabletop")
    assert segment_dataset(src, tmp_path / "a.mcap", quiet=True).profile == "tabletop"
    chosen = segment_dataset(src, tmp_path / "b.mcap", profile="floor", quiet=True).profile
    assert chosen == "floor"
    assert choose_profile(None, "") == "floor"
    with pytest.raises(SegmentationError, match="tabletop"):
        choose_profile("kitchen", "")


def test_chunks_are_contiguous_and_split_at_sequences() -> None:
    names = [f"a/{i}" for i in range(5)] + [f"b/{i}" for i in range(3)]
    assert plan_chunks(names, 1) == [names[:5], names[5:]]
    chunks = plan_chunks(names, 4)
    assert [n for c in chunks for n in c] == names
    assert all(len({n.split("/")[0] for n in c}) == 1 for c in chunks)
    assert max(len(c) for c in chunks) == 2


def test_a_long_sequence_is_cut_into_contiguous_chunks(tmp_path: Path) -> None:
    src = tmp_path / "one.mcap"
    scene = SCENES["hall"]
    depth, _ = scene.render(CAMERA)
    with DatasetWriter(src, dataset_name="one", camera=CAMERA) as w:
        for i in range(6):
            rgb = np.zeros((CAMERA.height, CAMERA.width, 3), np.uint8)
            pose = scene.pose_map_camera()
            w.write_frame(Frame(f"walk/walk_{i}", (i + 1) * 200_000_000, rgb, depth, pose))
    three = segment_dataset(src, tmp_path / "three.mcap", jobs=3, quiet=True)
    one = segment_dataset(src, tmp_path / "one_job.mcap", quiet=True)
    assert (three.chunks, one.chunks) == (3, 1)
    assert three.frames == one.frames == 6
    with (
        open_dataset([src, tmp_path / "three.mcap"]) as a,
        open_dataset([src, tmp_path / "one_job.mcap"]) as b,
    ):
        assert a.names == b.names
        for fa, fb in zip(
            a.iter_frames(("segmentation",)), b.iter_frames(("segmentation",)), strict=True
        ):
            # a chunk starts with a fresh detection: the same plane up to noise
            assert np.mean(fa.segmentation == fb.segmentation) > 0.99
