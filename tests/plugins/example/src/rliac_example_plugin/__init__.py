"""Example rliac plug-ins, one of each kind, declared as entry points in pyproject.toml.

None of them edits rliac: installed beside it, each shows in the CLI's
``--help`` and runs (``rliac-eval saliency -b center``, ``rliac-eval boxes
-p grid``, ``rliac-eval exploration -s greedy``, ``rliac-data annotations
export --format npz``, ``rliac-data convert --from npz-frames``).
"""

from __future__ import annotations

import dataclasses
import io
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rliac_data.annotations.formats import Codec, Exported, Imported
from rliac_data.files import atomic_write_bytes
from rliac_data.frame import Box, Frame
from rliac_eval.boxes.generators import ProposalGenerator, Proposals
from rliac_eval.exploration.strategies import Strategy
from rliac_eval.methods import SaliencyMethod


class CenterBias(SaliencyMethod):
    """A centre prior: saliency falls off as a Gaussian of the distance to the image centre.

    Args:
        sigma: standard deviation, as a fraction of the image diagonal.
    """

    fields = ("rgb",)

    def __init__(self, sigma: float = 0.25) -> None:
        self.sigma = sigma

    def predict(self, frame: Frame) -> np.ndarray:
        h, w = frame.need("rgb").shape[:2]
        y, x = np.mgrid[0:h, 0:w].astype(np.float32)
        r2 = ((x - (w - 1) / 2) ** 2 + (y - (h - 1) / 2) ** 2) / float(w * w + h * h)
        return np.exp(-r2 / (2 * self.sigma**2)).astype(np.float32)


@dataclass(frozen=True)
class GridBoxes(ProposalGenerator):
    """Boxes of a regular grid at three scales, nearest to the camera first (from the depth).

    Args:
        cells: grid cells along the shorter side at the finest scale.
    """

    cells: int = 6
    cacheable = False

    @property
    def fields(self) -> tuple[str, ...]:
        return ("depth_mm",)

    def propose(self, frame: Frame) -> Proposals:
        depth = frame.need("depth_mm").astype(np.float64)
        h, w = depth.shape
        boxes = []
        for k in (1, 2, 3):
            step = max(1, min(h, w) * k // self.cells)
            for y0 in range(0, h - step + 1, max(1, step // 2)):
                for x0 in range(0, w - step + 1, max(1, step // 2)):
                    boxes.append((x0, y0, x0 + step, y0 + step))
        xyxy = np.array(boxes, dtype=np.float64)
        near = np.array(
            [-_mean_valid(depth[int(b[1]) : int(b[3]), int(b[0]) : int(b[2])]) for b in xyxy]
        )
        order = np.argsort(-near, kind="stable")
        return Proposals(xyxy[order], near[order])


def _mean_valid(depth_mm: np.ndarray) -> float:
    valid = depth_mm[depth_mm > 0]
    return float(valid.mean()) if valid.size else float("inf")


class Greedy(Strategy):
    """Always to the neighbouring region of highest learning progress (ties: the first)."""

    def next_region(self, current: int, progress: np.ndarray) -> int:
        actions = np.flatnonzero(self.table.valid[current])
        if actions.size == 0:
            return current
        reached = self.table.next_state[current, actions]
        return int(reached[int(np.argmax(progress[reached]))])


# -- an annotation codec: every mask and box in one .npz file -------------------------


def _detect(path: Path) -> bool:
    if path.suffix != ".npz" or not path.is_file():
        return False
    with np.load(path) as data:
        return "rliac_index" in data.files


def _read(path: Path) -> list[Imported]:
    with np.load(path) as data:
        index = json.loads(str(data["rliac_index"]))
        out = []
        for k, item in enumerate(index["frames"]):
            mask = data[f"mask_{k}"]
            boxes = item["boxes"]
            found = None if boxes is None else tuple(Box(**b) for b in boxes)
            out.append(Imported(item["name"], mask.shape[1], mask.shape[0], mask, found, None))
    return out


def _write(frames: Sequence[Exported], dataset: str, out: Path) -> None:
    arrays = {f"mask_{k}": f.mask for k, f in enumerate(frames)}
    index = {
        "dataset": dataset,
        "frames": [
            {
                "name": f.name,
                "boxes": None if f.boxes is None else [dataclasses.asdict(b) for b in f.boxes],
            }
            for f in frames
        ],
    }
    buf = io.BytesIO()
    np.savez_compressed(buf, rliac_index=np.array(json.dumps(index)), **arrays)
    atomic_write_bytes(out, buf.getvalue())


NPZ_CODEC = Codec("npz", _detect, _read, _write, folder=False, suffix=".npz")
