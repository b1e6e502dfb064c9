"""Pairing of two message streams by nearest stamp within a tolerance.

A Kinect driver stamps rgb and depth separately, a few ms apart; a frame is
an rgb message plus the depth message nearest in stamp, if that is within
the tolerance. Pairing is one-to-one and greedy in rgb order: each rgb takes
the nearest depth not yet taken. :func:`pair_nearest` does it on whole stamp
arrays; :class:`StreamPairer` does the same while messages stream in (memory
bounded by the messages inside one tolerance window), for bag conversion.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np

L = TypeVar("L")
R = TypeVar("R")


@dataclass(frozen=True)
class PairingResult:
    """Index pairs of :func:`pair_nearest`.

    Attributes:
        pairs: (left index, right index) per matched left, in left order.
        unmatched_left: indices of lefts with no right within the tolerance.
        unmatched_right: indices of rights no left took.
    """

    pairs: tuple[tuple[int, int], ...]
    unmatched_left: tuple[int, ...]
    unmatched_right: tuple[int, ...]


def pair_nearest(
    left_ns: Sequence[int] | np.ndarray, right_ns: Sequence[int] | np.ndarray, tolerance_ns: int
) -> PairingResult:
    """Pair each left stamp with the nearest free right stamp within ``tolerance_ns``.

    Args:
        left_ns: stamps (ns) of the leading stream (rgb), non-decreasing.
        right_ns: stamps (ns) of the other stream (depth), non-decreasing.
        tolerance_ns: largest accepted ``|left - right|`` (ns).

    Returns:
        The pairs and the unmatched indices of both sides.
    """
    pairer: StreamPairer[int, int] = StreamPairer(tolerance_ns, keep_dropped=True)
    left = [int(s) for s in left_ns]
    right = [int(s) for s in right_ns]
    out: list[Pair[int, int]] = []
    i = j = 0
    # Merge the streams in stamp order, as a bag reader would deliver them.
    while i < len(left) or j < len(right):
        if j >= len(right) or (i < len(left) and left[i] <= right[j]):
            out += pairer.add_left(left[i], i)
            i += 1
        else:
            out += pairer.add_right(right[j], j)
            j += 1
    out += pairer.finish()
    return PairingResult(
        pairs=tuple((p.left, p.right) for p in out if p.right is not None),
        unmatched_left=tuple(p.left for p in out if p.right is None),
        unmatched_right=tuple(pairer.dropped_right),
    )


@dataclass(frozen=True)
class Pair(Generic[L, R]):
    """A left item and its right partner (None when unmatched).

    Attributes:
        left_ns, left: stamp (ns) and payload of the left message.
        right_ns, right: stamp (ns) and payload of the right one, or None.
    """

    left_ns: int
    left: L
    right_ns: int | None
    right: R | None


class StreamPairer(Generic[L, R]):
    """Streaming nearest-stamp pairing of a left (rgb) and a right (depth) stream.

    Feed messages in roughly stamp order with :meth:`add_left` /
    :meth:`add_right`; each returns the left messages now decided (every one,
    matched or not, in left order). :meth:`finish` decides the rest. A left
    at ``t`` is decided once a right later than ``t + tolerance`` has arrived.

    Args:
        tolerance_ns: largest accepted stamp difference (ns).
        slack_ns: how far (ns) a left may arrive behind the rights in the
            stream; older rights are dropped while no left waits, which bounds
            memory when one stream pauses.

    Attributes:
        unmatched_left: number of lefts that got no partner.
        unmatched_right: number of rights no left took.
        dropped_right: their payloads, in stamp order, only with ``keep_dropped``
            (a converter only counts them: payloads are images).
    """

    def __init__(
        self, tolerance_ns: int, *, slack_ns: int = 1_000_000_000, keep_dropped: bool = False
    ) -> None:
        self.tolerance_ns = int(tolerance_ns)
        self.slack_ns = int(slack_ns)
        self.keep_dropped = keep_dropped
        self.unmatched_right = 0
        self._left: deque[tuple[int, L]] = deque()
        self._right: deque[tuple[int, R]] = deque()
        self._latest_right_ns: int | None = None
        self.unmatched_left = 0
        self.dropped_right: list[R] = []

    def add_left(self, stamp_ns: int, item: L) -> list[Pair[L, R]]:
        """Queue a left message; returns the lefts decided now."""
        self._left.append((int(stamp_ns), item))
        return self._decide(final=False)

    def add_right(self, stamp_ns: int, item: R) -> list[Pair[L, R]]:
        """Queue a right message; returns the lefts decided now."""
        stamp_ns = int(stamp_ns)
        self._right.append((stamp_ns, item))
        if self._latest_right_ns is None or stamp_ns > self._latest_right_ns:
            self._latest_right_ns = stamp_ns
        if not self._left:
            # No left waits: keep only the rights a late-arriving left could still take.
            horizon = self._latest_right_ns - self.tolerance_ns - self.slack_ns
            while self._right and self._right[0][0] < horizon:
                self._drop(self._right.popleft()[1])
        return self._decide(final=False)

    def finish(self) -> list[Pair[L, R]]:
        """Decide every queued left; the untaken rights go to :attr:`dropped_right`."""
        out = self._decide(final=True)
        for _, item in self._right:
            self._drop(item)
        self._right.clear()
        return out

    def _drop(self, item: R) -> None:
        self.unmatched_right += 1
        if self.keep_dropped:
            self.dropped_right.append(item)

    def _decide(self, *, final: bool) -> list[Pair[L, R]]:
        out: list[Pair[L, R]] = []
        tol = self.tolerance_ns
        while self._left:
            t, item = self._left[0]
            if not final and (self._latest_right_ns is None or self._latest_right_ns <= t + tol):
                break
            # Rights too old for this left are too old for every later left.
            while self._right and self._right[0][0] < t - tol:
                self._drop(self._right.popleft()[1])
            best = None
            for k, (rt, _) in enumerate(self._right):
                if rt > t + tol:
                    continue
                if best is None or abs(rt - t) < abs(self._right[best][0] - t):
                    best = k
            self._left.popleft()
            if best is None:
                self.unmatched_left += 1
                out.append(Pair(t, item, None, None))
            else:
                rt, ritem = self._right[best]
                del self._right[best]
                out.append(Pair(t, item, rt, ritem))
        return out

    @property
    def pending(self) -> int:
        """Messages queued and not yet decided (both streams)."""
        return len(self._left) + len(self._right)


__all__ = ["Pair", "PairingResult", "StreamPairer", "pair_nearest"]
