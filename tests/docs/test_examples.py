"""Every Python example of README.md and docs/*.md runs.

Each page's ```python blocks (and ``>>>`` doctest blocks) run in order, in one
namespace, in a fresh interpreter whose working folder holds the small
synthetic files the examples name (generated once per session). A failure
names the page, the block and its first line. ```sh blocks are not run.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from click.testing import CliRunner

from rliac_data.cli import main as rliac_data_cli

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: Files the examples open: what they name, made by the project's own commands.
FIXTURE_COMMANDS = (
    ["synth", "office.mcap", "--building", "office", "--frames", "40", "--size", "160x120"],
    ["segment", "office.mcap", "-o", "office.seg.mcap"],
)
_FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```[ \t]*$", re.S | re.M)


@dataclass(frozen=True)
class Block:
    """One example: its source, its first line in the page (1-based), doctest or not."""

    number: int
    line: int
    source: str
    doctest: bool


def python_blocks(text: str) -> list[Block]:
    """The ```python / ```py / ```pycon blocks of a Markdown text, in order."""
    blocks = []
    for m in _FENCE.finditer(text):
        lang, body = m.group(1).lower(), m.group(2)
        if lang not in ("python", "py", "pycon"):
            continue
        line = text.count("\n", 0, m.start(2)) + 1
        is_doctest = lang == "pycon" or body.lstrip().startswith(">>>")
        blocks.append(Block(len(blocks) + 1, line, body, is_doctest))
    return blocks


#: Runs in the example's interpreter: blocks as JSON on stdin, one namespace.
RUNNER = r"""
import doctest, json, sys, traceback
page, blocks = json.load(sys.stdin)
ns = {"__name__": "__main__"}
for b in blocks:
    where = f"{page} block {b['number']} (line {b['line']})"
    try:
        if b["doctest"]:
            test = doctest.DocTestParser().get_doctest(b["source"], ns, where, page, b["line"] - 1)
            runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
            runner.run(test, clear_globs=False)
            if runner.failures:
                raise AssertionError(f"{runner.failures} doctest example(s) failed")
        else:
            exec(compile(b["source"], where, "exec"), ns)
    except BaseException:
        print(f"FAILED {where}", file=sys.stderr)
        traceback.print_exc()
        sys.exit(1)
"""


def run_page(page: str, blocks: list[Block], folder: Path) -> subprocess.CompletedProcess[str]:
    """Run ``blocks`` in order in a fresh interpreter working in ``folder``."""
    env = dict(os.environ, MPLBACKEND="Agg", OMP_NUM_THREADS="1")
    payload = json.dumps([page, [b.__dict__ for b in blocks]])
    return subprocess.run(
        [sys.executable, "-c", RUNNER],
        input=payload,
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


@pytest.fixture(scope="session")
def example_files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("example_files")
    runner = CliRunner()
    cwd = Path.cwd()
    os.chdir(folder)
    try:
        for args in FIXTURE_COMMANDS:
            result = runner.invoke(rliac_data_cli, [*args, "--quiet"])
            if result.exit_code != 0:
                pytest.fail(f"rliac-data {' '.join(args)}: {result.output}{result.exception!r}")
    finally:
        os.chdir(cwd)
    return folder


def _prepared(tmp_path: Path, files: Path) -> Path:
    for f in files.iterdir():
        (tmp_path / f.name).symlink_to(f)
    return tmp_path


@pytest.mark.parametrize(
    "page", [p for p in PAGES if python_blocks(p.read_text())], ids=lambda p: p.name
)
def test_page_examples_run(page: Path, example_files: Path, tmp_path: Path) -> None:
    name = str(page.relative_to(ROOT))
    result = run_page(name, python_blocks(page.read_text()), _prepared(tmp_path, example_files))
    if result.returncode != 0:
        pytest.fail(result.stderr[-4000:], pytrace=False)


def test_blocks_are_found_in_order_with_their_lines() -> None:
    text = (
        "# t\n\n```sh\nrliac-data info x.mcap\n```\n\n"
        "```python\nx = 1\n```\n\ntext\n\n```python\ny = x + 1\n```\n\n"
        "```pycon\n>>> y\n2\n```\n\n```json\n{}\n```\n"
    )
    blocks = python_blocks(text)
    assert [(b.number, b.line, b.doctest) for b in blocks] == [
        (1, 8, False),
        (2, 14, False),
        (3, 18, True),
    ]
    assert [b.source for b in blocks] == ["x = 1\n", "y = x + 1\n", ">>> y\n2\n"]


def test_a_failing_block_is_named_by_page_and_number(tmp_path: Path) -> None:
    text = "```python\nx = 1\n```\n\n```python\nassert x == 2, 'x is 1'\n```\n"
    result = run_page("docs/probe.md", python_blocks(text), tmp_path)
    assert result.returncode == 1
    assert "FAILED docs/probe.md block 2 (line 6)" in result.stderr
    assert "x is 1" in result.stderr


def test_blocks_share_one_namespace_and_doctests_are_checked(tmp_path: Path) -> None:
    good = python_blocks("```python\nx = 40\n```\n\n```pycon\n>>> x + 2\n42\n```\n")
    assert run_page("p.md", good, tmp_path).returncode == 0
    bad = python_blocks("```python\nx = 40\n```\n\n```pycon\n>>> x + 2\n41\n```\n")
    result = run_page("p.md", bad, tmp_path)
    assert result.returncode == 1 and "FAILED p.md block 2 (line 6)" in result.stderr


def test_the_example_files_are_the_ones_the_examples_name(example_files: Path) -> None:
    from rliac_data import open_dataset

    ds = open_dataset([example_files / "office.mcap", example_files / "office.seg.mcap"])
    assert len(ds) == 40 and "ensta/ensta_17" in ds and ds[0].segmentation is not None
