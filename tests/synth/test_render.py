"""The sparse ray tracing the renderer uses agrees with one ray per pixel."""

from __future__ import annotations

import numpy as np
import pytest

from rliac_data.synth import generate


@pytest.mark.parametrize(("building", "size"), [("office", (320, 240)), ("room", (161, 121))])
def test_sparse_trace_matches_one_ray_per_pixel(building: str, size: tuple[int, int]) -> None:
    b = generate(building, frames=40, seed=4, size=size)
    r = b.renderer
    seq = b.sequences[0]
    for i in range(0, len(seq), 7):
        pose = seq.poses[i]
        r.sparse = True
        tri_s, z_s, _ = r.trace(pose)
        r.sparse = False
        tri_e, z_e, _ = r.trace(pose)
        # Same part (instance, class, material) nearly everywhere: only a
        # pixel on the edge between two triangles of one face may differ.
        part_s = b.geometry.tri_part[tri_s]
        part_e = b.geometry.tri_part[tri_e]
        assert (part_s != part_e).mean() < 1e-3
        same = tri_s == tri_e
        assert same.mean() > 0.999
        assert np.abs(z_s[same] - z_e[same]).max() < 1e-4
    r.sparse = True


# Share of pixels whose instance may differ. The lab look's clutter has parts thinner than
# 2 px at 120x90 (lamp poles 2.2 cm, bottle necks, 1.5 cm cables), which sparse tracing
# may miss between two samples: measured over 10 room frames, mean 0.09 %, worst 0.19 %
# (plain look: mean 0.006 %, worst 0.02 %).
TOLERANCE = {"plain": 1e-3, "lab": 3e-3}


@pytest.mark.parametrize("style", ["plain", "lab"])
def test_exact_and_sparse_renderings_give_the_same_ground_truth(style: str) -> None:
    b = generate("room", frames=10, seed=2, size=(120, 90), style=style)
    v = b.sequences[0].view(4)
    b.renderer.sparse = False
    e = b.sequences[0].view(4)
    b.renderer.sparse = True
    assert (v.instance_id != e.instance_id).mean() < TOLERANCE[style]
    assert (v.frame.gt_saliency != e.frame.gt_saliency).mean() < TOLERANCE[style]
    valid = (v.frame.depth_mm > 0) & (e.frame.depth_mm > 0)
    diff = np.abs(v.frame.depth_mm[valid].astype(int) - e.frame.depth_mm[valid])
    assert (diff > 1).mean() < 1e-3  # a quantisation step may flip on a rounding tie
