"""What ``rliac-eval boxes`` writes: results JSON, the detection-rate curve, a mosaic, a layer.

- ``boxes_<dataset>_<set>.json`` per set, in the shared results schema
  (``rliac-eval leaderboard`` ranks them by ``dr_100``);
- ``detection_rate.csv`` (long format: set, n, detection rate, frame-mean
  detection rate, recall at 0.7, average recall) and ``detection_rate.png``
  (the paper's figure: detection rate against the number of proposals);
- ``mosaic.png``: sample frames (rows) by set (columns), each with its top 5
  boxes (numbered, red to yellow by rank) over the ground truth (green);
- ``proposals.mcap``: a layer with ``/proposals/<set>`` (vision_msgs
  Detection2DArray, best first, the score in each detection's hypothesis,
  the rank in its id) and its Foxglove ``ImageAnnotations`` mirror, so
  Foxglove draws the boxes over the images.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.files import write_png
from rliac_data.frame import Box
from rliac_eval.boxes.generators import Proposals
from rliac_eval.boxes.job import HEADLINE_N, BoxRun, SetEvaluation
from rliac_eval.plotting import line_figure
from rliac_eval.results import results_filename

#: Boxes of each set drawn in the mosaic.
MOSAIC_BOXES = 5
#: Width of a mosaic tile (px); frames are scaled down to it.
TILE_WIDTH = 320
LAYER_FILE = "proposals.mcap"


def write_curve_csv(evaluations: Sequence[SetEvaluation], path: Path) -> Path:
    """Long-format CSV of every set's curves, one row per set and N."""
    import pandas as pd

    frames = []
    for ev in evaluations:
        s = ev.scores
        frames.append(
            pd.DataFrame(
                {
                    "set": ev.proposal_set.name,
                    "n": s.n,
                    "detection_rate": s.detection_rate,
                    "mean_frame_detection_rate": s.mean_frame_detection_rate,
                    "recall_0.7": s.recall,
                    "average_recall": s.average_recall,
                }
            )
        )
    pd.concat(frames, ignore_index=True).to_csv(path, index=False)
    return path


def plot_detection_rate(
    evaluations: Sequence[SetEvaluation], path: Path, *, title: str = ""
) -> Path:
    """Detection rate (IoU > 0.5) against N, one line per set, DR@100 in the legend (PNG)."""
    ranked = sorted(evaluations, key=lambda e: -e.scores.at(HEADLINE_N))
    lines = [
        (
            e.scores.n,
            e.scores.detection_rate,
            f"{e.proposal_set.name} ({e.scores.at(HEADLINE_N):.3f})",
        )
        for e in ranked
    ]
    top = max(len(e.scores.n) for e in evaluations)
    return line_figure(
        path,
        lines,
        xlabel="Number of proposals",
        ylabel="Detection rate (IoU > 0.5)",
        legend_title="set (DR@100)",
        title=title,
        xlim=(1, top),
        size_in=(5.0, 4.0),
        log_x=top > HEADLINE_N,
    )


def sample_frames(run: BoxRun, count: int) -> list[str]:
    """Up to ``count`` scored frames, evenly spaced over the split."""
    scored = [n for n in run.names if n in run.kept]
    if count <= 0 or not scored:
        return []
    picks = np.linspace(0, len(scored) - 1, min(count, len(scored))).round().astype(int)
    return [scored[i] for i in dict.fromkeys(picks.tolist())]


def _rank_colour(rank: int) -> tuple[int, int, int]:
    """BGR from red (rank 0) to yellow (rank MOSAIC_BOXES - 1)."""
    g = round(220 * rank / max(1, MOSAIC_BOXES - 1))
    return (0, g, 255)


def _tile(rgb: np.ndarray, gt: Sequence[Box], boxes: Proposals | None) -> np.ndarray:
    import cv2

    scale = min(1.0, TILE_WIDTH / rgb.shape[1])
    tile = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    if scale < 1.0:
        tile = cv2.resize(tile, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)

    def corners(b: Sequence[float]) -> tuple[tuple[int, int], tuple[int, int]]:
        x0, y0, x1, y1 = (round(float(v) * scale) for v in b)
        return (x0, y0), (max(x0, x1 - 1), max(y0, y1 - 1))

    for box in gt:
        p, q = corners(box.as_xyxy())
        cv2.rectangle(tile, p, q, (60, 220, 60), 1)
    if boxes is not None:
        for rank in reversed(range(min(MOSAIC_BOXES, len(boxes)))):
            p, q = corners(boxes.boxes[rank])
            colour = _rank_colour(rank)
            cv2.rectangle(tile, p, q, colour, 2)
            cv2.putText(tile, str(rank + 1), (p[0] + 2, p[1] + 12), 0, 0.4, colour, 1)
    return tile


