"""Package discovery only; all metadata lives in pyproject.toml.

``converters/`` and ``annotations/`` install as ``rliac_data.converters`` and
``rliac_data.annotations`` (``[tool.setuptools] package-dir``), which
``packages.find`` cannot express, so the package list is computed here.
"""

from setuptools import find_packages, setup

MAPPED = {"converters": "rliac_data.converters", "annotations": "rliac_data.annotations"}

packages = find_packages(include=["rliac_data", "rliac_data.*", "rliac_eval", "rliac_eval.*"])
for folder, name in MAPPED.items():
    packages += [name + p[len(folder) :] for p in find_packages(include=[folder, folder + ".*"])]

setup(packages=sorted(packages))
