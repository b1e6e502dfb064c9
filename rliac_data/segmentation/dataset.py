"""Segment every frame of a unified dataset into a layer file.

Frames are grouped into sequences by the part of their name before the last
``/`` (``desk_1/desk_1_17`` -> ``desk_1``); the plane is tracked within a
sequence, in stamp order. With several jobs the stamp-ordered frames are cut
into contiguous chunks at sequence boundaries, a long sequence into pieces of
about ``len / jobs`` frames; each chunk starts with a fresh plane detection.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from collections import Counter
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from rliac_data.mcap.reader import Dataset

from rliac_data import schema
from rliac_data.errors import SegmentationError
from rliac_data.frame import Box, Frame
from rliac_data.parallel import run_tasks
from rliac_data.progress import progress
from rliac_data.segmentation.params import PROFILES, SegmentationParams
from rliac_data.segmentation.sequence import SequenceSegmenter, sequence_of

#: Profile used when neither the caller nor the dataset names one.
DEFAULT_PROFILE = "floor"
#: Most frames of one chunk held in memory by a parallel job.
MAX_CHUNK_FRAMES = 200
#: Name of the metadata record of the layer that holds the parameters used.
METADATA_NAME = "rliac.segmentation"


@dataclass(frozen=True)
class SegmentationSummary:
    """What :func:`segment_dataset` did.

    Attributes:
        output: the layer file written.
        profile: parameter profile used.
        frames: frames segmented.
        chunks: contiguous chunks (each starts a fresh plane detection).
        candidates: candidates over all frames; kept: of which accepted.
        frames_without_plane: frames where no major plane was found.
        warnings: warning text -> number of frames that had it.
        seconds: wall time (s).
    """

    output: str
    profile: str
    frames: int
    chunks: int
    candidates: int
    kept: int
    frames_without_plane: int
    warnings: Mapping[str, int]
    seconds: float

    def as_dict(self) -> dict[str, object]:
        """JSON-ready dict."""
        out: dict[str, object] = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["warnings"] = dict(self.warnings)
        return out


@dataclass(frozen=True, eq=False)
class _Segmented:
    name: str
    stamp_ns: int
    mask: np.ndarray
    boxes: tuple[Box, ...]
    kept: int
    has_plane: bool
    warnings: tuple[str, ...]


def choose_profile(requested: str | None, hint: str) -> str:
    """``requested`` if given, else the dataset's hint if it names a profile, else floor."""
    if requested is not None:
        if requested not in PROFILES:
            msg = f"Expected a segmentation profile in {sorted(PROFILES)}, but got {requested!r}"
            raise SegmentationError(msg)
        return requested
    return hint if hint in PROFILES else DEFAULT_PROFILE


def plan_chunks(names: Sequence[str], jobs: int) -> list[list[str]]:
    """Contiguous chunks of stamp-ordered ``names``: sequences, long ones cut in pieces."""
    target = max(1, min(MAX_CHUNK_FRAMES, math.ceil(len(names) / max(1, jobs))))
    chunks: list[list[str]] = []
    for name in names:
        fresh = not chunks or sequence_of(chunks[-1][-1]) != sequence_of(name)
        if fresh or (jobs > 1 and len(chunks[-1]) >= target):
            chunks.append([])
        chunks[-1].append(name)
    return chunks


_FIELDS = ("depth_mm", "pose_map_camera")


def _segment_frames(
    frames: Iterator[Frame], seg: SequenceSegmenter, source: str
) -> Iterator[_Segmented]:
    """Segment frames in order, tracking the plane along each sequence."""
    for frame in frames:
        if frame.depth_mm is None or frame.depth_mm.ndim != 2:
            msg = f"{source}: frame {frame.name} has no depth image ({schema.DEPTH.name})"
            raise SegmentationError(msg)
        try:
            result = seg(frame)
        except SegmentationError as err:
            msg = f"{source}: frame {frame.name}: {err}"
            raise SegmentationError(msg) from err
        yield _Segmented(
            frame.name,
            frame.stamp_ns,
            result.mask,
            result.boxes,
            len(result.kept),
            result.plane_camera is not None,
            result.warnings,
        )


def _segment_chunk(
    paths: Sequence[str], names: Sequence[str], params: SegmentationParams
) -> list[_Segmented]:
    """Worker: segment the frames ``names`` (one contiguous chunk)."""
    from rliac_data.mcap.reader import open_dataset

    with open_dataset(list(paths)) as ds:
        seg = SequenceSegmenter(ds.camera, params)
        return list(_segment_frames(_frames_of(ds, names), seg, paths[0]))


