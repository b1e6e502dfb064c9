"""Sensor profiles of the bag converter: the TOML that names a recording's topics and frames.

``profile.toml`` (beside this module) is the base: the ENSTA robot's Kinect
on openni / freenect, the built-in profile ``openni``. Every other built-in
profile is a file of ``cameras/`` that sets what its driver publishes over
that base (see :data:`BUILTIN`); a user's file (``--profile my.toml``) is
read over the base too. :func:`recognise` picks a built-in from the topics
of a bag; :func:`load_profile` takes a built-in name or a file;
:func:`to_toml` writes a whole profile out, to start a custom one from.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from dataclasses import dataclass, fields
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path

from rliac_data.converters._common import ProfileKeys
from rliac_data.converters._common import load_profile as _load_profile
from rliac_data.errors import ConversionError


@dataclass(frozen=True)
class BagProfile:
    """Topic and frame names of a robot or camera driver, from a TOML profile.

    Attributes:
        title, description: what the summary calls it ("RealSense",
            "realsense-ros 4.x topics").
        name: dataset name ("" = the bag's stem).
        source_format: ``source_format`` metadata value.
        rgb, depth, camera_info, tf, tf_static, map, slam_pose: candidate
            topics, first one present wins.
        depth_camera_info: candidate topics of the depth camera's
            camera_info; empty = the one beside the depth topic.
        map_frame, base_frame: tf frame names of the map and of the robot base.
        camera_frame: rgb optical frame ("" = camera_info's / the images' frame_id).
        depth_frame: depth optical frame ("" = its camera_info's / the images' frame_id).
        float_scale_m: metres per unit of 32FC1 depth.
        uint16_scale_mm: millimetres per unit of 16UC1 depth.
        tolerance_ms: rgb/depth pairing tolerance (ms).
        tf_extrapolation_ms: how far (ms) a pose lookup may pass the tf samples.
        map_keep_every_s: keep one /map per this period (s), 0 = only the last.
        fx, fy, cx, cy: intrinsics (px) when the bag has no camera_info (0 = Kinect).
        depth_fx, depth_fy, depth_cx, depth_cy: depth camera intrinsics (px)
            when the bag has no depth camera_info (0 = none).
        depth_to_colour: ``T_colour_depth`` as (x, y, z, qx, qy, qz, qw) (m)
            when tf lacks it; empty = from tf.
    """

    title: str
    description: str
    name: str
    source_format: str
    rgb: tuple[str, ...]
    depth: tuple[str, ...]
    camera_info: tuple[str, ...]
    depth_camera_info: tuple[str, ...]
    tf: tuple[str, ...]
    tf_static: tuple[str, ...]
    map: tuple[str, ...]
    slam_pose: tuple[str, ...]
    map_frame: str
    base_frame: str
    camera_frame: str
    depth_frame: str
    float_scale_m: float
    uint16_scale_mm: float
    tolerance_ms: float
    tf_extrapolation_ms: float
    map_keep_every_s: float
    fx: float
    fy: float
    cx: float
    cy: float
    depth_fx: float
    depth_fy: float
    depth_cx: float
    depth_cy: float
    depth_to_colour: tuple[float, ...]

    @property
    def tolerance_ns(self) -> int:
        """Pairing tolerance (ns)."""
        return round(self.tolerance_ms * 1e6)

    @property
    def label(self) -> str:
        """``title (description)``, as the summary names the profile."""
        return f"{self.title} ({self.description})" if self.description else self.title


PROFILE_KEYS: ProfileKeys = {
    "profile": {"title": "title", "description": "description"},
    "dataset": {"name": "name", "source_format": "source_format"},
    "topics": {
        k: k
        for k in (
            "rgb",
            "depth",
            "camera_info",
            "depth_camera_info",
            "tf",
            "tf_static",
            "map",
            "slam_pose",
        )
    },
    "frames": {
        "map": "map_frame",
        "base": "base_frame",
        "camera": "camera_frame",
        "depth": "depth_frame",
    },
    "depth": {"float_scale_m": "float_scale_m", "uint16_scale_mm": "uint16_scale_mm"},
    "pairing": {"tolerance_ms": "tolerance_ms", "tf_extrapolation_ms": "tf_extrapolation_ms"},
    "map": {"keep_every_s": "map_keep_every_s"},
    "camera": {
        k: k
        for k in (
            "fx",
            "fy",
            "cx",
            "cy",
            "depth_fx",
            "depth_fy",
            "depth_cx",
            "depth_cy",
            "depth_to_colour",
        )
    },
}

#: Built-in profiles, in the order :func:`recognise` tries them (the base, openni, last).
BUILTIN = ("realsense", "azure-kinect", "orbbec", "oak-d", "zed", "kinect2", "openni")
#: The built-in profile that is ``profile.toml`` itself.
DEFAULT = "openni"


def builtin_names() -> tuple[str, ...]:
    """The built-in profile names, in :data:`BUILTIN` order (``--profile``'s help lists them)."""
    return BUILTIN


def _base() -> Traversable:
    return resources.files(__package__) / "profile.toml"


def _builtin_file(name: str) -> Traversable:
    if name == DEFAULT:
        return _base()
    return resources.files(__package__) / "cameras" / f"{name.replace('-', '_')}.toml"


def _unknown(name: str, *, file_hint: bool) -> ConversionError:
    msg = (
        f"Unknown profile {name!r}; built-in profiles: {', '.join(BUILTIN)} (list them with "
        "`rliac-data profiles`)"
    )
    if file_hint:
        msg += "; a profile file needs a path separator or a .toml suffix (./my_robot.toml)"
    return ConversionError(msg)


def builtin(name: str) -> BagProfile:
    """The built-in profile ``name`` (one of :data:`BUILTIN`).

    Raises:
        ConversionError: no built-in profile has that name.
    """
    if name not in BUILTIN:
        raise _unknown(name, file_hint=False)
    with resources.as_file(_builtin_file(name)) as path:
        return _load_profile(BagProfile, PROFILE_KEYS, _base(), None if name == DEFAULT else path)


def is_file_value(value: str) -> bool:
    """Whether ``--profile value`` names a file: it has a path separator or a ``.toml`` suffix."""
    return "/" in value or os.sep in value or value.endswith(".toml")


def profile_option(value: str) -> Path:
    """The ``--profile`` value as :class:`ConvertOptions` holds it: a name stays a bare name,
    a file value becomes an absolute path (``./realsense`` must stay a file, not the name)."""
    return Path(value).absolute() if is_file_value(value) else Path(value)


def load_profile(path: Path | str | None = None) -> BagProfile:
    """The profile ``path`` names: None = openni, a built-in name, or a TOML file over openni.

    A value with a path separator or a ``.toml`` suffix is a file; any other
    value is a built-in name. Keys a file does not set keep openni's values;
    unknown sections or keys are errors.

    Raises:
        ConversionError: an unknown name; a name that is also a file here (both
            are named); an unreadable file, unknown keys, values of the wrong type.
    """
    if path is None:
        return builtin(DEFAULT)
    value = str(path)
    if is_file_value(value):
        return _load_profile(BagProfile, PROFILE_KEYS, _base(), Path(value))
    if Path(value).exists():
        kind = f"the built-in profile {value!r}" if value in BUILTIN else "a profile name"
        msg = (
            f"--profile {value}: both {kind} and the file ./{value}; write "
            f"./{value} for the file"
            + (f" or rename the file for the built-in {value}" if value in BUILTIN else "")
        )
        raise ConversionError(msg)
    if value not in BUILTIN:
        raise _unknown(value, file_hint=True)
    return builtin(value)


def recognise(topics: Iterable[str]) -> tuple[str, BagProfile] | None:
    """The first built-in profile (in :data:`BUILTIN` order) whose rgb and depth topics the bag has.

    Args:
        topics: the topics of the bag (with messages).

    Returns:
        (name, profile), or None when no built-in profile fits.
    """
    present = set(topics)
    for name in BUILTIN:
        profile = builtin(name)
        if present.intersection(profile.rgb) and present.intersection(profile.depth):
            return name, profile
    return None


def _toml_value(value: object) -> str:
    if isinstance(value, tuple):
        if not value:
            return "[]"
        items = [_toml_value(v) for v in value]
        one_line = "[" + ", ".join(items) + "]"
        if len(one_line) <= 80:
            return one_line
        return "[\n" + "".join(f"    {item},\n" for item in items) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return json.dumps(value)  # a TOML basic string: JSON's escapes are TOML's


def to_toml(profile: BagProfile, *, header: str = "") -> str:
    """``profile`` as a TOML file that :func:`load_profile` reads back to an equal profile.

    Args:
        profile: the profile.
        header: comment lines put first (without ``#``).
    """
    values = {f.name: getattr(profile, f.name) for f in fields(profile)}
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    for section, table in PROFILE_KEYS.items():
        if lines:
            lines.append("")
        lines.append(f"[{section}]")
        lines.extend(f"{key} = {_toml_value(values[attr])}" for key, attr in table.items())
    return "\n".join(lines) + "\n"


__all__ = [
    "BUILTIN",
    "DEFAULT",
    "PROFILE_KEYS",
    "BagProfile",
    "builtin",
    "builtin_names",
    "is_file_value",
    "load_profile",
    "profile_option",
    "recognise",
    "to_toml",
]
