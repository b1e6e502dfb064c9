"""What goes into a conversion or an export and what comes out of it.

``rliac-data convert`` builds one :class:`ConvertOptions` from its flags, asks
the converter's ``probe(source, options)`` for a :class:`SourceInfo` (the
camera and names the :class:`~rliac_data.mcap.writer.DatasetWriter` needs
before the first frame), opens the writer with :meth:`SourceInfo.writer_kwargs`
and hands it to ``convert(source, writer, options)``, which returns a
:class:`ConversionSummary` that the command prints (see
:func:`rliac_data.converters.run.run_conversion`). ``rliac-data export``
returns an :class:`ExportSummary`.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.camera import Camera
from rliac_data.errors import ConversionError, DatasetError
from rliac_data.mcap.chunked import check_chunking
from rliac_data.schema import CHUNK_SIZE_BYTES


@dataclass(frozen=True)
class ConvertOptions:
    """What the user asked of a conversion.

    Attributes:
        profile: TOML profile naming topics, frames and intrinsics; None = the
            converter's default profile.
        every: keep one frame in ``every`` (1 = all).
        rate_hz: keep at most this many frames per second of source time
            (None = no limit); exclusive with ``every`` > 1.
        eval_split: frame names held out for evaluation; None = what the source
            carries (or none).
        estimate_poses: compute poses where the source has none (Washington v1).
        strict: fail on the first unreadable frame instead of skipping it.
        quiet: no progress bar.
        compression: chunk compression of the output, ``zstd`` (level 1), ``lz4`` or ``none``.
        chunk_size: bytes of messages per output chunk.
        register_depth: reproject depth recorded in another optical frame or
            with other intrinsics into the rgb camera (False = ``--no-register``:
            depth kept as recorded).
    """

    profile: Path | None = None
    every: int = 1
    rate_hz: float | None = None
    eval_split: tuple[str, ...] | None = None
    estimate_poses: bool = False
    strict: bool = False
    quiet: bool = False
    compression: str = "zstd"
    chunk_size: int = CHUNK_SIZE_BYTES
    register_depth: bool = True

    def __post_init__(self) -> None:
        try:
            check_chunking(self.compression, self.chunk_size)
        except DatasetError as err:
            raise ConversionError(str(err)) from err
        if self.every < 1:
            msg = f"Expected --every to be a positive integer, but got {self.every}"
            raise ConversionError(msg)
        if self.rate_hz is not None and self.rate_hz <= 0:
            msg = f"Expected --rate to be a positive frequency (Hz), but got {self.rate_hz}"
            raise ConversionError(msg)
        if self.rate_hz is not None and self.every > 1:
            msg = "Expected at most one of --every and --rate, but got both"
            raise ConversionError(msg)

    def subsampler(self) -> Subsampler:
        """A fresh :class:`Subsampler` applying ``every`` / ``rate_hz``."""
        return Subsampler(every=self.every, rate_hz=self.rate_hz)


def read_eval_split(path: Path) -> tuple[str, ...]:
    """Frame names of an eval-split file: one per line, ``#`` comments, blanks ignored."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        msg = f"Cannot read the eval split {path}: {err.strerror or err}"
        raise ConversionError(msg) from err
    names = [line.split("#", 1)[0].strip() for line in text.splitlines()]
    return tuple(n for n in names if n)


