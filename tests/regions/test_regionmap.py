"""The reference region files (region_map.dat, input_region_map.dat) and layout <-> nodes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rliac_data.errors import DatasetError
from rliac_data.regions import (
    RegionNode,
    format_input_region_map,
    format_region_map,
    layout_from_nodes,
    nodes_from_layout,
    parse_input_region_map,
    parse_region_map,
    read_region_map,
)


def test_region_map_parses_a_hand_written_graph() -> None:
    text = (
        "0 = [0,0,0,1,0],[0,0,0,12.5,0],[0];\n"
        "\n"
        "  1 = [ 1 , 2 , 0 , 1 , 1 ] , [0, 3, 12.5, 0, 0] , [1] ;\n"
        "2 = [1,2,2,2,2],[3,0,0,0,0],[1]\n"
    )
    nodes = parse_region_map(text)
    assert list(nodes) == [0, 1, 2]
    assert nodes[1].neighbours == (1, 2, 0, 1, 1)
    assert nodes[1].costs == (0.0, 3.0, 12.5, 0.0, 0.0)
    assert nodes[1].model == 1
    assert nodes[1].neighbour("up") is None  # own index = no neighbour
    assert nodes[1].neighbour("down") == 2
    assert nodes[1].neighbour("left") == 0
    assert nodes[1].neighbour("stay") == 1
    assert nodes[0].cost("right") == 12.5


@pytest.mark.parametrize(
    ("text", "line", "what"),
    [
        ("0 = [0,0,0,0,0],[0,0,0,0,0],[0];\n1 = [1,1,1,1],[0,0,0,0,0],[0];\n", 2, "5 numbers"),
        ("0 = [0,0,0,0,0],[0,0,0,0,0];\n", 1, "expected 'n = "),
        ("\n\n0 = [0,0,0,0,0],[0,0,x,0,0],[0];\n", 3, "5 numbers"),
        ("0 = [0,0,0,0,0],[0,0,0,0,0],[0];\n0 = [0,0,0,0,0],[0,0,0,0,0],[0];\n", 2, "already"),
        ("0 = [0,0,0,3,0],[0,0,0,1,0],[0];\n", 1, "neighbour 3"),
    ],
)
def test_region_map_errors_name_the_file_and_line(text: str, line: int, what: str) -> None:
    with pytest.raises(DatasetError, match=rf"map\.dat, line {line}: .*{what}"):
        parse_region_map(text, source="region_map.dat")


def test_region_map_reads_from_disk_and_names_the_path(tmp_path: Path) -> None:
    path = tmp_path / "region_map.dat"
    path.write_text("0 = [0,0,0,0,0],[0,0,0,0,0],[0];\nbad line\n")
    with pytest.raises(DatasetError, match=rf"{path}, line 2"):
        read_region_map(path)
    with pytest.raises(DatasetError, match="no such file"):
        read_region_map(tmp_path / "missing.dat")


@st.composite
def graphs(draw: st.DrawFn) -> list[RegionNode]:
    n = draw(st.integers(1, 12))
    costs = st.floats(0, 1e4, allow_nan=False, allow_infinity=False)
    return [
        RegionNode(
            i,
            tuple(draw(st.integers(0, n - 1)) for _ in range(5)),  # type: ignore[arg-type]
            tuple(draw(costs) for _ in range(5)),  # type: ignore[arg-type]
            draw(st.integers(0, 9)),
        )
        for i in range(n)
    ]


@given(graphs())
def test_region_map_round_trips(nodes: list[RegionNode]) -> None:
    assert list(parse_region_map(format_region_map(nodes)).values()) == nodes


@given(
    st.dictionaries(
        st.from_regex(r"image_data/img[0-9]{3,4}\.png", fullmatch=True), st.integers(0, 500)
    )
)
def test_input_region_map_round_trips(regions: dict[str, int]) -> None:
    text = format_input_region_map(regions)
    assert parse_input_region_map(text) == regions


def test_input_region_map_parses_reference_lines_and_rejects_bad_ones() -> None:
    text = "[image_data/img000.png] = 0\n [image_data/img001.png]=3 \n\n"
    assert parse_input_region_map(text) == {"image_data/img000.png": 0, "image_data/img001.png": 3}
    with pytest.raises(DatasetError, match=r"input_region_map\.dat, line 2: expected"):
        parse_input_region_map("[image_data/img000.png] = 0\nimage_data/img001.png = 1\n")
    with pytest.raises(DatasetError, match=r"line 2: image 'a\.png' is listed twice"):
        parse_input_region_map("[a.png] = 0\n[a.png] = 1\n")


def test_layout_from_nodes_places_neighbours_by_cost() -> None:
    nodes = parse_region_map(
        "0 = [0,0,0,1,0],[0,0,0,4,0],[0];\n"
        "1 = [2,1,0,1,1],[2,0,4,0,0],[0];\n"
        "2 = [2,1,2,2,2],[0,2,0,0,0],[0];\n"
        "3 = [3,3,3,3,3],[0,0,0,0,0],[0];\n"
    )
    layout = layout_from_nodes(nodes.values(), {"a/a_0": 1})
    assert layout["centroids_m"]["0"] == [0.0, 0.0]
    assert layout["centroids_m"]["1"] == [2.0, 0.0]  # 4 s at 0.5 m/s to the right
    assert layout["centroids_m"]["2"] == [2.0, 1.0]
    assert layout["centroids_m"]["3"][0] >= 7.0  # an unconnected part, beside the others
    assert sorted(map(tuple, layout["edges"])) == [
        (0, 1, "right"),
        (1, 0, "left"),
        (1, 2, "up"),
        (2, 1, "down"),
    ]
    assert layout["region_area"]["3"] == "region_3"
    # Back to the graph: the same neighbours and costs.
    again = nodes_from_layout(layout)
    assert [n.neighbours for n in again] == [n.neighbours for n in nodes.values()]
    for a, b in zip(again, nodes.values(), strict=True):
        np.testing.assert_allclose(a.costs, b.costs)
