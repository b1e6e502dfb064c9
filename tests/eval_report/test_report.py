"""``rliac-eval report``: the page's content, its statistics, and the page in a real browser."""

from __future__ import annotations

import math
import os
import re
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import CHROMIUM
from eval_report.report_fixtures import Pipeline, exploration_results

from rliac_data.errors import EvaluationError
from rliac_eval.cli import main
from rliac_eval.leaderboard import build_entries, load_all
from rliac_eval.report import GalleryOptions, write_report
from rliac_eval.report.figures import GRID, averaged, error_series
from rliac_eval.results import Provenance, Results

#: Where the browser test copies its screenshot when set (docs/report.png, shown in README).
SCREENSHOT_ENV = "RLIAC_REPORT_SCREENSHOT"


def _gallery(p: Pipeline, **kw: Any) -> GalleryOptions:
    options: dict[str, Any] = {
        "datasets": (p.base, p.seg, p.proposals),
        "maps": (("isl", p.maps), ("bms", None)),
        "boxes": ("eb", "eb+isl+sb"),
        "frames": 2,
    }
    return GalleryOptions(**{**options, **kw})


@pytest.fixture(scope="module")
def page(pipeline: Pipeline, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report") / "report.html"
    return write_report([pipeline.results], out, gallery_options=_gallery(pipeline))


def test_page_holds_every_section_and_no_outside_reference(page: Path, pipeline: Pipeline) -> None:
    from rliac_data import open_dataset

    text = page.read_text()
    with open_dataset(pipeline.base) as ds:
        name = ds.info.dataset_name  # synthetic-room, with the generator's style
    for fig in ("saliency-{}-roc", "saliency-{}-pr", "boxes-{}-dr"):
        assert f'id="fig-{fig.format(name)}"' in text
    assert 'id="fig-exploration-synthetic-short-corridor-error"' in text
    assert 'id="fig-exploration-synthetic-short-corridor-areas"' in text
    assert text.count("<svg") == 5
    # gallery: 2 frames x (RGB, ground truth, segmentation, isl, bms, eb, eb+isl+sb)
    assert text.count('data-figure="gallery"') == 14
    assert "eb+isl+sb top 5" in text and "<th>ground truth</th>" in text
    # tables of item 1 with their spread, and the provenance of each of the 12 files
    assert f"saliency on {name}, sorted by auc" in text
    assert "Mean ± sample std over seeds" in text
    assert text.count("<tr><td>saliency</td>") == 6 and text.count("<tr><td>boxes</td>") == 3
    assert "<td>ground-truth</td>" in text  # the exploration's reference column
    # nothing outside the file: no URL in src/href, a CSP that forbids fetching
    assert not re.search(r"""(src|href)=["']?(https?:|//|file:)""", text)
    assert "default-src 'none'" in text


def test_curves_of_several_seeds_are_averaged() -> None:
    def saliency(seed: int, tpr_mid: float) -> Results:
        return Results(
            task="saliency",
            dataset="d",
            method="m",
            metrics={"auc": 0.5},
            curves={
                "roc": {
                    "fpr": [0.0, 0.5, 1.0],
                    "tpr": [0.0, tpr_mid, 1.0],
                    "thresholds": [None, 0.5, 0.0],
                }
            },
            provenance=Provenance(dataset_content_hash="h", seed=seed),
        )

    entry = build_entries([(Path(f"{k}.json"), saliency(k, v)) for k, v in enumerate((0.6, 0.8))])[
        0
    ]
    avg = averaged(entry, "roc", "fpr", "tpr", GRID)
    assert avg is not None
    mean, std, n = avg
    half = int(np.flatnonzero(np.isclose(GRID, 0.5))[0])
    assert (
        n == 2 and mean[half] == pytest.approx(0.7) and std[half] == pytest.approx(math.sqrt(0.02))
    )
    assert mean[0] == 0.0 and mean[-1] == 1.0


def test_error_band_pools_files_exactly(tmp_path: Path) -> None:
    """Two exploration files of 3 runs: the band is the std of the 6 runs (population std in files)."""
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    exploration_results(a, seed=0)
    exploration_results(b, seed=1)
    entries = build_entries(load_all([a, b]))
    rliac = next(e for e in entries if e.method == "rliac")
    series = error_series(rliac)
    assert series is not None
    _, mean, std, n = series
    assert n == 6
    # identical means, each file's population std 0.03 over 3 runs -> sample std over 6 runs
    assert std[10] == pytest.approx(0.03 * math.sqrt(6 / 5))
    assert mean[10] == pytest.approx(rliac.results[0].curves["error"]["mean"][10])


def test_gallery_errors(pipeline: Pipeline, tmp_path: Path) -> None:
    with pytest.raises(EvaluationError, match=r"no /proposals/eb_bms for frame"):
        write_report(
            [pipeline.results],
            tmp_path / "r.html",
            gallery_options=_gallery(pipeline, boxes=("eb+bms",)),
        )
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(EvaluationError, match=r"gallery map isl: .* is missing"):
        write_report(
            [pipeline.results],
            tmp_path / "r.html",
            gallery_options=_gallery(pipeline, maps=(("isl", empty),)),
        )
    assert not (tmp_path / "r.html").exists()


def test_cli(pipeline: Pipeline, tmp_path: Path) -> None:
    out = tmp_path / "r.html"
    runner = CliRunner()
    args = ["report", str(pipeline.results), "-o", str(out)]
    result = runner.invoke(main, args)
    assert result.exit_code == 0, result.output
    assert result.output.startswith(f"report: {out}") and "<svg" in out.read_text()
    result = runner.invoke(
        main,
        [
            *args,
            "--gallery-map",
            f"isl={tmp_path / 'nope'}",
            "--gallery-dataset",
            str(pipeline.base),
        ],
    )
    assert result.exit_code == 1 and "is not a folder of <frame name>.png maps" in result.output
    result = runner.invoke(main, [*args, "--gallery-map", "bms"])
    assert result.exit_code == 1 and "--gallery-map needs --gallery-dataset" in result.output


def test_in_chromium(page: Path, browser: Any, tmp_path: Path) -> None:
    """Loads from file:// with no console error and no request outside the file; every figure drawn."""
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    pg = context.new_page()
    problems: list[str] = []
    requests: list[str] = []
    pg.on("pageerror", lambda err: problems.append(f"page error: {err}"))
    pg.on(
        "console",
        lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None,
    )
    pg.on("request", lambda r: requests.append(r.url))
    url = page.resolve().as_uri()
    pg.goto(url, wait_until="load")
    assert problems == []
    assert [r for r in requests if r != url and not r.startswith("data:")] == []
    figures = pg.query_selector_all("figure.fig")
    assert len(figures) == 5
    for fig in figures:
        svg = fig.query_selector("svg")
        assert svg is not None
        box = svg.bounding_box()
        assert box is not None and box["width"] > 100 and box["height"] > 100, fig.get_attribute(
            "id"
        )
        assert len(svg.query_selector_all("path")) > 10  # drawn, not an empty canvas
    images = pg.query_selector_all("img[data-figure]")
    assert len(images) == 14
    for img in images:
        assert img.evaluate("i => i.complete && i.naturalWidth > 0 && i.naturalHeight > 0")
    shot = tmp_path / "report.png"
    pg.screenshot(path=str(shot), full_page=False)
    assert shot.stat().st_size > 10_000
    if os.environ.get(SCREENSHOT_ENV):
        shutil.copy(shot, os.environ[SCREENSHOT_ENV])
    context.close()


def test_pdf(pipeline: Pipeline, tmp_path: Path) -> None:
    if not Path(CHROMIUM).exists():
        pytest.skip(f"{CHROMIUM} missing (scripts/setup.sh installs chromium)")
    out, pdf = tmp_path / "r.html", tmp_path / "r.pdf"
    result = CliRunner().invoke(
        main, ["report", str(pipeline.results), "-o", str(out), "--pdf", str(pdf)]
    )
    assert result.exit_code == 0, result.output
    data = pdf.read_bytes()
    assert data.startswith(b"%PDF") and len(data) > 20_000


def test_tasks_record_the_ground_truth_they_read(pipeline: Pipeline) -> None:
    """Saliency and boxes results carry the dataset's ground-truth source and hash."""
    from rliac_data import open_dataset

    with open_dataset([pipeline.base, pipeline.seg]) as ds:
        source, digest = ds.info.ground_truth, ds.info.ground_truth_hash
    assert source == "dataset" and len(digest) == 64
    tasks = set()
    for _, r in load_all([pipeline.results]):
        if r.task in ("saliency", "boxes"):
            tasks.add(r.task)
            assert (r.provenance.ground_truth, r.provenance.ground_truth_hash) == (source, digest)
    assert tasks == {"saliency", "boxes"}
