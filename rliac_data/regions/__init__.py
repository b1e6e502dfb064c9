"""Regions: where the robot learns, how regions connect, and the reference region files.

Modules: :mod:`.layout` (the :class:`RegionLayout` record of the
``rliac.regions`` metadata and its JSON, the directions, :class:`EdgeSet`),
:mod:`.builder` (regions of an occupancy grid cut into proto-regions and
split by walls, grown from views, joined across proto-region borders;
PAPER.md section 6) and :mod:`.regionmap` (the reference implementation's
``region_map.dat`` / ``input_region_map.dat``, layout <-> nodes). The
generator (``rliac_data.synth``), the rliac-folder format and the
exploration benchmark (``rliac_eval.exploration``) all take them from here.
"""

from __future__ import annotations

from rliac_data.regions.builder import (
    FREE_THRESHOLD,
    RAY_COLUMNS,
    RegionBuilder,
    border_candidates,
    cell_centroids,
    footprint_cells,
    free_cells,
    free_space_candidates,
    join_borders,
    ray_stride_px,
    regions_at,
    relabel,
    visible_free_cells,
)
from rliac_data.regions.layout import (
    DIRECTION_XY,
    DIRECTIONS,
    OPPOSITE,
    EdgeSet,
    RegionLayout,
    centroids_of,
)
from rliac_data.regions.regionmap import (
    MOVES,
    SPEED_M_S,
    RegionNode,
    format_input_region_map,
    format_region_map,
    layout_from_nodes,
    nodes_from_layout,
    parse_input_region_map,
    parse_region_map,
    read_input_region_map,
    read_region_map,
    region_ids,
    write_input_region_map,
    write_region_map,
)

__all__ = [
    "DIRECTIONS",
    "DIRECTION_XY",
    "FREE_THRESHOLD",
    "MOVES",
    "OPPOSITE",
    "RAY_COLUMNS",
    "SPEED_M_S",
    "EdgeSet",
    "RegionBuilder",
    "RegionLayout",
    "RegionNode",
    "border_candidates",
    "cell_centroids",
    "centroids_of",
    "footprint_cells",
    "format_input_region_map",
    "format_region_map",
    "free_cells",
    "free_space_candidates",
    "join_borders",
    "layout_from_nodes",
    "nodes_from_layout",
    "parse_input_region_map",
    "parse_region_map",
    "ray_stride_px",
    "read_input_region_map",
    "read_region_map",
    "region_ids",
    "regions_at",
    "relabel",
    "visible_free_cells",
    "write_input_region_map",
    "write_region_map",
]
