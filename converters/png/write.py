"""``rliac-data export --format png``: the RGB frames of a dataset as PNG files.

``OUT/<frame name>.png``, RGB, lossless, with a sub-folder wherever the frame
name holds ``/`` (``desk_1/desk_1_17.png``), for the saliency methods run
outside the toolkit (DSS, SalGAN, CAM); their maps come back as a folder of
``<frame name>.png``.
"""

from __future__ import annotations

from pathlib import Path

from rliac_data import schema
from rliac_data.converters._common import atomic_folder, left_out
from rliac_data.converters.options import ExportSummary
from rliac_data.errors import DatasetError
from rliac_data.files import write_png
from rliac_data.mcap.reader import Dataset
from rliac_data.progress import progress

FORMAT = "png"
#: Topics the format holds: the frame names (as paths) and the rgb images.
KEEPS = frozenset({schema.FRAME.name, schema.RGB.name})


def safe_relative(name: str) -> str:
    """``name`` as a relative path inside an output folder (no ``..``, not absolute).

    Raises:
        DatasetError: the name would leave the folder.
    """
    parts = name.split("/")
    if not name or name.startswith("/") or any(p in ("", ".", "..") for p in parts):
        msg = f"frame {name!r}: its name cannot be used as a path inside the output folder"
        raise DatasetError(msg)
    return name


def export(
    dataset: Dataset, out: Path, *, force: bool = False, quiet: bool = False
) -> ExportSummary:
    """Write the RGB frames of an open dataset into folder ``out`` (replaced atomically)."""
    frames = progress(
        dataset.iter_frames(("rgb",)), total=len(dataset), desc=f"export {FORMAT}", quiet=quiet
    )
    count = 0
    with atomic_folder(Path(out), force=force) as tmp:
        for frame in frames:
            write_png(tmp / f"{safe_relative(frame.name)}.png", frame.need("rgb"))
            count += 1
    lost = left_out(dataset, KEEPS)
    facts = [
        ("stamps", True),
        ("eval split", bool(dataset.eval_split)),
        ("regions", dataset.metadata(schema.REGIONS_METADATA_NAME) is not None),
    ]
    lost = (*lost, *(what for what, has in facts if has))
    return ExportSummary(Path(out), FORMAT, count, not_kept=lost)


__all__ = ["FORMAT", "KEEPS", "export", "safe_relative"]
