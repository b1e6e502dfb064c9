"""A tf buffer: static and dynamic transforms, chain lookup with interpolation.

rosbags has no tf2, so this is ours, once: transforms arrive as
``tf2_msgs/TFMessage`` (or the ROS 1 ``tf/tfMessage``, same wire format)
messages or as 4x4 matrices; :meth:`TfBuffer.lookup` walks the frame tree
from the source frame to the target frame and interpolates each dynamic edge
at the query stamp (translation linear, rotation SLERP via
:func:`rliac_data.geometry.interpolate`). Frame ids are compared without a
leading ``/`` (ROS 1 bags often write ``/map``).

Conventions as :mod:`rliac_data.geometry`: an edge ``parent -> child`` stores
``T_parent_child`` (``p_parent = T_parent_child @ p_child``), metres.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rliac_data.errors import ConversionError
from rliac_data.geometry import from_quaternion, interpolate, invert


class TfLookupError(ConversionError):
    """No transform between two frames at a stamp (unconnected or extrapolation)."""


def normalize_frame(frame_id: str) -> str:
    """``frame_id`` without the leading ``/`` of ROS 1 names."""
    return frame_id.lstrip("/")


def stamp_to_ns(stamp: Any) -> int:
    """Integer ns of a ``builtin_interfaces/Time`` (``sec``, ``nanosec``)."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def transform_msg_to_matrix(transform: Any) -> np.ndarray:
    """4x4 matrix of a ``geometry_msgs/Transform`` or ``Pose`` message (m)."""
    if hasattr(transform, "translation"):
        t, q = transform.translation, transform.rotation
    else:
        t, q = transform.position, transform.orientation
    return from_quaternion(np.array([t.x, t.y, t.z]), np.array([q.x, q.y, q.z, q.w]))


@dataclass
class _Edge:
    """Samples of one parent -> child transform, kept sorted by stamp."""

    parent: str
    static: bool
    stamps: list[int] = field(default_factory=list)
    matrices: list[np.ndarray] = field(default_factory=list)

    def add(self, stamp_ns: int, matrix: np.ndarray) -> None:
        if self.static:
            self.stamps, self.matrices = [stamp_ns], [matrix]
            return
        if not self.stamps or stamp_ns > self.stamps[-1]:
            self.stamps.append(stamp_ns)
            self.matrices.append(matrix)
            return
        i = bisect.bisect_left(self.stamps, stamp_ns)
        if i < len(self.stamps) and self.stamps[i] == stamp_ns:
            self.matrices[i] = matrix  # a republished sample replaces the old one
        else:
            self.stamps.insert(i, stamp_ns)
            self.matrices.insert(i, matrix)


