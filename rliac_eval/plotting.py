"""matplotlib for files, not screens: every figure of rliac_eval is drawn through :func:`pyplot`."""

from __future__ import annotations

from typing import Any


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend (no display needed; figures are saved to files).

    Imported on first use, so that modules drawing figures cost nothing to import.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


__all__ = ["pyplot"]
