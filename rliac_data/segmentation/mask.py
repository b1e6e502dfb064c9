"""The segmentation mask: per-pixel labels with the reference encoding.

255 salient (pixels of kept candidates), 0 not salient (major plane and
walls), 125 undetermined (every other valid pixel: rejected candidates,
points below the plane, noise), 75 unavailable (no depth, beyond the range,
image border band). The values are those of :mod:`rliac_data.schema`.
"""

from __future__ import annotations

import numpy as np

from rliac_data.schema import NOT_SALIENT, SALIENT, UNAVAILABLE, UNDETERMINED


def border_band(height: int, width: int, border_px: int) -> np.ndarray:
    """HxW bool, True within ``border_px`` pixels of the image edge."""
    band = np.ones((height, width), dtype=bool)
    b = int(border_px)
    if 2 * b < height and 2 * b < width:
        band[b : height - b, b : width - b] = False
    return band


def compose_mask(
    valid: np.ndarray,
    band: np.ndarray,
    not_salient_px: np.ndarray,
    salient_px: np.ndarray,
) -> np.ndarray:
    """The HxW uint8 mask from the valid pixels and the flat pixel indices of each label.

    Args:
        valid: HxW bool, pixels with depth within range.
        band: HxW bool, the image border band (always unavailable).
        not_salient_px: flat indices of plane and wall pixels.
        salient_px: flat indices of the pixels of kept candidates.
    """
    mask = np.full(valid.shape, UNAVAILABLE, dtype=np.uint8)
    mask[valid] = UNDETERMINED
    flat = mask.reshape(-1)
    flat[not_salient_px] = NOT_SALIENT
    flat[salient_px] = SALIENT
    mask[band] = UNAVAILABLE
    return mask


__all__ = ["NOT_SALIENT", "SALIENT", "UNAVAILABLE", "UNDETERMINED", "border_band", "compose_mask"]
