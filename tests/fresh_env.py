"""A fresh virtual environment outside the checkout, holding rliac from its built wheel.

What a user gets from ``pip install rliac-*.whl``: the wheel and sdist come from
``python -m build``, the wheel is installed into a new venv with pip, and commands run from a folder outside the checkout with ``-I``-like
isolation (no PYTHONPATH, no checkout on sys.path). The dependencies come from the project
venv as a plain path line (a ``.pth`` naming its site-packages, whose own ``.pth`` files are
not processed, so the editable rliac there stays invisible): installing the ~130 locked
packages again would cost minutes of CI for nothing that the wheel test checks.

Used by the wheel test (tests/core/test_wheel.py) and the plug-in test, which installs a small
plug-in distribution into the same kind of environment with :meth:`FreshEnv.install`.
"""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import venv
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: Source folder -> the import package it installs as.
SOURCE_PACKAGES = {
    "rliac_data": "rliac_data",
    "rliac_eval": "rliac_eval",
    "converters": "rliac_data.converters",
    "annotations": "rliac_data.annotations",
}


def build_dists(dest: Path) -> tuple[Path, Path]:
    """(wheel, sdist) of the checkout in ``dest``, as ``python -m build`` makes them: the sdist
    from the checkout, then the wheel from the unpacked sdist (so nothing stale in the
    checkout's build/ can reach it); no network, the build backend is the locked setuptools."""
    done = subprocess.run(
        [sys.executable, "-m", "build", "--no-isolation", "-o", str(dest), str(ROOT)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    (wheel,) = dest.glob("rliac-*.whl")
    (sdist,) = dest.glob("rliac-*.tar.gz")
    return wheel, sdist


@dataclass(frozen=True)
class FreshEnv:
    """A venv at ``root`` with rliac installed from a wheel; ``cwd`` is a folder outside the
    checkout to run commands in."""

    root: Path
    cwd: Path

    @property
    def python(self) -> Path:
        return self.root / "bin" / "python"

    def bin(self, name: str) -> Path:
        """A console script of the environment (``rliac-data``, a plug-in's own)."""
        return self.root / "bin" / name

    def site_packages(self) -> Path:
        out = subprocess.run(
            [str(self.python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            check=True, capture_output=True, text=True,
        ).stdout  # fmt: skip
        return Path(out.strip())

    def install(self, target: Path | str) -> None:
        """``pip install --no-deps`` of a wheel or a project folder into this environment (the
        project venv's pip, pointed at this interpreter; builds use the locked setuptools)."""
        done = subprocess.run(
            [sys.executable, "-m", "pip", "--python", str(self.python), "install", "-qq",
             "--no-deps", "--no-build-isolation", "--disable-pip-version-check", str(target)],
            capture_output=True, text=True, timeout=600,
        )  # fmt: skip
        assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]

    def run(self, *args: str | Path, timeout: float = 300) -> subprocess.CompletedProcess[str]:
        """Run a command of this environment in :attr:`cwd`, with a clean environment (no
        PYTHONPATH, the venv's bin/ first on PATH)."""
        env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
        env["PATH"] = f"{self.root / 'bin'}:{env.get('PATH', '')}"
        env["VIRTUAL_ENV"] = str(self.root)
        return subprocess.run(
            [str(a) for a in args], capture_output=True, text=True, timeout=timeout,
            cwd=self.cwd, env=env,
        )  # fmt: skip


def dependency_paths() -> list[Path]:
    """The project venv's site-packages, and the plain folder lines of its ``.pth`` files (a
    venv whose dependencies live in another venv's site-packages); ``import`` lines, such as
    the editable rliac's finder, are left out."""
    purelib = Path(sysconfig.get_paths()["purelib"])
    paths = [purelib]
    for pth in sorted(purelib.glob("*.pth")):
        for line in pth.read_text().splitlines():
            folder = line.strip()
            if folder and not line.startswith(("#", "import")) and Path(folder).is_dir():
                paths.append(Path(folder))
    return paths


def make_fresh_env(where: Path, wheel: Path) -> FreshEnv:
    """A new venv under ``where`` (outside the checkout) with ``wheel`` installed."""
    root = where / "venv"
    venv.create(root, with_pip=False)
    env = FreshEnv(root=root, cwd=where / "work")
    env.cwd.mkdir()
    env.site_packages().joinpath("rliac_deps.pth").write_text(
        "".join(f"{p}\n" for p in dependency_paths())
    )
    env.install(wheel)
    return env
