"""The rosbags typestore of the unified schema, with its extra message types.

The ROS 2 Humble typestore of rosbags lacks vision_msgs and foxglove_msgs;
their definitions (pinned versions, see ``msgdefs/README.md``) ship with the
package and are registered here once.
"""

from __future__ import annotations

import functools
from importlib import resources
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # rosbags loads on first use, so that `--help` stays fast
    from rosbags.typesys.store import Typestore


def _extra_types() -> dict[str, Any]:
    from rosbags.typesys import get_types_from_msg

    types: dict[str, Any] = {}
    root = resources.files("rliac_data.mcap") / "msgdefs"
    for package in ("vision_msgs", "foxglove_msgs"):
        for entry in sorted(root.joinpath(package).iterdir(), key=lambda e: e.name):
            if entry.name.endswith(".msg"):
                name = f"{package}/msg/{entry.name.removesuffix('.msg')}"
                types.update(get_types_from_msg(entry.read_text(encoding="utf-8"), name))
    return types


@functools.cache
def typestore() -> Typestore:
    """ROS 2 Humble typestore with vision_msgs and foxglove_msgs registered."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(_extra_types())
    return store


@functools.cache
def schema_text(msgtype: str) -> str:
    """Full ``ros2msg`` text of ``msgtype`` with its dependencies (80 ``=`` separators)."""
    text, _ = typestore().generate_msgdef(msgtype, ros_version=2)
    return text


@functools.cache
def type_hash(msgtype: str) -> str:
    """RIHS01 hash of ``msgtype`` (the channel's ``topic_type_hash``)."""
    return typestore().hash_rihs01(msgtype)


def serialize(message: object, msgtype: str) -> bytes:
    """CDR (little endian) bytes of ``message``."""
    return bytes(typestore().serialize_cdr(message, msgtype))


def deserialize(data: bytes | memoryview, msgtype: str) -> Any:
    """The message of type ``msgtype`` in CDR ``data``."""
    return typestore().deserialize_cdr(data, msgtype)


def message_class(msgtype: str) -> Any:
    """The rosbags dataclass of ``msgtype``, e.g. ``message_class('std_msgs/msg/String')``."""
    return typestore().types[msgtype]


__all__ = ["deserialize", "message_class", "schema_text", "serialize", "type_hash", "typestore"]
