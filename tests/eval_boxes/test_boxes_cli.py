"""``rliac-eval boxes`` end to end on a generated room: outputs, leaderboard, layer, errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from rliac_data.mcap.reader import open_dataset
from rliac_eval.cli import main as eval_main
from rliac_eval.results import load_results

SETS = "eb,eb+oracle,eb+bms,segboxes,eb+oracle+sb"


def oracle_maps(base: Path, folder: Path) -> Path:
    """The ground-truth masks of every frame as PNG maps."""
    import cv2

    with open_dataset(base) as ds:
        for frame in ds.iter_frames(("gt_saliency",)):
            path = folder / (frame.name + ".png")
            path.parent.mkdir(parents=True, exist_ok=True)
            assert frame.gt_saliency is not None
            cv2.imwrite(str(path), frame.gt_saliency)
    return folder


@pytest.fixture(scope="module")
def outputs(room: tuple[Path, Path], tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    base, seg = room
    folder = tmp_path_factory.mktemp("boxes")
    maps = oracle_maps(base, folder / "oracle")
    args = [str(base), str(seg), "-m", f"oracle={maps}", "-p", SETS, "--min-box-area", "250"]
    args += ["--split", "all"]
    args += ["--cache", str(folder / "cache"), "-o", str(folder / "out")]
    result = CliRunner().invoke(eval_main, ["boxes", *args])
    assert result.exit_code == 0, result.output
    return folder / "out", result.output


def test_table_results_and_leaderboard(outputs: tuple[Path, str]) -> None:
    out, text = outputs
    assert "DR@100" in text and "proposals computed: edgeboxes 16, segboxes 16" in text
    files = sorted(out.glob("boxes_*.json"))
    assert len(files) == 5
    results = {r.method: r for r in map(load_results, files)}
    assert set(results) == set(SETS.split(","))
    eb, oracle = results["eb"].metrics, results["eb+oracle"].metrics
    assert oracle["dr_auc"] > eb["dr_auc"]  # the map lifts EdgeBoxes on real clutter
    assert results["segboxes"].metrics["mean_proposals"] < 100
    assert len(results["eb"].curves["detection_rate"]["n"]) == 100
    board = CliRunner().invoke(eval_main, ["leaderboard", str(out), "--format", "md"])
    assert board.exit_code == 0, board.output
    # The boxes table lists every set, best detection rate at 100 first.
    rows = [
        line.split("|")[1].strip(" *")
        for line in board.output.splitlines()
        if line.startswith("| ")
    ]
    order = [m for m in rows if m in results]
    assert sorted(order) == sorted(results)
    top = [float(results[m].metrics["dr_100"]) for m in order]  # type: ignore[arg-type]
    assert top == sorted(top, reverse=True)


def test_curve_files_and_mosaic(outputs: tuple[Path, str]) -> None:
    import cv2

    out, _ = outputs
    curve = pd.read_csv(out / "detection_rate.csv")
    assert len(curve) == 5 * 100 and set(curve["set"]) == set(SETS.split(","))
    eb = curve[curve["set"] == "eb"]
    assert eb["detection_rate"].is_monotonic_increasing
    saved = load_results(next(out.glob("boxes_*_eb.json")))
    np.testing.assert_allclose(
        eb["detection_rate"], saved.curves["detection_rate"]["detection_rate"]
    )
    mosaic = cv2.imread(str(out / "mosaic.png"))
    figure = cv2.imread(str(out / "detection_rate.png"))
    assert mosaic is not None and figure is not None
    assert mosaic.shape[1] >= 5 * 320  # one column per set


def test_proposals_layer_reads_back_with_the_mcap_library(
    outputs: tuple[Path, str], room: tuple[Path, Path]
) -> None:
    out, _ = outputs
    layer = out / "proposals.mcap"
    boxes: dict[str, list[object]] = {}
    with open(layer, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, _, msg in reader.iter_decoded_messages():
            boxes.setdefault(channel.topic, []).append((schema.name, msg))  # type: ignore[union-attr]
    expected = {f"/proposals/{s.replace('+', '_')}" for s in SETS.split(",")}
    assert expected | {t + "/annotations" for t in expected} <= set(boxes)
    name, first = boxes["/proposals/eb"][0]  # type: ignore[misc]
    assert name == "vision_msgs/msg/Detection2DArray" and len(first.detections) == 100
    scores = [d.results[0].hypothesis.score for d in first.detections]
    assert scores == sorted(scores, reverse=True) and scores[0] > 0  # EdgeBoxes' h, best first
    assert [d.id for d in first.detections[:3]] == ["1", "2", "3"]
    mirror_name, mirror = boxes["/proposals/eb/annotations"][0]  # type: ignore[misc]
    assert mirror_name == "foxglove_msgs/msg/ImageAnnotations" and len(mirror.points) == 100
    # The layer is a layer of the dataset: it opens with it, frames matched by name.
    base, seg = room
    with open_dataset([base, seg, layer]) as ds:
        assert "/proposals/eb_oracle_sb" in ds.info.layers


def test_guard_against_another_opencv_wheel(
    room: tuple[Path, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import cv2

    base, _ = room
    monkeypatch.delattr(cv2, "ximgproc")
    result = CliRunner().invoke(eval_main, ["boxes", str(base), "-p", "eb", "-o", str(tmp_path)])
    assert result.exit_code == 1
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: cv2.ximgproc is missing")
    assert "opencv-contrib-python-headless" in lines[0]


def test_bad_input_fails_in_one_line(room: tuple[Path, Path], tmp_path: Path) -> None:
    base, seg = room
    cases = {
        ("-p", "eb+oracle"): "unknown saliency map 'oracle'",
        ("-p", "edgebox"): "expected one of: bing, eb, edgeboxes",
        ("-p", "eb", "--edges", "sed"): "needs --sed-model",
        ("-p", "bing"): "bing needs --bing-model DIR",
    }
    for extra, message in cases.items():
        result = CliRunner().invoke(
            eval_main, ["boxes", str(base), str(seg), *extra, "-o", str(tmp_path)]
        )
        assert result.exit_code == 1, extra
        assert message in result.output and len(result.output.strip().splitlines()) == 1, (
            result.output
        )


def test_json_and_no_layer(room: tuple[Path, Path], tmp_path: Path) -> None:
    base, seg = room
    args = ["boxes", str(base), str(seg), "-p", "segboxes", "--no-layer", "--mosaic-frames", "0"]
    result = CliRunner().invoke(eval_main, [*args, "--no-cache", "--json", "-o", str(tmp_path)])
    assert result.exit_code == 0, result.output
    [row] = json.loads(result.output)
    with open_dataset(base) as ds:
        assert row["set"] == "segboxes" and row["frames"] == len(ds.eval_split) > 0
    assert not (tmp_path / "proposals.mcap").exists() and not (tmp_path / "mosaic.png").exists()
