"""The DSS / SalGAN round trip: export frames as PNG, run the program outside, score its maps.

The programs themselves cannot run here (their weights cannot be shipped), so
stand-ins written with OpenCV play them: they read each exported frame under
the name it was exported with and write a map of the same name, DSS at the
frame's size in 8-bit grey, SalGAN at 256x192 in 16-bit colour. The map is a
blurred ground truth of that frame, so a name mix-up would show in the AUC,
which is checked against sklearn on the maps resized as documented
(``cv2.INTER_LINEAR`` to the ground-truth size).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from click.testing import CliRunner
from sklearn.metrics import roc_auc_score

from rliac_data import open_dataset
from rliac_data.cli import main as data_main
from rliac_eval.cli import main as eval_main
from rliac_eval.results import load_results


@pytest.fixture(scope="module")
def room(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("external") / "room.mcap"
    result = CliRunner().invoke(
        data_main,
        ["synth", str(path), "--building", "room", "--frames", "40", "--size", "320x240", "-q"],
    )
    assert result.exit_code == 0, result.output
    return path


def _oracle(gt: np.ndarray) -> np.ndarray:
    """A map in [0, 1]: the salient mask, blurred (ties broken, not a perfect score)."""
    return cv2.GaussianBlur((gt == 255).astype(np.float32), (0, 0), 9.0)


def _run_stand_in(
    frames: Path,
    out: Path,
    truth: dict[str, np.ndarray],
    *,
    size: tuple[int, int] | None,
    bits: int,
    colour: bool,
) -> None:
    """What DSS or SalGAN does: every image of ``frames`` -> a map of the same relative name in ``out``."""
    for image in sorted(frames.rglob("*.png")):
        rel = image.relative_to(frames)
        name = rel.with_suffix("").as_posix()
        rgb = cv2.imread(str(image), cv2.IMREAD_COLOR)
        assert rgb is not None and rgb.shape[:2] == truth[name].shape  # the exported frame itself
        smap = _oracle(truth[name])
        if size is not None:
            smap = cv2.resize(smap, size, interpolation=cv2.INTER_AREA)
        scale = 65535 if bits == 16 else 255
        values = np.round(np.clip(smap, 0, 1) * scale).astype(np.uint16 if bits == 16 else np.uint8)
        if colour:
            values = cv2.merge([values, values, values])
        target = out / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        assert cv2.imwrite(str(target), values)


def _reference_auc(folder: Path, names: list[str], truth: dict[str, np.ndarray]) -> float:
    """Pooled AUC by sklearn on the maps resized to the ground truth (INTER_LINEAR)."""
    scores, labels = [], []
    for name in names:
        smap = cv2.imread(str(folder / f"{name}.png"), cv2.IMREAD_UNCHANGED)
        if smap.ndim == 3:
            smap = cv2.cvtColor(smap, cv2.COLOR_BGR2GRAY)
        gt = truth[name]
        smap = cv2.resize(smap, (gt.shape[1], gt.shape[0]), interpolation=cv2.INTER_LINEAR)
        keep = gt != 128
        scores.append(smap[keep].astype(np.float64))
        labels.append(gt[keep] == 255)
    return float(roc_auc_score(np.concatenate(labels), np.concatenate(scores)))


def test_dss_and_salgan_round_trip(room: Path, tmp_path: Path) -> None:
    frames = tmp_path / "frames"
    runner = CliRunner()
    result = runner.invoke(data_main, ["export", str(room), str(frames), "--format", "png", "-q"])
    assert result.exit_code == 0, result.output
    with open_dataset(room) as ds:
        truth = {f.name: f.gt_saliency for f in ds.iter_frames(fields=("gt_saliency",))}
        eval_names = list(ds.eval_split)
    assert sorted(
        p.relative_to(frames).with_suffix("").as_posix() for p in frames.rglob("*.png")
    ) == sorted(truth)
    dss, salgan = tmp_path / "dss", tmp_path / "salgan"
    _run_stand_in(frames, dss, truth, size=None, bits=8, colour=False)
    _run_stand_in(frames, salgan, truth, size=(256, 192), bits=16, colour=True)
    assert cv2.imread(str(salgan / f"{eval_names[0]}.png"), cv2.IMREAD_UNCHANGED).shape == (
        192,
        256,
        3,
    )
    out = tmp_path / "results"
    result = runner.invoke(
        eval_main,
        ["saliency", str(room), "-m", f"dss={dss}", "-m", f"salgan={salgan}", "-o", str(out), "-q"],
    )
    assert result.exit_code == 0, result.output
    for method, folder in (("dss", dss), ("salgan", salgan)):
        [path] = out.glob(f"saliency_*_{method}.json")
        results = load_results(path)
        assert results.provenance.ground_truth == "dataset" and results.provenance.ground_truth_hash
        auc = results.metrics["auc"]
        assert isinstance(auc, float) and 0.9 < auc < 1.0
        # 16-bit maps are scored exactly; the 8-bit DSS maps in 256 bins, as sklearn sees them
        assert auc == pytest.approx(_reference_auc(folder, eval_names, truth), abs=2e-3)


def test_missing_map_and_other_aspect_ratio_are_clear_errors(room: Path, tmp_path: Path) -> None:
    with open_dataset(room) as ds:
        truth = {f.name: f.gt_saliency for f in ds.iter_frames(fields=("gt_saliency",))}
        eval_names = list(ds.eval_split)
    frames = tmp_path / "frames"
    assert CliRunner().invoke(data_main, ["export", str(room), str(frames), "-q"]).exit_code == 0
    maps = tmp_path / "maps"
    _run_stand_in(frames, maps, truth, size=None, bits=8, colour=False)
    (maps / f"{eval_names[1]}.png").unlink()
    result = CliRunner().invoke(
        eval_main, ["saliency", str(room), "-m", f"dss={maps}", "-o", str(tmp_path / "r")]
    )
    assert result.exit_code == 1
    assert (
        f"method dss: no map for 1 of {len(eval_names)} eval frames (first: {eval_names[1]})"
        in result.output
    )
    square = tmp_path / "square"
    _run_stand_in(frames, square, truth, size=(256, 256), bits=8, colour=False)
    result = CliRunner().invoke(
        eval_main, ["saliency", str(room), "-m", f"dss={square}", "-o", str(tmp_path / "r")]
    )
    assert result.exit_code == 1
    assert (
        "map of 256x256 has another aspect ratio than the ground truth of 320x240" in result.output
    )
    assert result.output.count("\n") == 1  # one line, no traceback
