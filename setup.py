"""Package discovery only; all metadata lives in pyproject.toml.

``converters/`` and ``annotations/`` install as ``rliac_data.converters`` and
``rliac_data.annotations`` (``[tool.setuptools] package-dir``), which
``packages.find`` cannot express, so the package list is computed here. Data
folders (message definitions, TOML profiles) are listed as namespace
packages so setuptools ships their files without ambiguity.

Wheels and sdists also record the git commit they were built from
(``rliac_data/_commit.txt``, read by ``rliac-data --version``); a wheel built
from an sdist keeps the sdist's.
"""

import importlib.util
from pathlib import Path

from setuptools import find_namespace_packages, setup
from setuptools.command.build_py import build_py
from setuptools.command.sdist import sdist

_spec = importlib.util.spec_from_file_location("_rliac_version", "rliac_data/version.py")
assert _spec is not None and _spec.loader is not None
version = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(version)  # stdlib only: no dependency needs to be installed to build


def _record_commit(package_dir: Path) -> None:
    found = version.commit()
    if found:
        (package_dir / version.COMMIT_FILE).write_text(found + "\n")


class BuildPy(build_py):
    def run(self) -> None:
        super().run()
        if not getattr(self, "editable_mode", False):  # an editable install asks git itself
            _record_commit(Path(self.build_lib) / "rliac_data")


class Sdist(sdist):
    def make_release_tree(self, base_dir: str, files: list[str]) -> None:
        super().make_release_tree(base_dir, files)
        _record_commit(Path(base_dir) / "rliac_data")


MAPPED = {"converters": "rliac_data.converters", "annotations": "rliac_data.annotations"}
SKIP = ["*.__pycache__", "*.__pycache__.*"]

packages = find_namespace_packages(
    include=["rliac_data", "rliac_data.*", "rliac_eval", "rliac_eval.*"], exclude=SKIP
)
for folder, name in MAPPED.items():
    found = find_namespace_packages(include=[folder, folder + ".*"], exclude=SKIP)
    packages += [name + p[len(folder) :] for p in found]

setup(packages=sorted(packages), cmdclass={"build_py": BuildPy, "sdist": Sdist})
