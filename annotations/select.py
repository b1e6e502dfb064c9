"""Which frames to annotate: a seeded, stratified random selection.

The paper's authors labelled 100 randomly chosen images per dataset. A robot
stream at 5 Hz holds runs of near-identical frames, and a building has areas
of very different sizes, so the selection here is random but

- *stratified* by area (``/frame/area``) or by sequence (the frame name
  before its last ``/``): each stratum gets its share of the frames, in
  proportion to its size (largest remainders; a stratum that runs out gives
  its share to the others);
- *spread in time*: with ``min_gap_s`` no two selected frames of a sequence
  are closer than that (s, by stamp);
- *faithful to an existing eval split*: when the dataset already holds one,
  its frames are all selected (they stay held out) and only the remainder,
  if any, is drawn at random.

The same dataset, count, seed and options give the same frames.
"""

from __future__ import annotations

import bisect
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from rliac_data.errors import DatasetError
from rliac_data.segmentation import sequence_of

#: ``stratify`` values: ``auto`` is area where the dataset has areas, else sequence.
STRATIFY = ("auto", "area", "sequence", "none")


@dataclass(frozen=True)
class Selection:
    """The frames chosen for annotation.

    Attributes:
        names: frame names, in stamp order.
        record: how they were chosen (JSON-ready; stored in ``ANN.json``).
    """

    names: tuple[str, ...]
    record: Mapping[str, Any]

    def line(self) -> str:
        """One line for the CLI."""
        r = self.record
        kept = f", the dataset's eval split of {r['eval_split_kept']} kept" * bool(
            r["eval_split_kept"]
        )
        short = (
            f" (of {r['requested']} asked; no more frames fit --min-gap-s {r['min_gap_s']})"
            if r["short"]
            else ""
        )
        return (
            f"selected {len(self.names)} of {r['dataset_frames']} frames{short}, "
            f"stratified by {r['stratify']}, seed {r['seed']}{kept}"
        )


def _strata_of(dataset: Any, stratify: str) -> tuple[str, dict[str, str]]:
    """(stratify used, frame name -> stratum)."""
    names = dataset.names
    if stratify in ("auto", "area"):
        areas = {f.name: f.area for f in dataset.iter_frames(fields=("area",))}
        if any(a is not None for a in areas.values()):
            return "area", {n: areas.get(n) or "" for n in names}
        if stratify == "area":
            msg = (
                f"{dataset.info.files[0]}: --stratify area, but no frame has an area (/frame/area)"
            )
            raise DatasetError(msg)
        stratify = "sequence"
    if stratify == "sequence":
        return "sequence", {n: sequence_of(n) for n in names}
    if stratify == "none":
        return "none", dict.fromkeys(names, "")
    msg = f"Expected stratify in {STRATIFY}, but got {stratify!r}"
    raise DatasetError(msg)


def _shares(sizes: Mapping[str, int], count: int) -> dict[str, int]:
    """Frames per stratum: proportional to ``sizes``, largest remainders, capped by size."""
    shares = dict.fromkeys(sizes, 0)
    left = min(count, sum(sizes.values()))
    while left > 0:
        room = {k: sizes[k] - shares[k] for k in sizes if sizes[k] > shares[k]}
        total = sum(room.values())
        exact = {k: left * v / total for k, v in room.items()}
        floors = {k: min(room[k], int(v)) for k, v in exact.items()}
        given = sum(floors.values())
        order = sorted(room, key=lambda k: (-(exact[k] - floors[k]), k))
        for k in order[: left - given]:
            if floors[k] < room[k]:
                floors[k] += 1
        for k, v in floors.items():
            shares[k] += v
        if sum(floors.values()) == 0:
            break
        left -= sum(floors.values())
    return shares


class _Spacing:
    """Stamps taken per sequence, refusing one within ``gap_ns`` of another."""

    def __init__(self, gap_ns: int) -> None:
        self.gap_ns = gap_ns
        self._taken: dict[str, list[int]] = {}

    def fits(self, sequence: str, stamp: int) -> bool:
        if self.gap_ns <= 0:
            return True
        taken = self._taken.get(sequence, [])
        i = bisect.bisect_left(taken, stamp)
        near = taken[max(0, i - 1) : i + 1]
        return all(abs(stamp - t) >= self.gap_ns for t in near)

    def take(self, sequence: str, stamp: int) -> None:
        bisect.insort(self._taken.setdefault(sequence, []), stamp)


def select_frames(
    dataset: Any,
    count: int,
    *,
    seed: int = 0,
    stratify: str = "auto",
    min_gap_s: float = 0.0,
) -> Selection:
    """Choose ``count`` frames of ``dataset`` to annotate.

    Args:
        dataset: an open :class:`~rliac_data.mcap.reader.Dataset`.
        count: frames wanted (the paper: 100).
        seed: seed of the draw.
        stratify: ``area``, ``sequence``, ``none`` or ``auto`` (area when the
            dataset has areas, else sequence).
        min_gap_s: least time between two selected frames of one sequence (s).

    Raises:
        DatasetError: a count below 1, a negative gap, or ``area`` without areas.
    """
    if count < 1:
        msg = f"Expected at least 1 frame to select, but got {count}"
        raise DatasetError(msg)
    if min_gap_s < 0:
        msg = f"Expected --min-gap-s >= 0, but got {min_gap_s}"
        raise DatasetError(msg)
    used, stratum_of = _strata_of(dataset, stratify)
    spacing = _Spacing(round(min_gap_s * 1e9))
    chosen: list[str] = []
    split = [n for n in dataset.eval_split if n in dataset]
    for name in split:
        chosen.append(name)
        spacing.take(sequence_of(name), dataset.stamp_ns(name))
    rng = np.random.default_rng(seed)
    pool: dict[str, list[str]] = {}
    taken = set(chosen)
    for name in dataset.names:
        if name not in taken:
            pool.setdefault(stratum_of[name], []).append(name)
    wanted = max(0, count - len(chosen))
    strata_counts = dict.fromkeys(sorted(pool), 0)
    # A stratum whose frames do not fit the gap hands its share on: redo the
    # shares over what is left until nothing more can be taken.
    order = {k: [pool[k][i] for i in rng.permutation(len(pool[k]))] for k in sorted(pool)}
    cursor = dict.fromkeys(order, 0)
    while wanted > 0:
        sizes = {k: len(v) - cursor[k] for k, v in order.items() if len(v) > cursor[k]}
        if not sizes:
            break
        progress = 0
        for k, share in _shares(sizes, wanted).items():
            while share > 0 and cursor[k] < len(order[k]):
                name = order[k][cursor[k]]
                cursor[k] += 1
                seq, stamp = sequence_of(name), dataset.stamp_ns(name)
                if spacing.fits(seq, stamp):
                    spacing.take(seq, stamp)
                    chosen.append(name)
                    strata_counts[k] += 1
                    share -= 1
                    progress += 1
        wanted -= progress
        if progress == 0 and all(cursor[k] >= len(v) for k, v in order.items()):
            break
    names = tuple(sorted(chosen, key=lambda n: (dataset.stamp_ns(n), n)))
    record: dict[str, Any] = {
        "method": "stratified-random",
        "seed": int(seed),
        "requested": int(count),
        "stratify": used,
        "min_gap_s": float(min_gap_s),
        "eval_split_kept": len(split),
        "strata": {k: v for k, v in strata_counts.items() if v},
        "dataset_frames": len(dataset),
        "short": len(names) < min(count, len(dataset)),
    }
    if len(split) >= count:
        record["method"] = "eval-split"
    return Selection(names, record)


__all__ = ["STRATIFY", "Selection", "select_frames"]
