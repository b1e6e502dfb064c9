"""The navigation graph (networkx) of the regions, and the same graph as arrays for planning.

Nodes are regions with their centroid ``pos`` (m, map frame); an edge joins
two regions with ``weight`` (centroid distance, m) and ``moves`` ({node:
direction from that node to the other}). Each node keeps at most one
neighbour per direction (:data:`rliac_data.regions.DIRECTIONS`), so at most 4.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import networkx as nx
import numpy as np

from rliac_data.errors import EvaluationError
from rliac_data.grid import OccupancyGrid
from rliac_data.regions import (
    DIRECTIONS,
    OPPOSITE,
    EdgeSet,
    cell_centroids,
    free_space_candidates,
    join_borders,
)


def navigation_graph(
    labels: np.ndarray,
    grid: OccupancyGrid,
    proto_cells: int,
    *,
    free: np.ndarray | None = None,
    routes: Iterable[tuple[int, int]] = (),
    connect: bool = False,
) -> nx.Graph:
    """Navigation graph of a region labelling (PAPER.md 6).

    Nodes are the regions at the mean of their cell centres. Edges are added
    greedily, each region keeping at most one neighbour per direction
    (:class:`rliac_data.regions.EdgeSet`), by these rules in turn (the edge's
    ``rule``):

    1. ``border``: regions of 4-adjacent proto-regions that share a border,
       longest border first (:func:`rliac_data.regions.join_borders`; the
       paper's rule, the only one when nothing else is given);
    2. ``free space`` (with ``free``): regions of 4-adjacent proto-regions
       joined through the grid's free cells between them, widest passage
       first (:func:`rliac_data.regions.free_space_candidates`);
    3. ``route``: pairs of ``routes`` (regions the robot went between
       directly), in the order given, when not yet in one component;
    4. ``nearest`` (with ``connect``): components still apart are joined by
       their closest centroids (:meth:`rliac_data.regions.EdgeSet.connect_all`).

    Args:
        labels: HxW int region id per cell, -1 where none.
        grid: the grid the labels lie on (for cell -> metre conversion).
        proto_cells: edge of a proto-region (cells).
        free: HxW mask of the grid's free cells, or None.
        routes: (a, b) region pairs travelled between, most travelled first.
        connect: join what is still apart (rule 4).

    Returns:
        An undirected graph; node attributes ``pos`` (x, y centroid in m, map
        frame) and ``cells`` (count); edge attributes ``weight`` (centroid
        distance, m), ``border`` (shared border or passage width, cells; 0
        for rules 3-4), ``rule`` and ``moves`` ({node: direction from that
        node to the other}).
    """
    g = nx.Graph()
    centroids, counts = cell_centroids(labels, grid)
    for rid in sorted(centroids):
        g.add_node(rid, pos=centroids[rid], cells=counts[rid])
    edges = EdgeSet(centroids)
    rule: dict[frozenset[int], tuple[str, int]] = {}
    for a, b, _, border in join_borders(edges, labels, proto_cells):
        rule[frozenset((a, b))] = ("border", border)
    if free is not None:
        for a, b, direction, width in free_space_candidates(labels, free, proto_cells):
            if edges.add(a, b, direction):
                rule[frozenset((a, b))] = ("free space", width)
    routes = list(routes)
    if routes:
        parts = nx.utils.UnionFind(centroids)
        for pair in rule:
            parts.union(*pair)
        for a, b in routes:
            if a in centroids and b in centroids and parts[a] != parts[b] and edges.add(a, b):
                parts.union(a, b)
                rule[frozenset((a, b))] = ("route", 0)
    if connect:
        edges.connect_all()
        for a, b, _ in edges.edges():
            rule.setdefault(frozenset((a, b)), ("nearest", 0))
    for u, v, direction in edges.edges():
        if u > v:
            continue
        name, border = rule[frozenset((u, v))]
        weight = float(np.hypot(*np.subtract(g.nodes[u]["pos"], g.nodes[v]["pos"])))
        g.add_edge(
            u,
            v,
            weight=weight,
            border=border,
            rule=name,
            moves={u: direction, v: OPPOSITE[direction]},
        )
    return g


def graph_from_edges(
    centroids_m: dict[int, tuple[float, float]],
    edges: tuple[tuple[int, int, str], ...] | list[tuple[int, int, str]],
) -> nx.Graph:
    """Navigation graph from a given layout (e.g. the generator's region layout).

    Args:
        centroids_m: region id -> (x, y) centroid (m, map frame).
        edges: (a, b, direction of b seen from a); direction in :data:`DIRECTIONS`.

    Returns:
        A graph with the attributes of :func:`navigation_graph`; ``weight`` is
        the centroid distance (m).
    """
    g = nx.Graph()
    for rid in sorted(centroids_m):
        x, y = centroids_m[rid]
        g.add_node(int(rid), pos=(float(x), float(y)), cells=0)
    for a, b, direction in edges:
        if direction not in OPPOSITE:
            msg = f"Expected an edge direction in {DIRECTIONS}, but got {direction!r} ({a}-{b})"
            raise EvaluationError(msg)
        if a not in g or b not in g:
            msg = f"Edge {a}-{b} names a region without a centroid"
            raise EvaluationError(msg)
        weight = float(np.hypot(*np.subtract(g.nodes[a]["pos"], g.nodes[b]["pos"])))
        g.add_edge(
            int(a), int(b), weight=weight, border=0, moves={a: direction, b: OPPOSITE[direction]}
        )
    check_degree(g)
    return g


def check_degree(g: nx.Graph) -> None:
    """Raise when a node has two neighbours in one direction (so more than 4)."""
    for node in g.nodes:
        seen = [g.edges[node, other]["moves"][node] for other in g.neighbors(node)]
        if len(seen) != len(set(seen)):
            msg = f"Region {node} has several neighbours in one direction: {sorted(seen)}"
            raise EvaluationError(msg)


@dataclass(frozen=True, eq=False)
class ActionTable:
    """The navigation graph as arrays for planning.

    Attributes:
        nodes: region id of each state index.
        next_state: NxA state index reached by each action, -1 where none
            (A = 4, columns in :data:`DIRECTIONS` order).
        cost_m: NxA travelled distance of each action (m), inf where none.
    """

    nodes: tuple[int, ...]
    next_state: np.ndarray
    cost_m: np.ndarray

    @classmethod
    def from_graph(cls, g: nx.Graph) -> ActionTable:
        """Arrays of ``g`` (nodes sorted by id)."""
        nodes = tuple(sorted(int(n) for n in g.nodes))
        index = {n: i for i, n in enumerate(nodes)}
        nxt = np.full((len(nodes), len(DIRECTIONS)), -1, dtype=np.int64)
        cost = np.full((len(nodes), len(DIRECTIONS)), np.inf)
        for u, v, data in g.edges(data=True):
            for a, b in ((u, v), (v, u)):
                col = DIRECTIONS.index(data["moves"][a])
                nxt[index[a], col] = index[b]
                cost[index[a], col] = data["weight"]
        return cls(nodes=nodes, next_state=nxt, cost_m=cost)

    @property
    def n_states(self) -> int:
        """Number of states (regions)."""
        return len(self.nodes)

    @property
    def valid(self) -> np.ndarray:
        """NxA boolean mask of the available actions."""
        return self.next_state >= 0


def graph_to_json(g: nx.Graph) -> dict[str, Any]:
    """A JSON-able form of a navigation graph."""
    return {
        "nodes": [[int(n), *map(float, g.nodes[n]["pos"])] for n in sorted(g.nodes)],
        "edges": [[int(u), int(v), d["moves"][u]] for u, v, d in sorted(g.edges(data=True))],
    }


def relabel_graph(g: nx.Graph) -> tuple[nx.Graph, dict[int, int]]:
    """The graph with nodes renumbered 0..N-1 in id order, and the old -> new map."""
    mapping = {old: new for new, old in enumerate(sorted(g.nodes))}
    inv = {new: old for old, new in mapping.items()}
    h = nx.relabel_nodes(g, mapping, copy=True)
    for u, v, d in h.edges(data=True):
        old = d["moves"]
        d["moves"] = {u: old[inv[u]], v: old[inv[v]]}
    return h, mapping


__all__ = [
    "ActionTable",
    "check_degree",
    "graph_from_edges",
    "graph_to_json",
    "navigation_graph",
    "relabel_graph",
]
