"""The generator's empty rooms (issue 21 item 5's sweep): no salient pixel there, others kept."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rliac_data import open_dataset
from rliac_data.errors import DatasetError
from rliac_data.synth import generate
from rliac_eval.exploration.experiment import generated_dataset

ARGS = {"frames": 120, "size": (32, 24), "seed": 0}


def _salient_by_room(b) -> dict[int, int]:  # type: ignore[no-untyped-def]
    """Salient ground-truth pixels over every 4th frame of each table room's sequence."""
    out: dict[int, int] = {}
    for s in b.sequences:
        if s.spec.kind != "handheld":
            continue
        out[s.spec.room] = sum(
            int((s.view(i).frame.gt_saliency == 255).sum()) for i in range(0, len(s), 4)
        )
    return out


def test_the_chosen_rooms_lose_their_salient_ground_truth_and_the_others_keep_it() -> None:
    full = generate("long-corridor", **ARGS)
    half = generate("long-corridor", **ARGS, empty_share=0.5)
    rooms = sorted({o.room for o in full.objects if o.salient})
    assert full.empty_rooms == () and len(half.empty_rooms) == round(0.5 * len(rooms))
    before, after = _salient_by_room(full), _salient_by_room(half)
    for room in rooms:
        if room in half.empty_rooms:
            assert after[room] == 0, room  # no salient pixel in any frame of the room
        else:
            assert after[room] == before[room] > 0, room  # untouched
    assert not any(o.salient and o.room in half.empty_rooms for o in half.objects)
    # the plan, the trajectories and the regions are the same building's
    assert half.regions is not None and full.regions is not None
    assert half.frame_count == full.frame_count
    assert half.regions.frame_region == full.regions.frame_region


def test_the_rooms_follow_the_seed_and_the_share() -> None:
    a = generate("long-corridor", **ARGS, empty_share=0.25)
    b = generate("long-corridor", **ARGS, empty_share=0.25)
    assert a.empty_rooms == b.empty_rooms
    s = a.sequences[a.empty_rooms[0] - min(a.empty_rooms)]  # any sequence: same pixels
    assert np.array_equal(s.view(0).frame.rgb, b.sequences[s.number].view(0).frame.rgb)
    others = {generate("long-corridor", **{**ARGS, "seed": k}, empty_share=0.25).empty_rooms
              for k in range(1, 6)}  # fmt: skip
    assert len(others | {a.empty_rooms}) > 1  # another seed, other rooms
    assert len(generate("long-corridor", **ARGS, empty_share=0.75).empty_rooms) == 6


def test_a_share_outside_0_1_is_refused() -> None:
    with pytest.raises(DatasetError, match="between 0 and 1"):
        generate("long-corridor", **ARGS, empty_share=1.5)


def test_the_share_changes_the_generated_files_name_and_key(tmp_path: Path) -> None:
    kw = {"frames": 6, "size": (32, 24), "seed": 0, "quiet": True}
    plain = generated_dataset("room", tmp_path, **kw)
    empty = generated_dataset("room", tmp_path, **kw, empty_share=1.0)
    assert plain != empty and empty.name.endswith("-e100.mcap")
    key = {p: json.loads(p.with_name(p.name + ".key").read_text()) for p in (plain, empty)}
    assert "empty_share" not in key[plain]  # caches made before the option stay valid
    assert key[empty]["empty_share"] == 1.0 and key[empty] != key[plain]
    with open_dataset(empty) as ds, open_dataset(plain) as ref:
        salient = [
            int((f.gt_saliency == 255).sum()) for f in ds.iter_frames(fields=("gt_saliency",))
        ]
        kept = [int((f.gt_saliency == 255).sum()) for f in ref.iter_frames(fields=("gt_saliency",))]
    assert sum(salient) == 0 and sum(kept) > 0