def _frames_of(ds: Dataset, names: Sequence[str]) -> Iterator[Frame]:
    """The frames ``names`` (contiguous in stamp order), streamed; stops after the last."""
    wanted = set(names)
    left = len(wanted)
    for frame in ds.iter_frames(fields=_FIELDS, names=wanted):
        yield frame
        left -= 1
        if left == 0:
            return


def segment_dataset(
    source: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    output: str | os.PathLike[str],
    *,
    profile: str | None = None,
    params: SegmentationParams | None = None,
    support_planes: str | None = None,
    jobs: int = 1,
    scheduler: str | Any | None = None,
    force: bool = False,
    quiet: bool = False,
) -> SegmentationSummary:
    """Segment every frame of ``source`` and write the masks and SegBoxes as a layer.

    Args:
        source: the dataset file (or files) as :func:`rliac_data.mcap.reader.open_dataset` takes.
        output: the layer file to write (``.mcap``); ``open_dataset([source, output])``
            merges it with the source by frame name.
        profile: ``floor`` or ``tabletop``; default the dataset's hint, else floor.
        params: explicit parameters (override the profile's).
        support_planes: ``major`` (the paper's one tracked plane) or ``all``
            (objects above every support plane); default the parameters' own.
        jobs: worker processes; the frames are cut into ``jobs`` pieces at
            most 200 frames long (each starts a fresh plane detection).
        scheduler: a Dask scheduler address or client: the chunks run there.
        force: overwrite ``output``.
        quiet: no progress bar.

    Raises:
        SegmentationError: depth that is not metric, or an unknown profile.
    """
    from rliac_data.mcap.reader import open_dataset
    from rliac_data.mcap.writer import DatasetWriter

    start = time.perf_counter()
    sources = [os.fspath(source)] if isinstance(source, str | os.PathLike) else list(source)
    paths = [os.fspath(p) for p in sources]
    if jobs < 1:
        msg = f"Expected --jobs >= 1, but got {jobs}"
        raise SegmentationError(msg)
    with open_dataset(paths) as ds:
        ds.need_metric_depth("the depth segmentation", error=SegmentationError)
        chosen = choose_profile(profile, ds.info.segmentation_profile)
        used = params if params is not None else SegmentationParams.profile(chosen)
        if support_planes is not None:
            used = dataclasses.replace(used, support_planes=support_planes)
        chunks = plan_chunks(ds.names, jobs)
        counts: Counter[str] = Counter()
        frames = candidates = kept = no_plane = 0
        with DatasetWriter.layer(output, source=ds, layer_name="segmentation", force=force) as w:
            w.add_metadata(
                METADATA_NAME,
                {"profile": chosen, "params": json.dumps(dataclasses.asdict(used))},
            )
            bar = progress(
                _results(ds, paths, chunks, used, jobs, scheduler),
                total=len(ds),
                desc="segment",
                quiet=quiet,
            )
            for item in bar:
                w.write_layer(
                    item.name, item.stamp_ns, segmentation=item.mask, seg_boxes=item.boxes
                )
                frames += 1
                candidates += len(item.boxes)
                kept += item.kept
                no_plane += not item.has_plane
                counts.update(set(item.warnings))
    return SegmentationSummary(
        output=os.fspath(Path(output)),
        profile=chosen,
        frames=frames,
        chunks=len(chunks),
        candidates=candidates,
        kept=kept,
        frames_without_plane=no_plane,
        warnings=MappingProxyType(dict(sorted(counts.items()))),
        seconds=time.perf_counter() - start,
    )


@dataclass(frozen=True)
class _ChunkTask:
    paths: tuple[str, ...]
    names: tuple[str, ...]
    params: SegmentationParams


def _run_chunk(task: _ChunkTask) -> list[_Segmented]:
    return _segment_chunk(task.paths, task.names, task.params)


def _results(
    ds: Dataset,
    paths: Sequence[str],
    chunks: list[list[str]],
    params: SegmentationParams,
    jobs: int,
    scheduler: str | Any | None,
) -> Iterator[_Segmented]:
    if scheduler is None and (jobs == 1 or len(chunks) == 1):
        seg = SequenceSegmenter(ds.camera, params)
        yield from _segment_frames(ds.iter_frames(fields=_FIELDS), seg, paths[0])
        return
    # Chunks in order, a few in flight: the layer is written in stamp order
    # with bounded memory.
    tasks = (_ChunkTask(tuple(paths), tuple(chunk), params) for chunk in chunks)
    for results in run_tasks(
        _run_chunk, tasks, jobs=jobs, scheduler=scheduler, ordered=True, error=SegmentationError
    ):
        yield from results


__all__ = [
    "DEFAULT_PROFILE",
    "METADATA_NAME",
    "SegmentationSummary",
    "choose_profile",
    "plan_chunks",
    "segment_dataset",
]
