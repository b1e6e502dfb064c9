"""The ENSTA robot's ROS bags: the converter (``--from ensta``) and native writer.

:mod:`.read` converts ROS 1 bags and ROS 2 bag folders of a robot whose
topics ``profile.toml`` names (the default fits the ENSTA Pioneer with its
Kinect and hector_mapping); :mod:`.write` records a generated building as that
robot would have.
"""

from __future__ import annotations

from rliac_data.converters.ensta.read import convert, detect, load_profile, probe

__all__ = ["convert", "detect", "load_profile", "probe"]
