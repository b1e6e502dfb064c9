"""The real path: a building reaches the benchmark as a converted robot bag (no layout, no truth).

Every generated building is written as an ENSTA-style bag, converted, and its
regions and navigation graph are built from the map and the views alone
(PAPER.md 6), at two resolutions. The region counts are compared with the
generator's own layout; the ranges are those stated in docs/exploration.md.
"""

from __future__ import annotations

from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from rliac_data.mcap.reader import open_dataset
from rliac_data.schema import REGIONS_METADATA_NAME
from rliac_data.synth import generate
from rliac_eval.exploration.environment import Environment, environment_from_dataset
from rliac_eval.exploration.experiment import recorded_dataset
from rliac_eval.exploration.render import render_regions

pytestmark = pytest.mark.slow

FRAMES = 120
SIZES = ((160, 120), (240, 180))  # ray strides 1 and 2 px
#: Built regions / the generator's layout regions (docs/exploration.md). The layout cuts
#: each table room's handheld sequence into 5-6 sub-sequences (the paper's rule for the
#: RGB-D scenes, which have no map), where the map gives a 4.5 m room 1-4 proto-region
#: parts; the office layout is the same 5 m cut of the floor plan.
RATIO = {
    "room": (0.2, 0.8),
    "short-corridor": (0.2, 0.5),
    "long-corridor": (0.45, 0.9),
    "office": (0.85, 1.5),
}


@pytest.fixture(scope="module")
def recordings(
    tmp_path_factory: pytest.TempPathFactory,
) -> dict[tuple[str, int], tuple[Path, Path]]:
    """(building, width) -> (converted bag, ground-truth layer), made on first use."""
    folder = tmp_path_factory.mktemp("bags")

    class Made(dict[tuple[str, int], tuple[Path, Path]]):
        def __missing__(self, key: tuple[str, int]) -> tuple[Path, Path]:
            building, width = key
            size = next(s for s in SIZES if s[0] == width)
            made = recorded_dataset(building, folder, frames=FRAMES, size=size, seed=0, quiet=True)
            self[key] = made
            return made

    return Made()


def proto_of(env: Environment, region: int, proto_cells: int) -> set[tuple[int, int]]:
    assert env.labels is not None
    rows, cols = np.nonzero(env.labels == region)
    return set(zip((rows // proto_cells).tolist(), (cols // proto_cells).tolist(), strict=True))


@pytest.mark.parametrize("building", list(RATIO))
def test_regions_and_graph_from_the_map_and_views_of_a_converted_bag(
    building: str, recordings: dict[tuple[str, int], tuple[Path, Path]], tmp_path: Path
) -> None:
    layout = generate(building, frames=FRAMES, seed=0, size=SIZES[0]).regions
    assert layout is not None
    counts = []
    for width, _ in SIZES:
        base, truth = recordings[(building, width)]
        with open_dataset(base) as ds:  # what a robot bag holds: no regions, no truth
            assert ds.metadata(REGIONS_METADATA_NAME) is None
            assert ds.info.ground_truth == "" and not ds.eval_split and not ds.info.areas
        env = environment_from_dataset([base, truth])
        assert env.labels is not None and env.grid is not None and env.unvisited is not None
        assert env.reference == "ground-truth" and env.image_size == (width, width * 3 // 4)
        g = env.graph
        assert nx.is_connected(g)
        assert all(env.region_frames), "a region without a training frame"
        assert max(d for _, d in g.degree) <= 4 if g.number_of_edges() else env.n_regions == 1
        # every training frame lies in the region it was taken in (the one under its camera)
        cells = env.grid.world_to_cell(env.positions_m)
        for r, frames in enumerate(env.region_frames):
            for f in frames:
                row, col = cells[f]
                under = env.labels[row, col]
                assert under in (-1, r)
        # no cell of a region lies outside the known free floor; regions left out are not drawn
        assert not ((env.labels >= 0) & (env.grid.data >= 50)).any()
        assert not ((env.labels >= 0) & env.unvisited).any()
        # edges of the map rules join 4-adjacent proto-regions, or one (free space inside it)
        p = round(5.0 / env.grid.resolution_m)
        for u, v, d in g.edges(data=True):
            if d["rule"] in ("border", "free space"):
                (pu,), (pv,) = proto_of(env, u, p), proto_of(env, v, p)
                assert abs(pu[0] - pv[0]) + abs(pu[1] - pv[1]) <= 1
                assert pu != pv or d["rule"] == "free space"
        low, high = RATIO[building]
        assert low <= env.n_regions / len(layout.regions) <= high, (
            env.n_regions,
            len(layout.regions),
        )
        counts.append(env.n_regions)
        picture = tmp_path / f"regions-{width}.png"
        render_regions(
            picture, g, grid=env.grid, labels=env.labels, unvisited=env.unvisited,
            region_area=env.region_area, title=building,
        )  # fmt: skip
        assert picture.stat().st_size > 10_000
    # the ray stride scales with the image: the same regions at both resolutions
    assert abs(counts[0] - counts[1]) <= max(2, round(0.1 * counts[0])), counts


def test_every_strategy_runs_on_a_converted_bag_with_and_without_ground_truth(
    recordings: dict[tuple[str, int], tuple[Path, Path]], tmp_path: Path
) -> None:
    import json

    from click.testing import CliRunner

    from rliac_eval.cli import main
    from rliac_eval.results import load_results

    base, truth = recordings[("short-corridor", 160)]
    every = "rliac,iac,uniform,schmidhuber,random,offline"
    common = ["--runs", "1", "--steps", "8", "--learner", "sgd", "--samples-per-frame", "30"]
    common += ["--eval-pixels", "50", "-q"]
    alone = tmp_path / "alone"
    res = CliRunner().invoke(
        main, ["exploration", str(base), "-s", every, "--out", str(alone), *common]
    )
    assert res.exit_code == 0, res.output
    assert res.output.startswith("reference: segmentation (overall error of")
    results = json.loads((alone / "report" / "exploration_results.json").read_text())
    assert results["reference"] == "segmentation" and results["ground_truth"] == ""
    assert results["environment"]["eval_frames"] == round(FRAMES / 10)  # one a tenth
    assert {row["strategy"] for row in results["table"]} == set(every.split(","))
    shared = load_results(alone / "exploration-rliac.json")
    assert shared.provenance.parameters["reference"] == "segmentation"
    assert shared.provenance.ground_truth == ""
    # the same bag with its ground-truth layer: scored against it, areas known
    layered = tmp_path / "layered"
    args = [
        "exploration",
        str(base),
        "--ground-truth",
        str(truth),
        "-s",
        every,
        "--out",
        str(layered),
    ]
    res = CliRunner().invoke(main, [*args, *common])
    assert res.exit_code == 0, res.output
    assert res.output.startswith("reference: ground-truth") and "share_corridor" in res.output
    results = json.loads((layered / "report" / "exploration_results.json").read_text())
    assert results["reference"] == "ground-truth" and results["ground_truth"] == "layer"
    with open_dataset([base, truth]) as ds:
        assert results["environment"]["eval_frames"] == len(ds.eval_split)
        assert results["ground_truth_hash"] == ds.info.ground_truth_hash