@dataclass(frozen=True, eq=False)
class SourceInfo:
    """What a converter found in a source before converting it.

    Attributes:
        dataset_name: name for the output metadata (e.g. the bag stem).
        camera: intrinsics of the rgb camera (px); depth is registered to it.
        source_format: ``source_format`` metadata value (``ensta-rosbag``, ...).
        converter: ``converter`` metadata value (e.g. ``rliac rosbag``).
        poses: ``measured``, ``estimated`` or ``none``.
        depth_metric: False when depth is normalised, not millimetres.
        base_to_camera: 4x4 ``T_base_link_camera`` (m), None = identity.
        segmentation_profile: segmentation profile suiting the data, or None.
        intrinsics: ``calibrated`` (the source's own) or ``assumed`` (defaults:
            square pixels, the Kinect 1 field of view).
        description: one line for ``--from auto`` ("ROS 1 bag, 4000 rgb frames").
    """

    dataset_name: str
    camera: Camera
    source_format: str
    converter: str
    poses: str = "measured"
    depth_metric: bool = True
    base_to_camera: np.ndarray | None = None
    segmentation_profile: str | None = None
    intrinsics: str = "calibrated"
    description: str = ""

    def writer_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of :class:`~rliac_data.mcap.writer.DatasetWriter` (all but path/force)."""
        return {
            "dataset_name": self.dataset_name,
            "camera": self.camera,
            "source_format": self.source_format,
            "converter": self.converter,
            "poses": self.poses,
            "depth_metric": self.depth_metric,
            "base_to_camera": self.base_to_camera,
            "segmentation_profile": self.segmentation_profile,
            "intrinsics": self.intrinsics,
        }


class Subsampler:
    """Decides, frame by frame in stamp order, which frames to keep.

    With ``every`` = N the 1st, (N+1)th, ... candidate frames are kept; with
    ``rate_hz`` a frame is kept when at least ``1 / rate_hz`` s of source time
    have passed since the last kept one.
    """

    def __init__(self, *, every: int = 1, rate_hz: float | None = None) -> None:
        self.every = every
        self.period_ns = None if rate_hz is None else round(1e9 / rate_hz)
        self._seen = 0
        self._last_kept_ns: int | None = None

    def keep(self, stamp_ns: int) -> bool:
        """Whether the next candidate frame, stamped ``stamp_ns`` (ns), is kept."""
        index = self._seen
        self._seen += 1
        if self.period_ns is not None:
            if self._last_kept_ns is not None and stamp_ns - self._last_kept_ns < self.period_ns:
                return False
            self._last_kept_ns = stamp_ns
            return True
        return index % self.every == 0


@dataclass(frozen=True)
class Skipped:
    """A source frame that was not written, and why.

    Attributes:
        name: frame name (or source file / stamp when no name exists yet).
        reason: short reason, shared by all frames skipped for the same cause
            (e.g. ``"unreadable rgb"``, ``"no depth within 20 ms"``).
        detail: what exactly went wrong for this frame.
    """

    name: str
    reason: str
    detail: str = ""


@dataclass(frozen=True)
class ConversionSummary:
    """What a conversion did.

    Attributes:
        source: the converted file or folder.
        source_format: ``--from`` name of the source (``ensta``, ``washington``, ...).
        frames_written: frames in the output.
        skipped: frames not written, with reasons (subsampled ones are not listed).
        subsampled: frames dropped by ``--every`` / ``--rate``.
        notes: other facts worth a line (e.g. ``"3 /map grids kept"``).
        duration_s: wall time of the conversion (s), set by the caller.
        output_bytes: size of the written file (bytes), set by the caller.
        recognised: what the converter took the source for, the first line
            (``recognised: RealSense (realsense-ros 4.x topics)``); "" = none.
    """

    source: Path
    source_format: str
    frames_written: int
    skipped: tuple[Skipped, ...] = ()
    subsampled: int = 0
    notes: tuple[str, ...] = field(default=())
    duration_s: float = 0.0
    output_bytes: int = 0
    recognised: str = ""

    def skipped_by_reason(self) -> dict[str, int]:
        """Number of skipped frames per reason, most frequent first."""
        return dict(Counter(s.reason for s in self.skipped).most_common())

    def timed(self, duration_s: float, output_bytes: int) -> ConversionSummary:
        """A copy with the wall time (s) and output size (bytes) filled in."""
        return replace(self, duration_s=duration_s, output_bytes=output_bytes)

    def lines(self, *, max_names: int = 5) -> list[str]:
        """Human-readable summary, one fact per line."""
        rate = self.frames_written / self.duration_s if self.duration_s > 0 else 0.0
        out = [self.recognised] if self.recognised else []
        out += [
            f"source: {self.source} ({self.source_format})",
            f"frames written: {self.frames_written}",
        ]
        if self.subsampled:
            out.append(f"frames subsampled away: {self.subsampled}")
        by_reason = self.skipped_by_reason()
        out.append(f"frames skipped: {len(self.skipped)}")
        for reason, count in by_reason.items():
            names = [s.name for s in self.skipped if s.reason == reason]
            shown = ", ".join(names[:max_names]) + (", ..." if len(names) > max_names else "")
            out.append(f"  {count} x {reason}: {shown}")
        out.extend(self.notes)
        if self.duration_s > 0:
            out.append(f"duration: {self.duration_s:.1f} s ({rate:.1f} frames/s)")
        if self.output_bytes:
            out.append(f"output size: {self.output_bytes / 2**20:.1f} MiB")
        return out


@dataclass(frozen=True)
class ExportSummary:
    """What an export (``rliac-data export``) wrote.

    Attributes:
        out: the output folder.
        format: ``--format`` name (``png``, ``rliac-folder``).
        frames: frames written.
        segmentation_masks: ``imgNNN_GT.png`` masks written (rliac-folder).
        regions: regions of ``input_region_map.dat`` (rliac-folder).
        not_kept: what the dataset holds that the format cannot (``"poses"``, ...).
    """

    out: Path
    format: str
    frames: int
    segmentation_masks: int = 0
    regions: int = 0
    not_kept: tuple[str, ...] = ()


__all__ = [
    "ConversionSummary",
    "ConvertOptions",
    "ExportSummary",
    "Skipped",
    "SourceInfo",
    "Subsampler",
    "read_eval_split",
]
