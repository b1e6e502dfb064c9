"""``rliac-eval isl`` end to end on a real MCAP dataset, and the registered methods."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
import torch
from click.testing import CliRunner

from rliac_data.camera import Camera
from rliac_data.mcap.writer import DatasetWriter
from rliac_eval.cli import main
from rliac_eval.isl.learner import IncrementalSaliencyLearner
from rliac_eval.methods import METHODS, get_method


@pytest.fixture
def dataset(make_scene: Any, tmp_path: Path) -> Path:
    """14 frames of 160x120 with a segmentation layer, the last 3 held out."""
    path = tmp_path / "rooms.mcap"
    frames = [make_scene(i) for i in range(14)]
    with DatasetWriter(path, dataset_name="rooms", camera=Camera.kinect(160, 120)) as w:
        for frame in frames:
            w.write_frame(frame)
        w.set_eval_split([f.name for f in frames[-3:]])
    return path


def test_isl_command_writes_maps_checkpoints_and_model(tmp_path: Path, dataset: Path) -> None:
    out = tmp_path / "maps"
    model = tmp_path / "isl.npz"
    result = CliRunner().invoke(
        main,
        ["isl", str(dataset), "--out", str(out), "--checkpoints", "2,5,99", "--save", str(model),
         "--order", "shuffled", "--seed", "3", "--quiet"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "3 eval maps after 11 training frames" in result.output
    for name in ("room_11", "room_12", "room_13"):
        png = cv2.imread(str(out / "room" / f"{name}.png"), cv2.IMREAD_UNCHANGED)
        assert png.shape == (120, 160) and png.dtype == np.uint8
        assert (out / "checkpoint_2" / "room" / f"{name}.png").is_file()
        assert (out / "checkpoint_5" / "room" / f"{name}.png").is_file()
    assert not (out / "checkpoint_99").exists()  # beyond the training frames
    assert not (out / "room" / "room_0.png").exists()  # training frames get no map
    learner = IncrementalSaliencyLearner.load(model)
    assert learner.n_observed_ == 11
    # the saved model predicts what was written (PNG = map x 255, rounded)
    again = tmp_path / "again"
    result = CliRunner().invoke(
        main, ["isl", str(dataset), "-o", str(again), "--model", str(model), "-q"]
    )
    assert result.exit_code == 0, result.output
    assert "after 0 training frames" in result.output
    a = cv2.imread(str(out / "room" / "room_12.png"), cv2.IMREAD_UNCHANGED)
    b = cv2.imread(str(again / "room" / "room_12.png"), cv2.IMREAD_UNCHANGED)
    np.testing.assert_array_equal(a, b)


def test_isl_command_errors(tmp_path: Path, dataset: Path) -> None:
    bad = tmp_path / "bad.npz"
    np.savez(bad, meta=np.array(json.dumps({"format": "rliac-isl-model", "version": 99})))
    result = CliRunner().invoke(
        main, ["isl", str(dataset), "-o", str(tmp_path / "o"), "--model", str(bad)]
    )
    assert result.exit_code == 1
    assert "format version 99" in result.output and "Traceback" not in result.output
    result = CliRunner().invoke(
        main, ["isl", str(dataset), "-o", str(tmp_path / "o"), "--checkpoints", "a,b"]
    )
    assert result.exit_code == 1 and "comma-separated" in result.output
    weights = tmp_path / "w.pt"
    weights.write_bytes(b"x")
    result = CliRunner().invoke(
        main, ["isl", str(dataset), "-o", str(tmp_path / "o"), "--weights", str(weights)]
    )
    assert result.exit_code == 1 and "--weights applies to cnn" in result.output
    result = CliRunner().invoke(
        main, ["isl", str(dataset), "-o", str(tmp_path / "o"), "--features", "cnn"]
    )
    assert result.exit_code == 1 and "needs --weights" in result.output


def test_help_has_an_example() -> None:
    result = CliRunner().invoke(main, ["isl", "--help"])
    assert result.exit_code == 0 and "Example:" in result.output


def test_cam_method_zeroes_absent_classes(make_scene: Any, tmp_path: Path) -> None:
    from rliac_eval.isl.cam import ClassActivationSaliency, read_classes
    from rliac_eval.isl.features.cnn import build_googlenet_cam

    assert {"isl", "cam"} <= set(METHODS.names())
    torch.manual_seed(0)
    net = build_googlenet_cam()
    weights = tmp_path / "cam.pt"
    torch.save(net.state_dict(), weights)
    classes = tmp_path / "classes.txt"
    classes.write_text("# present in the dataset\n7 cock\n\n")
    np.testing.assert_array_equal(read_classes(classes), [7])
    frame = make_scene(2, width=128, height=96)
    cam = ClassActivationSaliency(weights=weights, classes=classes)
    low, stride = cam.lowres(frame.rgb)
    assert stride == 16 and low.shape == (6, 8)
    # only class 7 enabled: the map is class 7's CAM (its probability scales it away)
    x = frame.rgb[:, :, ::-1].astype(np.float32) - np.array([104.0, 117.0, 123.0], np.float32)
    with torch.no_grad():
        maps = net.features(torch.from_numpy(x.transpose(2, 0, 1).copy())[None])[0]
        ref = torch.einsum("k,khw->hw", net.cam_fc.weight[7], maps).numpy()
    ref = (ref - ref.min()) / (ref.max() - ref.min())
    np.testing.assert_allclose(low, ref, atol=1e-4)
    method = get_method("cam", weights=str(weights), classes=str(classes))
    smap = method.predict(frame)
    assert smap.shape == (96, 128) and smap.dtype == np.float32
    assert smap.min() >= 0.0 and smap.max() <= 1.0
    bad = tmp_path / "bad.txt"
    bad.write_text("1001\n")
    from rliac_data.errors import EvaluationError

    with pytest.raises(EvaluationError, match=r"bad\.txt:1: expected a class index"):
        read_classes(bad)


def test_isl_takes_the_segmentation_profile_from_the_dataset_as_segment_does(
    tmp_path: Path,
) -> None:
    from rliac_data.converters import write_native
    from rliac_data.mcap.reader import open_dataset
    from rliac_data.synth import generate

    room = tmp_path / "room.mcap"  # a tabletop room, no segmentation layer
    write_native("mcap", generate("room", frames=12, seed=0, size=(64, 48)), room, quiet=True)
    assert open_dataset(room).info.segmentation_profile == "tabletop"
    args = ["isl", str(room), "-o", str(tmp_path / "maps"), "-q"]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    assert "segmentation profile tabletop" in res.output
    res = CliRunner().invoke(main, [*args, "--profile", "floor"])  # asked for: obeyed
    assert res.exit_code == 0 and "segmentation profile floor" in res.output
