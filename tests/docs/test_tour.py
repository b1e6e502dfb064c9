"""The README's quick tour runs as written, line by line in a new folder, at smaller sizes.

Sizes (frames, image size, steps, runs, seeds) are the only thing changed, so that the tour's
commands, options and the files each line hands the next stay true; then the README's Python
example runs in the same folder on what the tour wrote.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
#: option -> its value in the test (the README's are for a person, these for CI's 2 cores)
SMALLER = {
    "--frames": "24",
    "--size": "96x72",
    "--steps": "40",
    "--runs": "2",
    "--seeds": "1",
}
#: a generated long corridor needs a frame for each of its 83 regions
SMALLER_EXPLORATION = {**SMALLER, "--frames": "100"}


def tour_lines(readme: str) -> list[str]:
    """The commands of the README's "## Quick tour" shell block, comments stripped."""
    section = readme.split("## Quick tour", 1)[1]
    block = re.search(r"^```sh\n(.*?)^```", section, re.S | re.M)
    assert block is not None, "no ```sh block under ## Quick tour"
    lines = [ln.split("#", 1)[0].strip() for ln in block.group(1).splitlines()]
    return [ln for ln in lines if ln]


def smaller(args: list[str]) -> list[str]:
    """``args`` with every size option of :data:`SMALLER` at its test value."""
    sizes = SMALLER_EXPLORATION if args[1:2] == ["exploration"] else SMALLER
    out = list(args)
    for i, arg in enumerate(out[:-1]):
        if arg in sizes:
            out[i + 1] = sizes[arg]
    return out


def test_tour_lines_are_found_and_made_smaller() -> None:
    lines = tour_lines((ROOT / "README.md").read_text())
    assert lines[0].startswith("rliac-data synth office.mcap") and len(lines) >= 10
    assert all(ln.split()[0] in ("rliac-data", "rliac-eval") for ln in lines)
    assert smaller(["x", "--frames", "200", "--steps", "300", "--out", "d"]) == [
        "x", "--frames", "24", "--steps", "40", "--out", "d",
    ]  # fmt: skip
    # every generating line names its size, so that none falls back to the paper's scale
    for ln in lines:
        if " synth " in f" {ln} " or ln.startswith("rliac-eval exploration"):
            assert "--frames" in ln and "--size" in ln, ln


@pytest.mark.slow
def test_the_quick_tour_runs_line_by_line(tmp_path: Path) -> None:
    readme = (ROOT / "README.md").read_text()
    for line in tour_lines(readme):
        args = smaller(shlex.split(line))
        args[0] = str(BIN / args[0])
        done = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=900)
        assert done.returncode == 0, (line, done.stdout[-2000:], done.stderr[-2000:])
        assert "Traceback" not in done.stderr, line
    example = re.search(r"In Python:\n\n```python\n(.*?)^```", readme, re.S | re.M)
    assert example is not None
    done = subprocess.run(
        [sys.executable, "-c", example.group(1)], cwd=tmp_path, capture_output=True, text=True,
        timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
