"""Region layouts: the record, its JSON and the one-neighbour-per-direction edge set."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rliac_data.errors import DatasetError
from rliac_data.regions import DIRECTION_XY, DIRECTIONS, OPPOSITE, EdgeSet, RegionLayout


def test_directions_are_opposite_unit_steps() -> None:
    assert set(DIRECTIONS) == set(OPPOSITE) == set(DIRECTION_XY)
    for d in DIRECTIONS:
        assert OPPOSITE[OPPOSITE[d]] == d
        assert np.add(DIRECTION_XY[d], DIRECTION_XY[OPPOSITE[d]]).tolist() == [0.0, 0.0]
    assert DIRECTION_XY["up"] == (0.0, 1.0) and DIRECTION_XY["right"] == (1.0, 0.0)


@settings(max_examples=30)
@given(st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50)), min_size=2, max_size=25))
def test_edge_sets_keep_one_neighbour_per_direction_and_connect(points: list) -> None:
    centroids = {i: p for i, p in enumerate(points)}
    edges = EdgeSet(centroids)
    for a in range(len(points) - 1):
        if a % 3:  # leave gaps: several components for connect_all to join
            edges.add(a, a + 1)
    edges.connect_all()
    layout = RegionLayout({}, {i: "x" for i in centroids}, edges.edges(), centroids)
    for r in layout.regions:
        nb = layout.neighbours(r)
        assert len(nb) <= 4
        assert len(set(nb.values())) == len(nb)
    assert len(edges.components()) == 1
    again = RegionLayout.from_json(layout.to_json())
    assert again.edges == layout.edges
    assert np.allclose(
        [again.centroids_m[k] for k in sorted(centroids)],
        [layout.centroids_m[k] for k in sorted(centroids)],
    )


def test_layout_dict_takes_string_ids_and_an_absent_area() -> None:
    raw = {
        "frame_region": {"a/a_0": "3", "a/a_1": 4},
        "edges": [["3", "4", "right"], [4, 3, "left"]],
        "centroids_m": {"3": [0, 0], "4": [5.5, 0]},
    }
    layout = RegionLayout.from_dict(raw)
    assert layout.frame_region == {"a/a_0": 3, "a/a_1": 4}
    assert layout.region_area == {}
    assert layout.edges == ((3, 4, "right"), (4, 3, "left"))
    assert layout.centroids_m == {3: (0.0, 0.0), 4: (5.5, 0.0)}
    assert RegionLayout.from_json(layout.to_json()).to_dict() == layout.to_dict()


@pytest.mark.parametrize(
    ("text", "what"),
    [
        ("{not json", "expected a JSON region layout"),
        ("[1, 2]", "expected a JSON object"),
        ('{"frame_region": {}, "edges": []}', "lacks or mangles 'centroids_m'"),
        ('{"frame_region": {}, "edges": [[1, 2]], "centroids_m": {}}', "lacks or mangles"),
    ],
)
def test_bad_layout_json_names_the_source(text: str, what: str) -> None:
    with pytest.raises(DatasetError, match=f"^office.mcap: .*{what}"):
        RegionLayout.from_json(text, source="office.mcap")
