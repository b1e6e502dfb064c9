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
