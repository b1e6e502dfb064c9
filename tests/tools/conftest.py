"""The scripts of tools/ run from a checkout and are not installed: load them by path."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

TOOLS = Path(__file__).resolve().parents[2] / "tools"


def load_tool(name: str) -> ModuleType:
    """Module of ``tools/<name>.py``, imported once as ``rliac_tools_<name>``."""
    module_name = f"rliac_tools_{name}"
    if module_name in sys.modules:
        return sys.modules[module_name]
    spec = importlib.util.spec_from_file_location(module_name, TOOLS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module  # dataclasses look their module up here
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def docs_tool() -> ModuleType:
    """``tools/docs.py``."""
    return load_tool("docs")


@pytest.fixture(scope="session")
def contracts() -> ModuleType:
    """``tools/import_contracts.py``."""
    return load_tool("import_contracts")


@pytest.fixture(scope="session")
def lock_tool() -> ModuleType:
    """``tools/lock.py``."""
    return load_tool("lock")
