"""Every name a module's ``__all__`` lists exists, so ``from module import *`` works."""

from __future__ import annotations

import importlib
import pkgutil

import pytest

import rliac_data
import rliac_eval


def _modules() -> list[str]:
    names = []
    for package in (rliac_data, rliac_eval):
        names.append(package.__name__)
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            names.append(info.name)
    return sorted(names)


@pytest.mark.parametrize("name", _modules())
def test_all_names_exist(name: str) -> None:
    module = importlib.import_module(name)
    missing = [n for n in getattr(module, "__all__", ()) if not hasattr(module, n)]
    assert not missing, f"{name}.__all__ lists names it does not define: {missing}"
