"""matplotlib for files, not screens: every figure of rliac_eval is drawn through :func:`pyplot`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend (no display needed; figures are saved to files).

    Imported on first use, so that modules drawing figures cost nothing to import.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def line_figure(
    path: Path,
    lines: Sequence[tuple[np.ndarray, np.ndarray, str]],
    *,
    xlabel: str,
    ylabel: str,
    legend_title: str,
    title: str = "",
    xlim: tuple[float, float] = (0.0, 1.0),
    ylim: tuple[float, float] = (0.0, 1.0),
    size_in: tuple[float, float] = (4.5, 4.5),
    log_x: bool = False,
    chance: bool = False,
) -> Path:
    """Curves on one plot, saved as a 150-dpi PNG at ``path``: the figure of every scored job.

    Args:
        path: the PNG file.
        lines: (x, y, legend label) per curve, drawn in this order.
        xlabel, ylabel, legend_title, title: the figure's words ("" = no title).
        xlim, ylim: axis ranges.
        size_in: figure size (inch).
        log_x: a logarithmic x axis.
        chance: the dashed diagonal of a chance-level ROC, with equal axes.
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=size_in, dpi=150)
    try:
        if chance:
            ax.plot([0, 1], [0, 1], color="0.6", linestyle="--", linewidth=0.8)
            ax.set_aspect("equal")
        for x, y, label in lines:
            ax.plot(x, y, linewidth=1.5, label=label)
        if log_x:
            ax.set_xscale("log")
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        if title:
            ax.set_title(title)
        ax.grid(True, linewidth=0.4, alpha=0.5)
        ax.legend(loc="lower right", fontsize=8, title=legend_title, title_fontsize=8)
        fig.tight_layout()
        fig.savefig(path)
    finally:
        plt.close(fig)
    return path


__all__ = ["line_figure", "pyplot"]
