from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rliac_data.converters import write_native
from rliac_data.errors import EvaluationError
from rliac_data.mcap.reader import open_dataset
from rliac_data.synth import generate
from rliac_eval.exploration.environment import (
    environment_from_dataset,
    environment_from_region_files,
    write_region_files,
)
from rliac_eval.exploration.render import render_regions


@pytest.fixture(scope="module")
def building_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("synth") / "short.mcap"
    building = generate("short-corridor", frames=60, seed=3, size=(64, 48))
    write_native("mcap", building, path, quiet=True)
    return path


def test_environment_from_the_generators_layout(building_file: Path) -> None:
    layout = generate("short-corridor", frames=60, seed=3, size=(64, 48)).regions
    assert layout is not None
    env = environment_from_dataset(building_file)
    ds = open_dataset(building_file)
    assert env.n_regions == len(layout.region_area)
    assert env.frame_names == tuple(ds.names)
    assert {env.frame_names[i] for i in env.eval_frames} == set(ds.eval_split)
    assert "corridor" in env.areas
    assert max(d for _, d in env.graph.degree) <= 4
    # frames keep the layout's regions (renumbered in id order) and their area
    ids = sorted(layout.region_area)
    for i, name in enumerate(env.frame_names):
        assert env.region_area[env.frame_region[i]] == layout.region_area[ids[env.frame_region[i]]]
        assert ids[env.frame_region[i]] == layout.frame_region[name]
    for u, v, d in env.graph.edges(data=True):
        assert d["weight"] == pytest.approx(
            np.hypot(*np.subtract(env.graph.nodes[u]["pos"], env.graph.nodes[v]["pos"]))
        )


def test_environment_built_from_depth_views(building_file: Path, tmp_path: Path) -> None:
    env = environment_from_dataset(building_file, use_layout=False, views="depth")
    assert env.labels is not None and env.grid is not None
    assert env.n_regions >= 2
    assert (env.labels[env.grid.data >= 50] == -1).all()  # regions only on free cells
    assert (env.frame_region >= 0).all()
    assert max(d for _, d in env.graph.degree) <= 4
    assert sorted(env.graph.nodes) == list(range(env.n_regions))
    render_regions(tmp_path / "regions.png", env.graph, grid=env.grid, labels=env.labels)
    assert (tmp_path / "regions.png").stat().st_size > 1000
    foot = environment_from_dataset(building_file, use_layout=False, views="footprint")
    assert foot.n_regions >= 2


def test_reference_region_files_round_trip(building_file: Path, tmp_path: Path) -> None:
    env = environment_from_dataset(building_file)
    write_region_files(env, tmp_path / "region_map.dat", tmp_path / "input_region_map.dat")
    text = (tmp_path / "region_map.dat").read_text().splitlines()
    assert len(text) == env.n_regions and text[0].startswith("0 = [")
    back = environment_from_region_files(
        "back",
        region_map=tmp_path / "region_map.dat",
        input_region_map=tmp_path / "input_region_map.dat",
    )
    assert back.n_regions == env.n_regions
    assert np.array_equal(back.table.next_state, env.table.next_state)
    assert np.allclose(back.table.cost_m[env.table.valid], env.table.cost_m[env.table.valid])
    assert [
        back.frame_region[back.frame_names.index(n)] for n in env.frame_names
    ] == env.frame_region.tolist()


def test_region_files_lay_out_centroids_as_the_converter_does(tmp_path: Path) -> None:
    # 0 -right 4 s-> 1 -up 0 s-> 2; region 3 stands alone. At 0.5 m/s: 2 m, then 1 m (a zero
    # cost counts as 1 m, so two regions never share a centroid).
    (tmp_path / "region_map.dat").write_text(
        "0 = [0,0,0,1,0],[0,0,0,4,0],[0];\n"
        "1 = [2,1,0,1,1],[0,0,4,0,0],[0];\n"
        "2 = [2,1,2,2,2],[0,0,0,0,0],[0];\n"
        "3 = [3,3,3,3,3],[0,0,0,0,0],[0];\n"
    )
    (tmp_path / "input_region_map.dat").write_text(
        "[image_data/img000.png] = 0\n[image_data/img001.png] = 2\n[image_data/img002.png] = 3\n"
    )
    env = environment_from_region_files(
        "ref",
        region_map=tmp_path / "region_map.dat",
        input_region_map=tmp_path / "input_region_map.dat",
        frame_area={"image_data/img001.png": "lab"},
        region_area={0: "corridor"},
    )
    assert env.centroids_m[:3].tolist() == [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0]]
    assert env.centroids_m[3, 0] >= 7.0  # beside the others
    assert env.table.cost_m[0].tolist() == [np.inf, np.inf, np.inf, 2.0]
    assert env.table.cost_m[1, 0] == 1.0
    # areas: the given one, else the frames' vote, else unknown
    assert env.region_area == ("corridor", "unknown", "lab", "unknown")
    assert env.frame_region.tolist() == [0, 2, 3]
    assert env.positions_m.tolist()[1] == [2.0, 1.0]  # a frame sits at its region centroid


def test_spread_holdout_is_one_seeded_frame_per_tenth_of_the_recording() -> None:
    from rliac_eval.exploration.environment import spread_holdout

    picked = spread_holdout(95, seed=3)
    assert picked == spread_holdout(95, seed=3) != spread_holdout(95, seed=4)
    assert len(picked) == round(0.1 * 95)
    blocks = np.array_split(np.arange(95), len(picked))  # consecutive blocks of 9-10 frames
    assert all(int(p) in b for p, b in zip(picked, blocks, strict=True))
    assert len(spread_holdout(3, seed=0)) == 1  # never every frame
    with pytest.raises(EvaluationError):
        spread_holdout(1, seed=0)


def test_a_dataset_without_split_or_truth_is_scored_against_its_segmentation(
    write_dataset,  # type: ignore[no-untyped-def]
) -> None:
    from rliac_data.mcap.writer import DatasetWriter
    from rliac_eval.exploration.environment import held_out

    path = write_dataset(30)
    with open_dataset(path) as ds:  # ground truth and a split: the dataset's
        assert held_out(ds, 0) == (tuple(ds.eval_split), "ground-truth")
        frames = list(ds.iter_frames(fields=("rgb", "depth_mm", "pose_map_camera")))
        camera = ds.camera
    bare = path.with_name("bare.mcap")
    with DatasetWriter(bare, dataset_name="bare", camera=camera) as w:
        for f in frames:
            w.write_frame(f)
    with open_dataset(bare) as ds:
        names, reference = held_out(ds, 5)
        assert reference == "segmentation" and len(names) == 3
        assert names == held_out(ds, 5)[0] and set(names) <= set(ds.names)
