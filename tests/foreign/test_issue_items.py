"""The breakages found on real files (issue 14), each on a set written by OpenCV, Pillow or scipy.

Image sets are written here file by file, as a dataset's release is, never
by the project's generator; each test names the item it covers.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from click.testing import CliRunner
from foreign.foreign_writers import rosbag_record
from PIL import Image

from rliac_data.camera import Camera
from rliac_data.cli import main as data_cli
from rliac_data.errors import DatasetError, EvaluationError, SegmentationError
from rliac_data.mcap.reader import open_dataset

W, H = 48, 36


def ciptadi_set(
    root: Path,
    *,
    frames: int = 3,
    depth: str = "png16",
    size: tuple[int, int] = (W, H),
    counts_per_m: float = 1000.0,
) -> dict[str, np.ndarray]:
    """A Ciptadi-style folder (RGB/, depth/, GT/) written with OpenCV and Pillow.

    Returns the metric depth (mm) written per stem; ``depth`` is ``png16``
    (16-bit counts of 1/``counts_per_m`` m), ``png8`` (8-bit normalised, as the
    saliency sets store it) or ``bmp`` (8-bit, Pillow).
    """
    rng = np.random.default_rng(5)
    w, h = size
    for sub in ("RGB", "depth", "GT"):
        (root / sub).mkdir(parents=True, exist_ok=True)
    truth: dict[str, np.ndarray] = {}
    for i in range(1, frames + 1):
        stem = f"{i:04d}"
        rgb = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
        Image.fromarray(rgb).save(root / "RGB" / f"{stem}.jpg", quality=95)
        mm = rng.integers(600, 3000, (h, w)).astype(np.float64)
        truth[stem] = mm
        if depth == "png16":
            counts = np.rint(mm / 1000.0 * counts_per_m).astype(np.uint16)
            assert cv2.imwrite(str(root / "depth" / f"{stem}.png"), counts)
        elif depth == "png8":
            norm = np.rint(mm / mm.max() * 255).astype(np.uint8)
            assert cv2.imwrite(str(root / "depth" / f"{stem}.png"), norm)
        else:
            Image.fromarray((mm / 20).astype(np.uint8)).save(root / "depth" / f"{stem}.bmp")
        gt = np.zeros((h, w), np.uint8)
        gt[h // 4 : h // 2, w // 4 : w // 2] = 255
        Image.fromarray(gt).save(root / "GT" / f"{stem}.png")
    return truth


def cli(main: object, *args: object) -> tuple[int, str]:
    res = CliRunner().invoke(main, [str(a) for a in args])  # type: ignore[arg-type]
    assert "Traceback" not in res.output, res.output
    return res.exit_code, res.output


def convert(src: Path, out: Path, *extra: object) -> str:
    code, output = cli(data_cli, "convert", src, out, "--quiet", *extra)
    assert code == 0, output
    return output


@pytest.fixture
def normalised(tmp_path: Path) -> Path:
    ciptadi_set(tmp_path / "sal", depth="png8")
    convert(tmp_path / "sal", tmp_path / "sal.mcap")
    return tmp_path / "sal.mcap"


def test_item1_every_consumer_of_depth_refuses_normalised_depth(
    normalised: Path, tmp_path: Path
) -> None:
    from rliac_eval.cli import main as eval_cli
    from rliac_eval.methods.registry import METHODS

    with open_dataset(normalised) as ds:
        assert not ds.info.depth_metric
        with pytest.raises(DatasetError, match=r"depth is not metric.*the exploration"):
            ds.need_metric_depth("the exploration")
        with pytest.raises(EvaluationError, match="segmentation method needs metric depth"):
            METHODS.get("segmentation").for_dataset(ds)
    code, out = cli(eval_cli, "predict", normalised, "-m", "segmentation", "--split", "all",
                    "-o", tmp_path / "maps")  # fmt: skip
    assert code == 1 and "depth is not metric" in out, out
    assert not (tmp_path / "maps").exists() or not any((tmp_path / "maps").iterdir())
    code, out = cli(data_cli, "segment", normalised, "-o", tmp_path / "seg.mcap")
    assert code == 1 and "depth is not metric" in out
    from rliac_data.segmentation.dataset import segment_dataset

    with pytest.raises(SegmentationError, match="depth is not metric"):
        segment_dataset(normalised, tmp_path / "seg.mcap", quiet=True)
    from rliac_eval.isl.run import learn_and_export

    with pytest.raises(EvaluationError, match="ISL's on-the-fly segmentation needs metric"):
        learn_and_export([normalised], tmp_path / "isl")
    from rliac_eval.exploration.environment import environment_from_dataset

    with pytest.raises(EvaluationError, match="exploration's depth rays needs metric"):
        environment_from_dataset(normalised)


def test_item2_export_then_convert_keeps_intrinsics_and_depth_kind(
    normalised: Path, tmp_path: Path
) -> None:
    rec = rosbag_record(tmp_path / "robot.bag", frames=3)
    convert(rec.path, tmp_path / "robot.mcap")
    for src in (normalised, tmp_path / "robot.mcap"):
        folder = tmp_path / f"{src.stem}-folder"
        code, out = cli(data_cli, "export", src, folder, "--format", "rliac-folder", "-q")
        assert code == 0, out
        convert(folder, tmp_path / f"{src.stem}-back.mcap")
        with open_dataset(src) as a, open_dataset(tmp_path / f"{src.stem}-back.mcap") as b:
            assert b.camera == a.camera
            assert b.info.depth_metric == a.info.depth_metric
            assert b.info.intrinsics == a.info.intrinsics
            assert b.info.dataset_name == a.info.dataset_name
            np.testing.assert_array_equal(b[0].depth_mm, a[0].depth_mm)
    # what the format cannot hold is said
    code, out = cli(data_cli, "export", tmp_path / "robot.mcap", tmp_path / "p", "-q")
    assert "not kept by the png format: depth, intrinsics, poses, occupancy grids, stamps" in out
    code, out = cli(data_cli, "export", tmp_path / "robot.mcap", tmp_path / "f2",
                    "--format", "rliac-folder", "-q")  # fmt: skip
    assert "not kept by the rliac-folder format: poses, occupancy grids" in out


def test_item3_ciptadi_honours_the_depth_scale_of_its_profile(tmp_path: Path) -> None:
    truth = ciptadi_set(tmp_path / "tum", depth="png16", counts_per_m=5000.0)  # TUM-style
    profile = tmp_path / "tum.toml"
    profile.write_text("[depth]\nscale_m = 0.0002\n")
    convert(tmp_path / "tum", tmp_path / "tum.mcap", "--profile", profile)
    with open_dataset(tmp_path / "tum.mcap") as ds:
        for frame in ds:
            # counts of 0.2 mm back to whole millimetres
            counts = np.rint(truth[frame.name] / 1000.0 * 5000.0)
            np.testing.assert_array_equal(frame.depth_mm, np.rint(counts * 0.2).astype(np.uint16))
    bad = tmp_path / "bad.toml"
    bad.write_text("[depth]\nscale = 0.0002\n")
    code, out = cli(data_cli, "convert", tmp_path / "tum", tmp_path / "x.mcap", "--profile", bad)
    assert code == 1 and "unknown key 'scale' in [depth]" in out


def test_item5_two_unrelated_base_files_are_refused(normalised: Path, tmp_path: Path) -> None:
    ciptadi_set(tmp_path / "other", size=(40, 30))
    convert(tmp_path / "other", tmp_path / "other.mcap")
    with pytest.raises(DatasetError, match=r"are not one dataset .*dataset_name"):
        open_dataset([normalised, tmp_path / "other.mcap"])
    code, out = cli(data_cli, "info", normalised, tmp_path / "other.mcap")
    assert code == 1 and "are not one dataset" in out and "camera 48x36" in out


def test_item6_one_topic_for_two_roles_names_the_collision(tmp_path: Path) -> None:
    rec = rosbag_record(tmp_path / "robot.bag", frames=3)
    profile = tmp_path / "p.toml"
    profile.write_text('[topics]\ndepth = ["/camera/rgb/image_color"]\n')
    code, out = cli(data_cli, "convert", rec.path, tmp_path / "o.mcap", "--profile", profile)
    assert code == 1
    assert "one topic for two roles (/camera/rgb/image_color is both rgb and depth)" in out


def test_item8_bmp_depth_names_the_extension(tmp_path: Path) -> None:
    ciptadi_set(tmp_path / "bmp", depth="bmp")
    code, out = cli(data_cli, "convert", tmp_path / "bmp", tmp_path / "o.mcap")
    assert code == 1 and "depth/ holds 3 .bmp files: depth must be PNG or TIFF" in out
    # a set where only some depth maps are BMP skips those, by name
    ciptadi_set(tmp_path / "mixed", depth="png16")
    Image.fromarray(np.zeros((H, W), np.uint8)).save(tmp_path / "mixed" / "depth" / "0004.bmp")
    Image.fromarray(np.zeros((H, W, 3), np.uint8)).save(tmp_path / "mixed" / "RGB" / "0004.png")
    out = convert(tmp_path / "mixed", tmp_path / "m.mcap")
    assert "1 x unsupported depth file type .bmp: 0004" in out


def test_item10_annotated_with_nothing_is_not_unannotated(tmp_path: Path) -> None:
    import scipy.io

    root = tmp_path / "rgbd-scenes"
    rng = np.random.default_rng(1)
    for scene in ("desk_1", "table_1"):
        (root / scene).mkdir(parents=True)
        for n in (1, 2):
            cv2.imwrite(
                str(root / scene / f"{scene}_{n}.png"),
                rng.integers(0, 256, (H, W, 3), dtype=np.uint8),
            )
            cv2.imwrite(str(root / scene / f"{scene}_{n}_depth.png"), rng.integers(500, 3000, (H, W)).astype(np.uint16))  # fmt: skip
    # desk_1 is labelled: frame 1 has a bowl, frame 2 nothing (an empty entry); table_1 has no .mat
    box = np.array([("bowl", 1.0, 3.0, 10.0, 4.0, 12.0)], dtype=[
        ("category", object), ("instance", float), ("top", float), ("bottom", float),
        ("left", float), ("right", float)])  # fmt: skip
    cells = np.empty((1, 2), dtype=object)
    cells[0, 0], cells[0, 1] = box, np.zeros((0, 0))
    scipy.io.savemat(root / "desk_1" / "desk_1.mat", {"bboxes": cells})
    convert(root, tmp_path / "w.mcap", "--from", "washington")
    with open_dataset(tmp_path / "w.mcap") as ds:
        boxes = {f.name: f.gt_boxes for f in ds}
    assert boxes["desk_1/desk_1_1"] is not None and len(boxes["desk_1/desk_1_1"]) == 1
    assert boxes["desk_1/desk_1_2"] == ()  # annotated: no object
    assert boxes["table_1/table_1_1"] is None and boxes["table_1/table_1_2"] is None
    _, out = cli(data_cli, "info", tmp_path / "w.mcap")
    assert "boxes annotated on 2 (1 with at least one box)" in out


def test_item12_default_intrinsics_keep_square_pixels(tmp_path: Path) -> None:
    cam = Camera.kinect(960, 1080)
    assert (cam.fx, cam.fy) == (787.5, 787.5)
    assert (cam.cx, cam.cy) == (479.5, 539.5)
    assert Camera.kinect(320, 240) == Camera(320, 240, 262.5, 262.5, 159.5, 119.5)
    ciptadi_set(tmp_path / "portrait", size=(36, 48))  # portrait frames
    convert(tmp_path / "portrait", tmp_path / "p.mcap")
    with open_dataset(tmp_path / "p.mcap") as ds:
        assert ds.camera.fx == ds.camera.fy == pytest.approx(525 * 36 / 640)
        assert ds.info.intrinsics == "assumed"
    _, out = cli(data_cli, "info", tmp_path / "p.mcap")
    assert "(assumed: no calibration in the source; square pixels" in out


def test_item13_outputs_create_their_missing_parent(normalised: Path, tmp_path: Path) -> None:
    code, out = cli(data_cli, "export", normalised, tmp_path / "a" / "b" / "frames", "-q")
    assert code == 0, out
    assert len(list((tmp_path / "a" / "b" / "frames").glob("*.png"))) == 3
    ciptadi_set(tmp_path / "c")
    convert(tmp_path / "c", tmp_path / "x" / "y" / "c.mcap")
    assert (tmp_path / "x" / "y" / "c.mcap").is_file()
