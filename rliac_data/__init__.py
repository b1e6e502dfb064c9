"""rliac_data: the unified MCAP dataset of RL-IAC and its core API.

Typical use::

    from rliac_data import open_dataset
    ds = open_dataset("office.mcap")
    for frame in ds:
        frame.rgb, frame.depth_mm, frame.pose_map_camera
"""

from __future__ import annotations

from rliac_data.camera import Camera
from rliac_data.errors import (
    ConversionError,
    DamagedFileError,
    DatasetError,
    EvaluationError,
    RliacError,
    RliacWarning,
    SegmentationError,
)
from rliac_data.frame import Box, Frame
from rliac_data.grid import OccupancyGrid
from rliac_data.mcap.reader import Dataset, DatasetInfo, open_dataset
from rliac_data.mcap.writer import DatasetWriter
from rliac_data.version import __version__

__all__ = [
    "Box",
    "Camera",
    "ConversionError",
    "DamagedFileError",
    "Dataset",
    "DatasetError",
    "DatasetInfo",
    "DatasetWriter",
    "EvaluationError",
    "Frame",
    "OccupancyGrid",
    "RliacError",
    "RliacWarning",
    "SegmentationError",
    "__version__",
    "open_dataset",
]
