"""DatasetWriter -> open_dataset round trips, on disk, through the real reader."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from conftest import make_frames

from rliac_data import schema
from rliac_data.camera import Camera
from rliac_data.errors import DatasetError
from rliac_data.frame import Box, Frame
from rliac_data.grid import OccupancyGrid
from rliac_data.mcap.reader import open_dataset
from rliac_data.mcap.writer import DatasetWriter


def test_round_trip_is_lossless(write_dataset, small_camera: Camera) -> None:
    path = write_dataset(6)
    expected = make_frames(6, width=64, height=48)
    ds = open_dataset(path)
    assert len(ds) == 6
    assert ds.names == tuple(f.name for f in expected)
    assert ds.camera == small_camera
    for got, want in zip(ds, expected, strict=True):
        assert got.name == want.name and got.stamp_ns == want.stamp_ns
        np.testing.assert_array_equal(got.rgb, want.rgb)
        np.testing.assert_array_equal(got.depth_mm, want.depth_mm)
        assert got.depth_mm.dtype == np.uint16
        np.testing.assert_allclose(got.pose_map_camera, want.pose_map_camera, atol=1e-12)
        np.testing.assert_array_equal(got.gt_saliency, want.gt_saliency)
        assert got.gt_boxes == want.gt_boxes
        assert got.area == want.area
    assert ds.eval_split == ("seq/seq_5",)
    assert ds.info.frame_count == 6
    assert set(ds.info.areas) == {"lab", "corridor"}
    grid = ds.occupancy_grid()
    assert grid is not None and grid.data.shape == (20, 30)
    assert grid.resolution_m == 0.05 and grid.origin_x_m == -0.5
    ds.close()


def test_random_access_by_index_and_name(write_dataset) -> None:
    path = write_dataset(8)
    expected = make_frames(8, width=64, height=48)
    with open_dataset(path) as ds:
        np.testing.assert_array_equal(ds[5].rgb, expected[5].rgb)
        np.testing.assert_array_equal(ds["seq/seq_2"].depth_mm, expected[2].depth_mm)
        assert ds[-1].name == "seq/seq_7"
        assert ds.index("seq/seq_3") == 3
        with pytest.raises(DatasetError, match="no frame named"):
            ds["nope"]
        with pytest.raises(DatasetError, match="out of range"):
            ds[8]


def test_fields_decode_only_what_is_asked(write_dataset) -> None:
    with open_dataset(write_dataset(3)) as ds:
        frames = list(ds.iter_frames(fields=("gt_saliency",)))
        assert [f.name for f in frames] == list(ds.names)
        assert frames[0].rgb is None and frames[0].gt_saliency is not None
        assert frames[0].size == ds.camera.size  # from the camera, not an image
        with pytest.raises(DatasetError, match="Unknown frame fields"):
            ds.read(0, fields=("colour",))


def test_pose_goes_through_base_link(tmp_path: Path, small_camera: Camera) -> None:
    base_to_camera = np.eye(4)
    base_to_camera[:3, 3] = [0.1, 0.0, 1.0]
    frames = make_frames(2, width=64, height=48)
    path = tmp_path / "b.mcap"
    with DatasetWriter(
        path, dataset_name="b", camera=small_camera, base_to_camera=base_to_camera
    ) as w:
        for f in frames:
            w.write_frame(f)
    from rliac_data.mcap import messages
    from rliac_data.mcap.typestore import deserialize

    with open_dataset(path) as ds:
        f = ds.files[0]
        static = [deserialize(d, t) for _, t, _, d in f.iter_raw([schema.TF_STATIC.name])]
        tfs = [deserialize(d, t) for _, t, _, d in f.iter_raw([schema.TF.name])]
        assert len(static) == 1
        t_bc = messages.transform_matrix(static[0].transforms[0].transform)
        t_mb = messages.transform_matrix(tfs[1].transforms[0].transform)
        np.testing.assert_allclose(t_mb @ t_bc, frames[1].pose_map_camera, atol=1e-9)
        np.testing.assert_allclose(ds[1].pose_map_camera, frames[1].pose_map_camera, atol=1e-12)


def test_several_files_and_a_layer_are_one_dataset(tmp_path: Path, small_camera: Camera) -> None:
    frames = make_frames(6, width=64, height=48)
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    # interleaved stamps across two files: iteration must merge them
    for path, part in ((a, frames[0::2]), (b, frames[1::2])):
        with DatasetWriter(path, dataset_name="ab", camera=small_camera) as w:
            for f in part:
                w.write_frame(f)
    ds = open_dataset([b, a])
    assert ds.names == tuple(f.name for f in frames)
    layer = tmp_path / "seg.mcap"
    masks = {f.name: np.full((48, 64), i, np.uint8) for i, f in enumerate(frames)}
    with DatasetWriter.layer(layer, source=ds, layer_name="segmentation") as w:
        for f in frames[::-1][::-1]:
            if f.name == "seq/seq_4":
                continue  # a layer may cover only some frames
            w.write_layer(
                f.name,
                f.stamp_ns,
                segmentation=masks[f.name],
                seg_boxes=(Box(1, 1, 3, 3, "object"),),
                saliency={"isl": masks[f.name]},
            )
    merged = open_dataset([a, layer, b])
    got = list(merged)
    assert [f.name for f in got] == [f.name for f in frames]
    for f in got:
        if f.name == "seq/seq_4":
            assert f.segmentation is None and not f.saliency
        else:
            np.testing.assert_array_equal(f.segmentation, masks[f.name])
            np.testing.assert_array_equal(f.saliency["isl"], masks[f.name])
            assert f.seg_boxes == (Box(1, 1, 3, 3, "object"),)
    np.testing.assert_array_equal(merged["seq/seq_3"].segmentation, masks["seq/seq_3"])
    assert "/segmentation/mask" in merged.info.layers
    with pytest.raises(DatasetError, match="only layer files"):
        open_dataset(layer)


def test_refuses_to_overwrite_without_force(write_dataset, small_camera: Camera) -> None:
    path = write_dataset(2)
    before = path.read_bytes()
    with pytest.raises(DatasetError, match="exists"):
        DatasetWriter(path, dataset_name="x", camera=small_camera)
    assert path.read_bytes() == before
    with DatasetWriter(path, dataset_name="x", camera=small_camera, force=True) as w:
        w.write_frame(make_frames(1, width=64, height=48)[0])
    assert len(open_dataset(path)) == 1


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_crash_leaves_the_target_untouched(write_dataset, small_camera: Camera, error) -> None:
    path = write_dataset(2)
    before = path.read_bytes()
    with (
        pytest.raises(error),
        DatasetWriter(path, dataset_name="x", camera=small_camera, force=True) as w,
    ):
        w.write_frame(make_frames(1, width=64, height=48)[0])
        raise error
    assert path.read_bytes() == before
    assert sorted(os.listdir(path.parent)) == [path.name]  # no temporary file left
    fresh = path.with_name("fresh.mcap")
    with pytest.raises(error), DatasetWriter(fresh, dataset_name="x", camera=small_camera):
        raise error
    assert not fresh.exists()


def test_bad_frames_are_refused(tmp_path: Path, small_camera: Camera) -> None:
    frames = make_frames(2, width=64, height=48)
    with DatasetWriter(tmp_path / "x.mcap", dataset_name="x", camera=small_camera) as w:
        w.write_frame(frames[1])
        with pytest.raises(DatasetError, match="must not decrease"):
            w.write_frame(frames[0])
        with pytest.raises(DatasetError, match="written twice"):
            w.write_frame(frames[1])
        small = Frame("s", frames[1].stamp_ns + 1, frames[0].rgb[:10], frames[0].depth_mm)
        with pytest.raises(DatasetError, match="expected rgb and depth of 64x48"):
            w.write_frame(small)
    late = Frame("late", 2**31 * 10**9, frames[0].rgb, frames[0].depth_mm)
    with (
        pytest.raises(DatasetError, match="int32 seconds"),
        DatasetWriter(tmp_path / "late.mcap", dataset_name="x", camera=small_camera) as w,
    ):
        w.write_frame(late)
    assert not (tmp_path / "late.mcap").exists()
    with pytest.raises(DatasetError, match=r"ending in \.mcap"):
        DatasetWriter(tmp_path / "x.bag", dataset_name="x", camera=small_camera)


def test_grid_written_before_frames_lands_at_first_stamp(tmp_path: Path, small_camera) -> None:
    path = tmp_path / "g.mcap"
    grid = OccupancyGrid(np.zeros((4, 5), np.int8), 0.05)
    frames = make_frames(2, width=64, height=48)
    with DatasetWriter(path, dataset_name="g", camera=small_camera) as w:
        w.write_map(grid)
        w.write_frame(frames[0])
        w.write_map(OccupancyGrid(np.full((4, 5), 100, np.int8), 0.05, stamp_ns=frames[1].stamp_ns))
        w.write_frame(frames[1])
    with open_dataset(path) as ds:
        grids = list(ds.occupancy_grids())
        assert [g.stamp_ns for g in grids] == [frames[0].stamp_ns, frames[1].stamp_ns]
        last = ds.occupancy_grid()
        assert last is not None and (last.data == 100).all()


def test_iter_frames_of_named_frames_reads_only_their_span(write_dataset) -> None:
    with open_dataset(write_dataset(8)) as ds:
        shard = ["seq/seq_5", "seq/seq_3"]
        got = list(ds.iter_frames(names=shard))
        assert [f.name for f in got] == ["seq/seq_3", "seq/seq_5"]
        assert list(ds.iter_frames(names=[])) == []
        with pytest.raises(DatasetError, match="no frame named"):
            list(ds.iter_frames(names=["nope"]))


def _write_into(target: object, camera: Camera, frames: list[Frame], **kw: object) -> None:
    with DatasetWriter(target, dataset_name="small", camera=camera, **kw) as w:  # type: ignore[arg-type]
        for f in frames:
            w.write_frame(f)
        w.set_eval_split([frames[-1].name])


def test_a_bytesio_round_trip_is_the_file_a_path_gets(tmp_path: Path, small_camera: Camera) -> None:
    import io

    from mcap.reader import make_reader

    frames = make_frames(4, width=64, height=48)
    buffer = io.BytesIO()
    _write_into(buffer, small_camera, frames)
    assert not buffer.closed  # the owner's stream: flushed, left open
    _write_into(tmp_path / "same.mcap", small_camera, frames)
    assert buffer.getvalue() == (tmp_path / "same.mcap").read_bytes()
    # read back from memory by the mcap library, and by our reader from the bytes on disk
    reader = make_reader(io.BytesIO(buffer.getvalue()))
    meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert meta[schema.METADATA_NAME]["frame_count"] == "4"
    topics = [c.topic for _, c, _ in reader.iter_messages(topics=[schema.FRAME.name])]
    assert len(topics) == 4
    (tmp_path / "back.mcap").write_bytes(buffer.getvalue())
    with open_dataset(tmp_path / "back.mcap") as ds:
        assert ds.names == tuple(f.name for f in frames)
        np.testing.assert_array_equal(ds[2].rgb, frames[2].rgb)


def test_the_file_is_acquired_on_enter_and_path_rules_apply_to_paths_only(
    tmp_path: Path, small_camera: Camera
) -> None:
    import io

    target = tmp_path / "out" / "late.mcap"
    writer = DatasetWriter(target, dataset_name="x", camera=small_camera)
    assert not (tmp_path / "out").exists()  # validated, nothing acquired yet
    with writer as w:
        assert [p.name for p in target.parent.iterdir()] != []  # the temporary file
        assert not target.exists()
        w.write_frame(make_frames(1)[0])
    assert sorted(os.listdir(target.parent)) == ["late.mcap"]
    with pytest.raises(DatasetError, match="exists; pass force=True"):
        DatasetWriter(target, dataset_name="x", camera=small_camera)
    # a stream has no name to refuse nor to rename onto; an abort leaves it open
    buffer = io.BytesIO()
    with (
        pytest.raises(DatasetError, match="stamps must not decrease"),
        DatasetWriter(buffer, dataset_name="x", camera=small_camera) as w,
    ):
        first, second = make_frames(2)
        w.write_frame(second)
        w.write_frame(first)
    assert not buffer.closed and buffer.getvalue().startswith(b"\x89MCAP0\r\n")
    used = io.BytesIO(b"junk")
    used.seek(4)
    with pytest.raises(DatasetError, match="expected an empty stream"):
        DatasetWriter(used, dataset_name="x", camera=small_camera).open()
