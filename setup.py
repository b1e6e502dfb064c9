"""Package discovery only; all metadata lives in pyproject.toml.

``converters/`` and ``annotations/`` install as ``rliac_data.converters`` and
``rliac_data.annotations`` (``[tool.setuptools] package-dir``), which
``packages.find`` cannot express, so the package list is computed here. Data
folders (message definitions, TOML profiles) are listed as namespace
packages so setuptools ships their files without ambiguity.
"""

from setuptools import find_namespace_packages, setup

MAPPED = {"converters": "rliac_data.converters", "annotations": "rliac_data.annotations"}
SKIP = ["*.__pycache__", "*.__pycache__.*"]

packages = find_namespace_packages(
    include=["rliac_data", "rliac_data.*", "rliac_eval", "rliac_eval.*"], exclude=SKIP
)
for folder, name in MAPPED.items():
    found = find_namespace_packages(include=[folder, folder + ".*"], exclude=SKIP)
    packages += [name + p[len(folder) :] for p in found]

setup(packages=sorted(packages))
