"""The annotator in a real browser: Debian's chromium driven by Playwright.

One browser for the session; every test fails on a page error or a console
error. The tests click superpixels, paint, undo, draw a box, save, and
compare the saved mask with what the page shows, pixel for pixel.
"""

from __future__ import annotations

import base64
import os
import re
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from rliac_data import open_dataset
from rliac_data.annotations.bootstrap import bootstrap_file
from rliac_data.annotations.file import AnnotationFile
from rliac_data.annotations.server import AnnotationServer

W, H = 320, 240
#: Where the screenshot of the docs is copied when set (docs/annotator.png).
SCREENSHOT_ENV = "RLIAC_DOCS_SCREENSHOT"


@pytest.fixture
def served(bare_room: Path, tmp_path: Path) -> Iterator[AnnotationServer]:
    ds = open_dataset(bare_room)
    ann = AnnotationFile.new(ds, ds.names[5:8])
    ann.save(tmp_path / "ANN.json")
    bootstrap_file(ann, ds, "seg+grabcut")
    with AnnotationServer(ann, ds, who="tester") as server:
        server.start()
        yield server
    ds.close()


@pytest.fixture
def page(browser: Any, served: AnnotationServer) -> Iterator[Any]:
    context = browser.new_context(viewport={"width": 1200, "height": 820})
    pg = context.new_page()
    problems: list[str] = []
    pg.on("pageerror", lambda err: problems.append(f"page error: {err}"))
    pg.on(
        "console",
        lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None,
    )
    pg.goto(served.url)
    _wait(pg, "ready")
    yield pg
    context.close()
    assert problems == []


def _wait(pg: Any, state: str) -> None:
    # selectors, not wait_for_function: the page's CSP forbids the eval it needs
    pg.wait_for_selector(f"body[data-state={state}]", state="attached", timeout=10000)


def _text(pg: Any, selector: str, pattern: str) -> None:
    pg.locator(selector, has_text=re.compile(pattern)).wait_for(state="attached", timeout=10000)


def _at(pg: Any, x: int, y: int) -> tuple[float, float]:
    """Page coordinates of the centre of image pixel (x, y)."""
    box = pg.locator("#boxes").bounding_box()
    return box["x"] + (x + 0.5) * box["width"] / W, box["y"] + (y + 0.5) * box["height"] / H


def _click(pg: Any, x: int, y: int) -> None:
    pg.mouse.click(*_at(pg, x, y))


def _shown(pg: Any) -> np.ndarray:
    """The labels the page shows: its overlay canvas read back, as 255 / 0 / 128."""
    url = pg.evaluate("document.getElementById('overlay').toDataURL('image/png')")
    rgba = cv2.imdecode(np.frombuffer(base64.b64decode(url.split(",")[1]), np.uint8), -1)
    b, g, r, a = (rgba[:, :, i] for i in range(4))
    out = np.zeros((H, W), np.uint8)
    out[(a == 255) & (r == 255) & (g == 0) & (b == 0)] = 255
    out[(a == 255) & (r == 0) & (g == 120) & (b == 255)] = 128
    assert set(np.unique(a)) <= {0, 255}
    return out


def _disk(cx: int, cy: int, r: int) -> np.ndarray:
    y, x = np.mgrid[:H, :W]
    return (x - cx) ** 2 + (y - cy) ** 2 <= r * r


def test_paint_undo_box_save_pixel_for_pixel(
    page: Any, served: AnnotationServer, tmp_path: Path
) -> None:
    name = served.names[0]
    coarse, _ = served.superpixels(0)
    page.keyboard.press("2")  # not salient
    _click(page, 160, 200)
    expected = served.ann[name].mask().copy()
    expected[coarse == coarse[200, 160]] = 0
    page.keyboard.press("1")  # salient
    _click(page, 40, 40)
    expected[coarse == coarse[40, 40]] = 255
    assert np.array_equal(_shown(page), expected)
    page.keyboard.press("b")
    page.keyboard.press("3")  # ignore, brush radius 8
    _click(page, 250, 60)
    undone = expected.copy()
    expected[_disk(250, 60, 8)] = 128
    assert np.array_equal(_shown(page), expected)
    page.keyboard.press("z")
    assert np.array_equal(_shown(page), undone)
    page.keyboard.press("y")
    assert np.array_equal(_shown(page), expected)
    page.keyboard.press("x")
    page.mouse.move(*_at(page, 20, 150))
    page.mouse.down()
    page.mouse.move(*_at(page, 60, 190), steps=4)
    page.mouse.up()
    page.keyboard.press("s")
    _wait(page, "ready")
    _text(page, "#message", "^saved")
    saved = AnnotationFile.load(served.ann.path)[name]
    assert saved.status == "done" and saved.history[-1].who == "tester"
    assert np.array_equal(saved.mask(), _shown(page))
    assert np.array_equal(saved.mask(), expected)
    assert saved.boxes is not None and (20, 150, 61, 191) in [
        (b.x_min, b.y_min, b.x_max, b.y_max) for b in saved.boxes
    ]
    assert "1 / 3 done" in page.inner_text("#progress")
    shot = tmp_path / "annotator.png"
    page.screenshot(path=str(shot))
    assert cv2.imread(str(shot)).shape == (820, 1200, 3)
    if os.environ.get(SCREENSHOT_ENV):
        shutil.copy(shot, os.environ[SCREENSHOT_ENV])


def test_next_frame_autosaves_and_unsaved_work_is_guarded(
    page: Any, served: AnnotationServer
) -> None:
    page.keyboard.press("b")
    page.keyboard.press("1")
    _click(page, 100, 100)
    painted = _shown(page)
    page.keyboard.press("n")  # saves the edit (status kept), then shows frame 2
    _text(page, "#frame-name", "^2/3")
    _wait(page, "ready")
    first = AnnotationFile.load(served.ann.path)[served.names[0]]
    assert first.status == "bootstrapped" and np.array_equal(first.mask(), painted)
    page.keyboard.press("p")
    _text(page, "#frame-name", "^1/3")
    _wait(page, "ready")
    assert np.array_equal(_shown(page), painted)
    _click(page, 200, 100)  # unsaved again: leaving asks first
    dialogs: list[str] = []
    page.on("dialog", lambda d: (dialogs.append(d.type), d.dismiss()))
    page.close(run_before_unload=True)
    page.wait_for_timeout(300)
    assert dialogs == ["beforeunload"]