def _label(text: str, width: int, height: int = 22) -> np.ndarray:
    import cv2

    bar = np.full((height, width, 3), 255, np.uint8)
    cv2.putText(bar, text[: max(1, width // 7)], (4, height - 7), 0, 0.45, (0, 0, 0), 1)
    return bar


def write_mosaic(run: BoxRun, path: Path, *, frames: int = 4) -> Path | None:
    """Sample frames by set with the top boxes of each (PNG); None when nothing was kept."""

    from rliac_data.mcap.reader import open_dataset

    names = sample_frames(run, frames)
    if not names:
        return None
    sets = [e.proposal_set.name for e in run.evaluations]
    rows = []
    with open_dataset(list(run.dataset_paths)) as ds:
        for name in names:
            frame = ds.read(name, ("rgb", "gt_boxes"))
            rgb = frame.need("rgb")
            tiles = [_tile(rgb, frame.gt_boxes or (), run.kept[name].get(s)) for s in sets]
            row = np.hstack(
                [t for tile in tiles for t in (tile, np.full((tile.shape[0], 4, 3), 255, np.uint8))]
            )
            rows.append(np.vstack([row, _label(name, row.shape[1])]))
    width = rows[0].shape[1]
    tile_w = (width - 4 * len(sets)) // len(sets)
    header = np.hstack([_label(s, tile_w + 4) for s in sets])
    image = np.vstack([header[:, :width], *rows])
    write_png(path, np.ascontiguousarray(image[:, :, ::-1]))  # drawn in BGR, written as RGB
    return path


def proposal_boxes(proposals: Proposals) -> list[Box]:
    """Boxes of ``proposals`` for the layer: best first, score 0 where the generator gives none."""
    scores = proposals.scores if proposals.scores is not None else np.zeros(len(proposals))
    labels = proposals.labels or ("",) * len(proposals)
    return [
        Box(
            float(b[0]),
            float(b[1]),
            float(b[2]),
            float(b[3]),
            label=labels[k],
            score=float(scores[k]),
            instance=str(k + 1),
        )
        for k, b in enumerate(proposals.boxes)
    ]


def write_layer(run: BoxRun, path: Path) -> Path | None:
    """The kept boxes of every set as a proposals layer (``/proposals/<set>`` + annotations)."""
    from rliac_data.mcap.reader import open_dataset
    from rliac_data.mcap.writer import DatasetWriter

    names = [n for n in run.names if n in run.kept]
    if not names:
        return None
    topics = {e.proposal_set.name: e.proposal_set.topic for e in run.evaluations}
    with (
        open_dataset(list(run.dataset_paths)) as ds,
        DatasetWriter.layer(path, source=ds, layer_name="proposals", force=True) as w,
    ):
        for name in names:
            kept = run.kept[name]
            w.write_layer(
                name,
                ds.stamp_ns(name),
                boxes={topics[s]: proposal_boxes(p) for s, p in kept.items()},
            )
    return path


def write_outputs(
    run: BoxRun, out_dir: Path, *, mosaic_frames: int = 4, layer: bool = True
) -> list[Path]:
    """Results JSON per set, the curve CSV and PNG, the mosaic and the layer in ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    evaluations = run.evaluations
    written = [ev.results.save(out_dir / results_filename(ev.results)) for ev in evaluations]
    written.append(write_curve_csv(evaluations, out_dir / "detection_rate.csv"))
    written.append(
        plot_detection_rate(evaluations, out_dir / "detection_rate.png", title=run.dataset_name)
    )
    mosaic = write_mosaic(run, out_dir / "mosaic.png", frames=mosaic_frames)
    if mosaic is not None:
        written.append(mosaic)
    if layer:
        made = write_layer(run, out_dir / LAYER_FILE)
        if made is not None:
            written.append(made)
    return written


def summary_table(run: BoxRun) -> Any:
    """pandas DataFrame of the headline figures (from the results), in the order of the sets."""
    import pandas as pd

    columns = {
        "dr_10": "DR@10",
        "dr_100": "DR@100",
        "dr_auc": "AUC",
        "recall_0.7": "R@0.7",
        "average_recall": "AR",
        "mean_proposals": "proposals",
        "frames_used": "frames",
        "frames_missing": "missing",
    }
    rows = [
        {"set": ev.proposal_set.name, **{v: ev.results.metrics[k] for k, v in columns.items()}}
        for ev in run.evaluations
    ]
    return pd.DataFrame(rows)


__all__ = [
    "LAYER_FILE",
    "MOSAIC_BOXES",
    "plot_detection_rate",
    "proposal_boxes",
    "sample_frames",
    "summary_table",
    "write_curve_csv",
    "write_layer",
    "write_mosaic",
    "write_outputs",
]
