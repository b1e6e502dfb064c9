"""The OpenCV contrib modules rliac needs, or one line saying why not.

``opencv-contrib-python-headless`` provides ``cv2.ximgproc`` (SEEDS
superpixels for ISL and the annotator, EdgeBoxes, structured-edge
orientation and NMS, selective search) and ``cv2.saliency`` (the spectral
and fine-grained baselines, BING). Another OpenCV wheel installed beside it (some packages pull in
``opencv-python``) overwrites the ``cv2`` package without them, and the
first use fails with an AttributeError deep in a worker; :func:`contrib`
says so instead.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from rliac_data.errors import RliacError

#: What to run when another OpenCV wheel shadows the contrib one.
REINSTALL = (
    "pip uninstall -y opencv-python opencv-python-headless opencv-contrib-python "
    "opencv-contrib-python-headless && pip install opencv-contrib-python-headless"
)


def contrib(module: str, *, error: type[RliacError] = RliacError) -> Any:
    """``cv2.<module>`` (``ximgproc`` or ``saliency``).

    Raises:
        RliacError (``error``): the installed ``cv2`` lacks the module (another
            OpenCV wheel replaced opencv-contrib-python-headless), in one line.
    """
    import cv2

    found = getattr(cv2, module, None)
    if found is None:
        version = getattr(cv2, "__version__", "?")
        msg = (
            f"cv2.{module} is missing: the installed OpenCV {version} "
            f"({getattr(cv2, '__file__', '?')}) is not opencv-contrib-python-headless, "
            f"another OpenCV wheel replaced it; fix: {REINSTALL}"
        )
        raise error(msg)
    return found


@functools.lru_cache(maxsize=8)
def _seeds(width: int, height: int, count: int, levels: int, prior: int, bins: int) -> Any:
    return contrib("ximgproc").createSuperpixelSEEDS(
        width, height, 3, count, levels, prior, bins, False
    )


def seeds_labels(
    rgb: np.ndarray,
    count: int,
    *,
    levels: int = 4,
    prior: int = 2,
    histogram_bins: int = 5,
    iterations: int = 4,
) -> np.ndarray:
    """SEEDS superpixels (Van den Bergh et al.) of an RGB image, computed in Lab.

    The one SEEDS call of rliac (ISL's upsampling, the annotator's painting).
    The SEEDS object of each image size and setting is built once per process
    and re-run on every image, so labels are deterministic.

    Args:
        rgb: HxWx3 uint8 RGB image.
        count: superpixels asked for (SEEDS may give fewer).
        levels, prior, histogram_bins, iterations: SEEDS parameters.

    Returns:
        HxW int32 labels ``0..n-1``.

    Raises:
        RliacError: ``rgb`` is not HxWx3 uint8, or ``cv2.ximgproc`` is missing.
    """
    import cv2

    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        msg = f"Expected an HxWx3 uint8 RGB image, but got {rgb.dtype} {rgb.shape}"
        raise RliacError(msg)
    h, w = rgb.shape[:2]
    seeds = _seeds(w, h, int(count), levels, prior, histogram_bins)
    seeds.iterate(cv2.cvtColor(rgb, cv2.COLOR_RGB2Lab), iterations)
    return np.asarray(seeds.getLabels(), dtype=np.int32)


__all__ = ["REINSTALL", "contrib", "seeds_labels"]
