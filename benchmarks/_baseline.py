"""The code of an earlier commit beside today's, so a benchmark times both in one run.

:func:`baseline_tree` extracts the packages of a commit (``git archive``) into
a folder laid out as the wheel installs them (``converters/`` and
``annotations/`` inside ``rliac_data``); :func:`run_child` runs a Python
snippet in a fresh process on that tree (or on the installed code) and returns
what it printed as JSON. Children report their own CPU time
(``time.process_time``), so other load on a shared machine inflates neither.
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import tomllib
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

#: The last commit before the speed work of issue 17 (numba forest, planner, cached rows).
BASELINE = "f457318eb3f36b26d8d4375bbfed848038a32ea7"


def baseline_tree(rev: str = BASELINE, cache: Path | None = None) -> Path:
    """A folder holding the packages of commit ``rev`` as the wheel lays them out (made once)."""
    sha = subprocess.run(
        ["git", "rev-parse", "--verify", f"{rev}^{{commit}}"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    ).stdout.strip()  # fmt: skip
    base = cache or Path(tempfile.gettempdir()) / "rliac-baselines"
    dest = base / sha[:12]
    if (dest / ".complete").exists():
        return dest
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    archive = subprocess.run(
        ["git", "archive", "--format=tar", sha, "pyproject.toml", "rliac_data", "rliac_eval",
         "converters", "annotations"],
        cwd=ROOT, check=True, capture_output=True,
    ).stdout  # fmt: skip
    with tempfile.TemporaryFile() as fh:
        fh.write(archive)
        fh.seek(0)
        with tarfile.open(fileobj=fh) as tar:
            tar.extractall(dest, filter="data")
    with (dest / "pyproject.toml").open("rb") as f:
        mapped = tomllib.load(f)["tool"]["setuptools"].get("package-dir", {})
    for name, folder in mapped.items():
        if name and (dest / folder).exists():
            (dest / folder).rename(dest.joinpath(*name.split(".")))
    (dest / ".complete").write_text(sha + "\n")
    return dest


def run_child(code: str, args: list[str], tree: Path | None = None) -> dict[str, Any]:
    """Run ``code`` (it prints one JSON object last) with ``args`` in a fresh process.

    Args:
        code: a Python script; ``sys.argv[1:]`` are ``args``.
        args: its arguments.
        tree: a :func:`baseline_tree` (first on ``sys.path``), or None for the installed code.
    """
    env = dict(os.environ)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        env[var] = "1"
    if tree is not None:
        env["PYTHONPATH"] = str(tree) + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run(
        [sys.executable, "-c", code, *args], env=env, check=True, capture_output=True, text=True,
        cwd=tempfile.gettempdir(),  # not the checkout: its packages would shadow the tree's
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def spread(values: list[float], fmt: str = ".3g") -> str:
    """``median (min-max)`` of a few runs."""
    return f"{statistics.median(values):{fmt}} ({min(values):{fmt}}-{max(values):{fmt}})"
