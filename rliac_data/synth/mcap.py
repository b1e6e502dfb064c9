"""A generated building in the unified schema: one MCAP file (``synth --format mcap``).

Written with :class:`~rliac_data.mcap.writer.DatasetWriter`: every frame (rgb,
depth, pose, ground-truth mask and boxes, area), the occupancy grid, the
static ``base_link -> camera`` transform, the eval split, the area names and,
for the buildings that have one, the region layout as the metadata record
``rliac.regions`` (``{"json": RegionLayout.to_json()}``), and the generator's
settings as ``rliac.synth`` (building, seed, style, generator version).
``<file name>.manifest.json`` beside the file holds the same ground truth
(:mod:`rliac_data.manifest`). The unified schema needs no converter,
so this writer is the generator's own; ``rliac_data.converters.WRITERS``
names it ``mcap``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rliac_data import __version__, schema
from rliac_data.errors import DatasetError
from rliac_data.manifest import NativeOutput, frame_record, manifest_path, write_manifest
from rliac_data.progress import progress

#: Metadata record of the generator's settings (building, seed, style, version).
SYNTH_METADATA_NAME = "rliac.synth"


def synth_metadata(building: Any) -> dict[str, str]:
    """The ``rliac.synth`` record: which building, seed, look and generator version made a file."""
    from rliac_data.synth.building import GENERATOR_VERSION

    return {
        "building": str(building.building),
        "seed": str(building.seed),
        "style": str(getattr(building, "style", "plain")),
        "generator_version": str(GENERATOR_VERSION),
    }


def write(
    building: Any, out: Path, *, force: bool = False, quiet: bool = False, **_: Any
) -> NativeOutput:
    """Write ``building`` as a unified-schema MCAP file ``out`` plus its manifest.

    Args:
        building: a generated building (``rliac_data.synth.generate``).
        out: the ``.mcap`` file.
        force: replace an existing file (and its manifest).
        quiet: no progress bar.

    Returns:
        The MCAP path; frame names and eval split are the generator's own.
    """
    from rliac_data.mcap.writer import DatasetWriter

    out = Path(out)
    if manifest_path(out).exists() and not force:
        msg = f"{manifest_path(out)} exists already; pass force=True (--force) to overwrite it"
        raise DatasetError(msg)
    records: list[dict[str, Any]] = []
    base_to_camera = np.asarray(building.base_to_camera, dtype=np.float64)
    with DatasetWriter(
        out,
        dataset_name=building.name,
        camera=building.camera,
        source_format="synthetic",
        converter="rliac synth",
        converter_version=__version__,
        poses="measured",
        base_to_camera=base_to_camera,
        segmentation_profile=str(building.profile) if building.profile else None,
        force=force,
    ) as writer:
        writer.write_static_tf(schema.BASE_FRAME, building.camera.frame_id, base_to_camera)
        writer.write_map(building.grid)
        writer.set_areas(building.areas)
        views = progress(building.views(), total=building.frame_count, desc="mcap", quiet=quiet)
        for view in views:
            writer.write_frame(view.frame)
            records.append(
                frame_record(
                    view.frame,
                    sequence=str(getattr(view.sequence, "name", view.sequence)),
                    index=view.index,
                    region=getattr(view, "region", None),
                )
            )
        writer.set_eval_split(building.eval_split or ())
        if building.regions is not None:
            writer.add_metadata(schema.REGIONS_METADATA_NAME, {"json": building.regions.to_json()})
        writer.add_metadata(SYNTH_METADATA_NAME, synth_metadata(building))
    return write_manifest(out, building, format_name="mcap", frames=records, force=True)


__all__ = ["SYNTH_METADATA_NAME", "synth_metadata", "write"]
