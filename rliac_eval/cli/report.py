"""``rliac-eval report``: results files as one self-contained HTML page (optionally PDF)."""

from __future__ import annotations

from pathlib import Path

import click

from rliac_data.errors import EvaluationError


def _map_spec(spec: str) -> tuple[str, Path | None]:
    name, sep, folder = spec.partition("=")
    if not name.strip():
        msg = f"Expected --gallery-map NAME=FOLDER or NAME (a registered method), but got {spec!r}"
        raise EvaluationError(msg)
    if not sep:
        return name.strip(), None
    path = Path(folder)
    if not path.is_dir():
        msg = f"--gallery-map {spec}: {path} is not a folder of <frame name>.png maps"
        raise EvaluationError(msg)
    return name.strip(), path


@click.command()
@click.argument("results", nargs=-1, required=True, type=click.Path(exists=True))
@click.option(
    "--out",
    "-o",
    required=True,
    type=click.Path(dir_okay=False, path_type=Path),
    help="The HTML file.",
)
@click.option("--title", default="rliac report", show_default=True, help="Page title.")
@click.option(
    "--gallery-dataset",
    "datasets",
    multiple=True,
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="Dataset file for the gallery of sample frames (repeat: base, ground-truth, "
    "segmentation and proposals.mcap layers).",
)
@click.option(
    "--gallery-map",
    "maps",
    multiple=True,
    help="A map column of the gallery: NAME=FOLDER of <frame name>.png, or NAME of a "
    "registered method run on the frame (e.g. isl=maps/isl, bms). Repeatable.",
)
@click.option(
    "--gallery-boxes",
    default="eb,eb+isl+sb",
    show_default=True,
    help="Proposal sets whose top 5 boxes the gallery draws (from /proposals/<set>).",
)
@click.option(
    "--gallery-frames", default=3, show_default=True, help="Sample frames in the gallery."
)
@click.option(
    "--pdf",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Also print it to this PDF (chromium).",
)
def report(
    results: tuple[str, ...],
    out: Path,
    title: str,
    datasets: tuple[Path, ...],
    maps: tuple[str, ...],
    gallery_boxes: str,
    gallery_frames: int,
    pdf: Path | None,
) -> None:
    """One self-contained HTML report of RESULTS (results JSON files or folders).

    Per dataset: ROC and PR curves, detection rate against the number of
    proposals, exploration error against simulated time (band: 95 % t interval of the mean over seeds), time
    per area, and the leaderboard tables (mean ± std over seeds, 95 % t
    intervals); a gallery of sample frames when --gallery-dataset is given;
    the provenance of every file. No network request; it opens from disk.

    \b
    Example:
      rliac-eval report results/ -o report.html
      rliac-eval report results/ -o report.html --pdf report.pdf \\
          --gallery-dataset office.mcap --gallery-dataset office.gt.mcap \\
          --gallery-dataset office.seg.mcap --gallery-dataset results/boxes/proposals.mcap \\
          --gallery-map isl=maps/isl --gallery-map bms
    """
    import time

    from rliac_eval.report import GalleryOptions, print_pdf, write_report

    t0 = time.perf_counter()
    options = None
    if datasets:
        options = GalleryOptions(
            datasets=datasets,
            maps=tuple(_map_spec(m) for m in maps),
            boxes=tuple(s.strip() for s in gallery_boxes.split(",") if s.strip()),
            frames=gallery_frames,
        )
    elif maps:
        msg = "--gallery-map needs --gallery-dataset (the frames the maps belong to)"
        raise EvaluationError(msg)
    path = write_report(results, out, title=title, gallery_options=options)
    click.echo(
        f"report: {path} ({path.stat().st_size / 1e6:.1f} MB, {time.perf_counter() - t0:.1f} s)"
    )
    if pdf is not None:
        click.echo(f"pdf: {print_pdf(path, pdf)}")
