"""Pictures: regions and navigation graph over the grid, error curves, time allocation.

All figures use matplotlib's Agg backend (no display needed) and are written
as PNG files.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import networkx as nx
import numpy as np

from rliac_data.grid import OccupancyGrid
from rliac_eval.exploration.curves import Curve, time_allocation
from rliac_eval.exploration.simulator import StepRecord
from rliac_eval.plotting import pyplot
from rliac_eval.stats.seeds import t_half_width

#: Line style of each edge rule of :func:`~rliac_eval.exploration.navigation.navigation_graph`.
_EDGE_STYLE = {
    "border": ("-", "0.15"),
    "free space": ("--", "0.15"),
    "route": (":", "tab:blue"),
    "nearest": ("-", "tab:red"),
}


def render_regions(
    path: Path,
    graph: nx.Graph,
    *,
    grid: OccupancyGrid | None = None,
    labels: np.ndarray | None = None,
    unvisited: np.ndarray | None = None,
    region_area: Sequence[str] | None = None,
    title: str = "",
) -> None:
    """Draw regions (one colour each) and the navigation graph over the grid.

    The picture is cropped to the known part of the grid (with regions, the
    part they and the graph cover) and sized to its aspect. Edges are drawn
    by rule: shared border solid, free space dashed, route dotted blue,
    nearest-centroid fallback red.

    Args:
        path: output PNG.
        graph: navigation graph (node ``pos`` in m, map frame).
        grid: occupancy grid drawn underneath (walls dark grey, unknown light
            grey), or None.
        labels: HxW region index per grid cell (-1 none), or None.
        unvisited: HxW mask of cells seen but left out of the graph (never
            stood in), hatched, or None.
        region_area: area name per region, written under its index.
        title: figure title.
    """
    plt = pyplot()
    pos = {n: graph.nodes[n]["pos"] for n in graph.nodes}
    box = None  # x0, x1, y0, y1 (m)
    if grid is not None:
        res = grid.resolution_m
        shown = labels >= 0 if labels is not None else grid.data >= 0
        if unvisited is not None:
            shown = shown | unvisited
        rows, cols = np.nonzero(shown)
        if rows.size:
            x0 = grid.origin_x_m + cols.min() * res
            x1 = grid.origin_x_m + (cols.max() + 1) * res
            y0 = grid.origin_y_m + rows.min() * res
            y1 = grid.origin_y_m + (rows.max() + 1) * res
            box = (x0, x1, y0, y1)
    if pos:
        xy = np.array(list(pos.values()))
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        if box is None:
            box = (lo[0], hi[0], lo[1], hi[1])
        else:
            box = (min(box[0], lo[0]), max(box[1], hi[0]), min(box[2], lo[1]), max(box[3], hi[1]))
    if box is not None:
        pad = 0.03 * max(box[1] - box[0], box[3] - box[2], 1.0)
        box = (box[0] - pad, box[1] + pad, box[2] - pad, box[3] + pad)
        aspect = (box[3] - box[2]) / max(box[1] - box[0], 1e-9)
    else:
        aspect = 0.75
    width = 10.0 if len(pos) > 40 else 8.0
    fig, ax = plt.subplots(figsize=(width, min(max(width * aspect, 3.0), 14.0) + 0.8), dpi=110)
    if grid is not None:
        extent = (
            grid.origin_x_m,
            grid.origin_x_m + grid.width * grid.resolution_m,
            grid.origin_y_m,
            grid.origin_y_m + grid.height * grid.resolution_m,
        )
        base = np.full((*grid.data.shape, 3), 1.0)
        base[grid.data < 0] = 0.85
        base[grid.data >= 50] = 0.35
        if unvisited is not None:
            base[unvisited] = 0.7
        if labels is not None:
            cmap = plt.get_cmap("tab20")
            has = labels >= 0
            base[has] = np.asarray(cmap(labels[has] % 20))[:, :3] * 0.6 + 0.4
        ax.imshow(base, origin="lower", extent=extent, interpolation="nearest")
        if unvisited is not None and unvisited.any():
            ax.contourf(
                np.linspace(extent[0], extent[1], grid.width),
                np.linspace(extent[2], extent[3], grid.height),
                unvisited.astype(float),
                levels=[0.5, 1.5],
                colors="none",
                hatches=["////"],
            )
            ax.fill([], [], facecolor="0.7", hatch="////", label="seen, never stood in")
    rules = set()
    for u, v, data in graph.edges(data=True):
        rule = data.get("rule", "border")
        rules.add(rule)
        style, colour = _EDGE_STYLE.get(rule, ("-", "0.15"))
        (x0, y0), (x1, y1) = pos[u], pos[v]
        ax.plot([x0, x1], [y0, y1], style, color=colour, lw=1.2, zorder=2)
    for rule in sorted(rules):
        style, colour = _EDGE_STYLE.get(rule, ("-", "0.15"))
        ax.plot([], [], style, color=colour, lw=1.2, label=f"edge: {rule}")
    areas = sorted(set(region_area)) if region_area is not None else []
    colours = plt.get_cmap("tab10")
    marker = 11 if len(pos) <= 40 else 8
    for n, (x, y) in pos.items():
        face = "white"
        if region_area is not None and n < len(region_area):
            face = colours(areas.index(region_area[n]) % 10)
        ax.plot(x, y, "o", ms=marker, mfc=face, mec="0.1", zorder=3)
        ax.text(x, y, str(n), ha="center", va="center", fontsize=5 if marker < 11 else 6, zorder=4)
    for k, area in enumerate(areas):
        ax.plot([], [], "o", mfc=colours(k % 10), mec="0.1", label=area)
    if areas or rules:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    if box is not None:
        ax.set_xlim(box[0], box[1])
        ax.set_ylim(box[2], box[3])
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    counts = f"{graph.number_of_nodes()} regions, {graph.number_of_edges()} edges"
    ax.set_title(f"{title} ({counts})" if title else counts, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_error_curves(
    path: Path,
    curves: Mapping[str, Curve],
    *,
    title: str = "",
    ylabel: str = "overall error (mean 1 - F1)",
) -> None:
    """Mean overall error over time per strategy, with the 95 % t interval of the mean over runs."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 5), dpi=100)
    colours = plt.get_cmap("tab10")
    for k, (name, curve) in enumerate(curves.items()):
        c = colours(k % 10)
        label = f"{name} ({curve.runs.shape[0]} runs)"
        if curve.constant:
            ax.axhline(curve.mean[-1], color=c, ls="--", lw=1.5, label=label)
            continue
        m, n = curve.mean, curve.runs.shape[0]
        if n > 1:  # curve.std is numpy's population std (ddof=0)
            half = t_half_width(curve.std, n, ddof=0)
            ax.fill_between(curve.time_s, m - half, m + half, color=c, alpha=0.2, lw=0)
        ax.plot(curve.time_s, m, color=c, lw=2, label=label)
    ax.set_xlabel("simulated time (s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(title="band: 95% t interval of the mean over runs", title_fontsize=8)
    ax.set_title(title or "Error rate evolution")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_time_allocation(
    path: Path,
    runs: Mapping[str, Sequence[Sequence[StepRecord]]],
    areas: Sequence[str],
    *,
    window_s: float = 500.0,
    horizon_s: float | None = None,
) -> None:
    """Share of frames per area in sliding windows, one panel per strategy."""
    plt = pyplot()
    names = [n for n, rs in runs.items() if rs and any(r.region >= 0 for run in rs for r in run)]
    fig, axes = plt.subplots(
        len(names) or 1, 1, figsize=(9, 2.2 * max(len(names), 1)), dpi=100, squeeze=False
    )
    colours = plt.get_cmap("tab10")
    for ax, name in zip(axes[:, 0], names, strict=False):
        ends, share = time_allocation(runs[name], areas, window_s=window_s, horizon_s=horizon_s)
        for j, area in enumerate(areas):
            ax.plot(ends, 100 * share[:, j], color=colours(j % 10), lw=1.8, label=area)
        ax.set_ylabel("% frames")
        ax.set_ylim(0, 100)
        ax.set_title(f"{name}: sliding {window_s:g} s windows", fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("simulated time (s)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.tight_layout(rect=(0.0, 0.0, 0.8, 1.0))
    if handles:
        fig.legend(handles, labels, loc="center right", fontsize=7)
    fig.savefig(path)
    plt.close(fig)


__all__ = ["plot_error_curves", "plot_time_allocation", "render_regions"]
