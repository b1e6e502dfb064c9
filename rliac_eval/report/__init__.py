"""``rliac-eval report``: results files as one self-contained HTML page (and PDF).

The page holds, per dataset, the figures the results have curves for (ROC
and PR, detection rate against the number of proposals, error against
simulated time with a 95 % t-interval band, time per area) with the leaderboard
tables of :mod:`rliac_eval.leaderboard`, a gallery of sample frames when a
dataset is given, and the provenance of every file. Figures are inline SVG,
tiles PNG data URIs; the page makes no request and opens from disk.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Iterable, Sequence
from pathlib import Path

from rliac_data.errors import EvaluationError
from rliac_data.files import atomic_write_text
from rliac_eval.leaderboard import build_entries, load_all
from rliac_eval.report.gallery import GalleryOptions, GalleryRow, gallery
from rliac_eval.report.page import render_page

#: Flags of the headless chromium that prints the PDF (no network, no GPU, no profile sync).
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


def write_report(
    paths: Iterable[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    *,
    title: str = "rliac report",
    gallery_options: GalleryOptions | None = None,
    extra_sections: Sequence[tuple[str, str, str]] = (),
) -> Path:
    """Write the report of the results files (or folders) ``paths`` to ``out`` (atomically).

    Raises:
        EvaluationError: no results, duplicate seeds, or a gallery input missing.
    """
    entries = build_entries(load_all(paths))
    rows: list[GalleryRow] = gallery(gallery_options) if gallery_options is not None else []
    page = render_page(entries, title=title, gallery_rows=rows, extra_sections=extra_sections)
    target = Path(out)
    target.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(target, page)
    return target


def find_chromium() -> str:
    """The chromium executable: ``$RLIAC_CHROMIUM``, else ``chromium`` on the PATH.

    Raises:
        EvaluationError: none found.
    """
    found = (
        os.environ.get("RLIAC_CHROMIUM")
        or shutil.which("chromium")
        or shutil.which("chromium-browser")
    )
    if not found:
        msg = "--pdf needs chromium (scripts/setup.sh installs Debian's), but none is on the PATH"
        raise EvaluationError(msg)
    return found


def print_pdf(
    page: str | os.PathLike[str], pdf: str | os.PathLike[str], *, timeout_s: float = 120.0
) -> Path:
    """Print the HTML file ``page`` to ``pdf`` with headless chromium.

    Raises:
        EvaluationError: chromium missing, failing, or writing no PDF.
    """
    source, target = Path(page).resolve(), Path(pdf).resolve()
    target.unlink(missing_ok=True)
    cmd = [
        find_chromium(),
        *CHROMIUM_FLAGS,
        "--no-pdf-header-footer",
        f"--print-to-pdf={target}",
        source.as_uri(),
    ]
    try:
        run = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s, check=False)
    except subprocess.TimeoutExpired:
        msg = f"chromium did not print {source} within {timeout_s:.0f} s"
        raise EvaluationError(msg) from None
    if run.returncode != 0 or not target.exists() or target.stat().st_size == 0:
        tail = (run.stderr or run.stdout).strip().splitlines()[-1:] or ["no output"]
        msg = f"chromium could not print {source} to {target} (exit {run.returncode}: {tail[0]})"
        raise EvaluationError(msg)
    return target


__all__ = ["CHROMIUM_FLAGS", "GalleryOptions", "find_chromium", "print_pdf", "write_report"]
