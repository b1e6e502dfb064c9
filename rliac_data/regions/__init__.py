"""Regions: where the robot learns, how regions connect, and the reference region files.

Modules: :mod:`.layout` (the ``RegionLayout`` record of the ``rliac.regions``
metadata and its JSON, directions, :class:`EdgeSet`), :mod:`.builder`
(regions of an occupancy grid cut into proto-regions, grown from views,
PAPER.md section 6) and :mod:`.regionmap` (the reference implementation's
``region_map.dat`` / ``input_region_map.dat`` and layout <-> nodes).
"""

from __future__ import annotations

from rliac_data.regions.builder import (
    FREE_THRESHOLD,
    RegionBuilder,
    footprint_cells,
    free_cells,
    visible_free_cells,
)
from rliac_data.regions.layout import (
    DIRECTIONS,
    OPPOSITE,
    EdgeSet,
    RegionLayout,
    centroids_of,
    grid_regions,
)
from rliac_data.regions.regionmap import (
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
    "FREE_THRESHOLD",
    "OPPOSITE",
    "SPEED_M_S",
    "EdgeSet",
    "RegionBuilder",
    "RegionLayout",
    "RegionNode",
    "centroids_of",
    "footprint_cells",
    "format_input_region_map",
    "format_region_map",
    "free_cells",
    "grid_regions",
    "layout_from_nodes",
    "nodes_from_layout",
    "parse_input_region_map",
    "parse_region_map",
    "read_input_region_map",
    "read_region_map",
    "region_ids",
    "visible_free_cells",
    "write_input_region_map",
    "write_region_map",
]