class TfBuffer:
    """Transforms between named frames over time.

    Args:
        max_extrapolation_ns: a lookup up to this far (ns) before the first or
            after the last sample of a dynamic edge uses that end sample; past
            it the lookup fails (tf2 raises an extrapolation error there too).
    """

    def __init__(self, *, max_extrapolation_ns: int = 0) -> None:
        self.max_extrapolation_ns = max_extrapolation_ns
        self._edges: dict[str, _Edge] = {}  # child -> edge from its parent

    def __len__(self) -> int:
        """Number of edges (child frames) known."""
        return len(self._edges)

    @property
    def frames(self) -> set[str]:
        """Every frame id that appears in an edge."""
        return set(self._edges) | {e.parent for e in self._edges.values()}

    def add_transform(
        self, parent: str, child: str, stamp_ns: int, matrix: np.ndarray, *, static: bool = False
    ) -> None:
        """Record ``T_parent_child`` (4x4, m) at ``stamp_ns`` (ns).

        A static edge holds one transform valid at all times; a later static
        transform for the same child replaces it (as a latched ``/tf_static``).
        A child has one parent: a sample naming another parent replaces the edge.
        """
        parent, child = normalize_frame(parent), normalize_frame(child)
        if parent == child:
            msg = f"Expected a transform between two frames, but got {parent!r} -> itself"
            raise ConversionError(msg)
        edge = self._edges.get(child)
        if edge is None or edge.parent != parent or edge.static != static:
            edge = self._edges[child] = _Edge(parent, static)
        edge.add(int(stamp_ns), np.asarray(matrix, dtype=np.float64))

    def add_message(self, msg: Any, *, static: bool = False) -> int:
        """Record every ``TransformStamped`` of a ``TFMessage``; returns their count."""
        for ts in msg.transforms:
            self.add_transform(
                ts.header.frame_id,
                ts.child_frame_id,
                stamp_to_ns(ts.header.stamp),
                transform_msg_to_matrix(ts.transform),
                static=static,
            )
        return len(msg.transforms)

    def latest_stamp_ns(self) -> int | None:
        """The newest dynamic sample stamp (ns), None when there is none."""
        stamps = [e.stamps[-1] for e in self._edges.values() if not e.static and e.stamps]
        return max(stamps) if stamps else None

    def chain_latest_ns(self, target: str, source: str) -> int | None:
        """Newest stamp (ns) up to which ``target <- source`` can be looked up.

        The oldest "latest sample" over the dynamic edges of the chain; a
        chain of static edges only never expires (returns ``2**63 - 1``).
        None when the frames are not connected (yet).
        """
        target, source = normalize_frame(target), normalize_frame(source)
        up_s, up_t = self._path_to_root(source), self._path_to_root(target)
        common = next((f for f in up_s if f in set(up_t)), None)
        if common is None:
            return None
        chain = up_s[: up_s.index(common)] + up_t[: up_t.index(common)]
        latest = [self._edges[c].stamps[-1] for c in chain if not self._edges[c].static]
        return min(latest) if latest else 2**63 - 1

    def _path_to_root(self, frame: str) -> list[str]:
        path = [frame]
        while path[-1] in self._edges:
            nxt = self._edges[path[-1]].parent
            if nxt in path:
                msg = f"The tf tree has a loop through {nxt!r}"
                raise TfLookupError(msg)
            path.append(nxt)
        return path

    def _edge_at(self, child: str, stamp_ns: int) -> np.ndarray:
        edge = self._edges[child]
        if edge.static:
            return edge.matrices[0]
        stamps = edge.stamps
        lo, hi = stamps[0], stamps[-1]
        if stamp_ns < lo - self.max_extrapolation_ns or stamp_ns > hi + self.max_extrapolation_ns:
            msg = (
                f"No tf {edge.parent} -> {child} at {stamp_ns} ns: samples cover "
                f"[{lo}, {hi}] ns (lookup would extrapolate)"
            )
            raise TfLookupError(msg)
        q = min(max(stamp_ns, lo), hi)
        i = bisect.bisect_left(stamps, q)
        if stamps[i] == q:
            return edge.matrices[i]
        # Only the two bracketing samples matter: interpolate between them.
        pair = np.stack(edge.matrices[i - 1 : i + 1])
        return interpolate(np.array(stamps[i - 1 : i + 1]), pair, np.array([q]))[0]

    def can_transform(self, target: str, source: str) -> bool:
        """Whether ``target`` and ``source`` are connected in the frame tree."""
        target, source = normalize_frame(target), normalize_frame(source)
        up_t, up_s = self._path_to_root(target), self._path_to_root(source)
        return bool(set(up_t) & set(up_s))

    def lookup(self, target: str, source: str, stamp_ns: int) -> np.ndarray:
        """``T_target_source`` (4x4, m) at ``stamp_ns`` (ns).

        Raises:
            TfLookupError: the frames are not connected, or a dynamic edge on
                the chain has no samples around ``stamp_ns``.
        """
        target, source = normalize_frame(target), normalize_frame(source)
        up_s = self._path_to_root(source)
        up_t = self._path_to_root(target)
        common = next((f for f in up_s if f in set(up_t)), None)
        if common is None:
            known = ", ".join(sorted(self.frames)) or "none"
            msg = f"No tf chain from {source!r} to {target!r} (frames known: {known})"
            raise TfLookupError(msg)
        # T_common_source: compose edges from source up to common.
        t_common_source = np.eye(4)
        for child in up_s[: up_s.index(common)]:
            t_common_source = self._edge_at(child, stamp_ns) @ t_common_source
        t_common_target = np.eye(4)
        for child in up_t[: up_t.index(common)]:
            t_common_target = self._edge_at(child, stamp_ns) @ t_common_target
        return invert(t_common_target) @ t_common_source


__all__ = [
    "TfBuffer",
    "TfLookupError",
    "normalize_frame",
    "stamp_to_ns",
    "transform_msg_to_matrix",
]
