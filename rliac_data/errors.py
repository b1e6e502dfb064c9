"""The exception hierarchy of rliac: one root, one subclass per layer.

CLIs catch :class:`RliacError` and print its message on one line with exit
code 1; anything else is a bug and keeps its traceback. Warnings a user
should read (a result computed on something worth knowing) are
:class:`RliacWarning`; CLIs print them as ``warning: ...`` lines.
"""

from __future__ import annotations


class RliacError(Exception):
    """Root of every error rliac raises on purpose."""


class DatasetError(RliacError):
    """A dataset file is missing, unreadable, malformed or not ours."""


class DamagedFileError(DatasetError):
    """A dataset file is damaged: a chunk fails its CRC or does not decompress, its
    summary or footer is damaged, or it was cut short (``rliac-data recover`` helps)."""


class ConversionError(RliacError):
    """A source recording cannot be converted into the unified schema."""


class SegmentationError(RliacError):
    """Depth segmentation was asked for something it cannot do."""


class EvaluationError(RliacError):
    """An evaluation lacks inputs or got inconsistent ones."""


class AnnotationError(RliacError):
    """The annotation tools were asked for something they cannot do (a port in use, ...)."""


class RliacWarning(UserWarning):
    """Root of the warnings rliac issues on purpose (printed as one line by the CLIs)."""


__all__ = [
    "AnnotationError",
    "ConversionError",
    "DamagedFileError",
    "DatasetError",
    "EvaluationError",
    "RliacError",
    "RliacWarning",
    "SegmentationError",
]
