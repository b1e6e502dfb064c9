"""Facts of the Washington RGB-D Scenes release shared by its converter and writers."""

from __future__ import annotations

#: The 8 scenes of the v1 release, in the release's order.
V1_SCENES: tuple[str, ...] = (
    "desk_1",
    "desk_2",
    "desk_3",
    "kitchen_small_1",
    "meeting_small_1",
    "table_1",
    "table_small_1",
    "table_small_2",
)

__all__ = ["V1_SCENES"]
