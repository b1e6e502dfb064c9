"""The navigation graph as arrays."""

from __future__ import annotations

import networkx as nx
import numpy as np

from rliac_eval.exploration.navigation import ActionTable, graph_from_edges


def test_action_table_matches_graph() -> None:
    g = graph_from_edges({0: (0, 0), 1: (3, 4), 2: (0, -2)}, [(0, 1, "right"), (0, 2, "down")])
    t = ActionTable.from_graph(g)
    assert t.next_state[0].tolist() == [-1, 2, -1, 1]
    assert t.next_state[1].tolist() == [-1, -1, 0, -1]
    assert np.isclose(t.cost_m[0, 3], 5.0) and np.isclose(t.cost_m[0, 1], 2.0)
    assert nx.is_connected(g)


def test_graph_rules_border_then_free_space_then_route_then_nearest() -> None:
    from rliac_data.grid import OccupancyGrid
    from rliac_eval.exploration.navigation import navigation_graph

    # 5 x 20 cells of 1 m, 5-cell protos in a row: regions 0 | 1 touch, 1 .. 2 are apart
    # across unseen free cells, 2 | 3 are split by a wall; 4 sits alone behind walls.
    data = np.zeros((5, 25), dtype=np.int8)
    data[:, 15] = 100
    data[:, 19:21] = 100
    grid = OccupancyGrid(data, 1.0)
    labels = np.full((5, 25), -1)
    labels[:, 0:5] = 0
    labels[:, 5:7] = 1
    labels[:, 12:15] = 2
    labels[:, 16:19] = 3
    labels[:, 22:] = 4
    paper = navigation_graph(labels, grid, 5)
    assert sorted(paper.edges) == [(0, 1)]  # the paper's rule alone: shared borders
    assert paper.edges[0, 1]["rule"] == "border" and paper.edges[0, 1]["border"] == 5
    g = navigation_graph(labels, grid, 5, free=(data == 0))
    assert sorted(g.edges) == [(0, 1), (1, 2)] and g.edges[1, 2]["rule"] == "free space"
    assert g.edges[1, 2]["moves"] == {1: "right", 2: "left"}
    # the camera went from 2 to 3 (and 1 to 0, already joined): a route edge
    routed = navigation_graph(labels, grid, 5, free=(data == 0), routes=[(0, 1), (2, 3)])
    assert routed.edges[2, 3]["rule"] == "route" and not routed.has_edge(3, 4)
    whole = navigation_graph(labels, grid, 5, free=(data == 0), routes=[(2, 3)], connect=True)
    assert nx.is_connected(whole) and whole.edges[3, 4]["rule"] == "nearest"
    for u, v, d in whole.edges(data=True):
        assert d["weight"] == np.hypot(*np.subtract(whole.nodes[u]["pos"], whole.nodes[v]["pos"]))
