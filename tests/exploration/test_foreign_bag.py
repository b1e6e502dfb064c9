"""Exploration on a bag that rosbags wrote alone (its own Noetic types), converted bare.

Only the arrays come from the generator; the bag's messages, tf tree and map
are serialized by rosbags, so a misreading shared by our bag writer and our
converter cannot pass here. No side file, no region layout, no ground truth.
"""

from __future__ import annotations

import json
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from click.testing import CliRunner
from foreign.foreign_writers import rosbag_of_building

from rliac_data.converters.run import run_conversion
from rliac_data.mcap.reader import open_dataset
from rliac_data.schema import REGIONS_METADATA_NAME
from rliac_data.synth import generate
from rliac_eval.cli import main
from rliac_eval.exploration.environment import environment_from_dataset

pytestmark = pytest.mark.slow


def test_regions_and_every_strategy_on_a_bag_rosbags_wrote(tmp_path: Path) -> None:
    building = generate("short-corridor", frames=120, seed=0, size=(160, 120))
    rec = rosbag_of_building(tmp_path / "robot.bag", building)
    assert not list(tmp_path.glob("robot.bag.*"))  # nothing beside the bag
    dataset = tmp_path / "robot.mcap"
    run_conversion(rec.path, dataset, source_format="ensta", force=True)
    with open_dataset(dataset) as ds:
        assert ds.metadata(REGIONS_METADATA_NAME) is None
        assert ds.info.ground_truth == "" and not ds.eval_split and not ds.info.areas
        first = ds.read(0)
        np.testing.assert_allclose(first.pose_map_camera, rec.poses[0], atol=1e-6)
    env = environment_from_dataset([dataset])
    assert env.reference == "segmentation"
    assert nx.is_connected(env.graph) and env.n_regions >= 3
    assert all(len(frames) > 0 for frames in env.region_frames)  # the robot stood in each
    out = tmp_path / "explore"
    res = CliRunner().invoke(
        main,
        ["exploration", str(dataset), "-s", "rliac,uniform,random", "--out", str(out),
         "--runs", "1", "--steps", "8", "--learner", "sgd", "--samples-per-frame", "30",
         "--eval-pixels", "50", "-q"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert res.output.startswith("reference: segmentation (overall error of")
    results = json.loads((out / "report" / "exploration_results.json").read_text())
    assert {row["strategy"] for row in results["table"]} == {"rliac", "uniform", "random"}
    assert results["environment"]["eval_frames"] == round(len(rec.stamps_ns) / 10)
