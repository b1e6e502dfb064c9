"""The OpenCV contrib modules the proposal generators need, or one line saying why not.

``opencv-contrib-python-headless`` provides ``cv2.ximgproc`` (EdgeBoxes,
structured-edge orientation and NMS, selective search) and ``cv2.saliency``
(BING). Another OpenCV wheel installed beside it (some packages pull in
``opencv-python``) overwrites the ``cv2`` package without them, and the
first use fails with an AttributeError deep in a worker; :func:`contrib`
says so instead.
"""

from __future__ import annotations

from typing import Any

from rliac_data.errors import EvaluationError

#: What to run when another OpenCV wheel shadows the contrib one.
REINSTALL = (
    "pip uninstall -y opencv-python opencv-python-headless opencv-contrib-python "
    "opencv-contrib-python-headless && pip install opencv-contrib-python-headless"
)


def contrib(module: str) -> Any:
    """``cv2.<module>`` (``ximgproc`` or ``saliency``).

    Raises:
        EvaluationError: the installed ``cv2`` lacks the module (another OpenCV
            wheel replaced opencv-contrib-python-headless), in one line.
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
        raise EvaluationError(msg)
    return found


__all__ = ["REINSTALL", "contrib"]
