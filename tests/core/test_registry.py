"""The one registry type of every plug-in kind."""

from __future__ import annotations

import importlib.metadata
import warnings
from pathlib import Path
from typing import Any, ClassVar

import pytest

from rliac_data.errors import DatasetError, RliacError
from rliac_data.registry import PluginWarning, Registry


class Plugin:
    name: ClassVar[str] = ""


def test_register_get_names_and_the_name_attribute() -> None:
    reg: Registry[type[Plugin]] = Registry("plug-in")

    @reg.register("b")
    class B(Plugin):
        pass

    reg.add("a", Plugin)
    assert reg.get("b") is B and B.name == "b"
    assert reg.names() == ("a", "b") and list(reg) == ["a", "b"] and len(reg) == 2
    assert "a" in reg and "c" not in reg


def test_unknown_name_lists_the_known_ones_with_the_registry_error() -> None:
    reg: Registry[int] = Registry("widget", error=DatasetError)
    reg.add("one", 1)
    with pytest.raises(DatasetError, match=r"Unknown widget 'two'; expected one of: one"):
        reg.get("two")


def test_a_clash_is_an_error_but_the_same_object_again_is_not() -> None:
    reg: Registry[object] = Registry("thing")
    obj = object()
    reg.add("x", obj)
    reg.add("x", obj)
    with pytest.raises(RliacError, match="already registered"):
        reg.add("x", object())
    reg.remove("x")
    assert "x" not in reg


def test_lazy_entries_import_on_first_get_only() -> None:
    reg: Registry[object] = Registry("module")
    reg.lazy("json", "json")
    reg.lazy("dumps", "json:dumps")
    assert reg.names() == ("dumps", "json")
    import json

    assert reg.get("json") is json and reg.get("dumps") is json.dumps
    with pytest.raises(RliacError, match="already registered"):
        reg.lazy("json", "pickle")


# -- plug-ins by entry point -------------------------------------------------------------


def _entry_points(monkeypatch: pytest.MonkeyPatch, group: str, eps: list[tuple[str, str]]) -> None:
    """Make ``importlib.metadata.entry_points(group=group)`` return ``eps`` (name, value)."""
    real = importlib.metadata.entry_points
    fake = [importlib.metadata.EntryPoint(name, value, group) for name, value in eps]

    def entry_points(**params: Any) -> Any:
        if params.get("group") == group:
            return fake
        return real(**params)

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)


@pytest.fixture
def plugin_module(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """An importable module ``rliac_test_plugin`` with a plug-in class and a broken sibling."""
    (tmp_path / "rliac_test_plugin.py").write_text(
        "from typing import ClassVar\nclass Shape:\n    name: ClassVar[str] = ''\n    sides = 5\n"
    )
    (tmp_path / "rliac_test_broken.py").write_text("raise ImportError('needs libfoo')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    return "rliac_test_plugin"


def test_entry_points_join_after_the_builtins(
    plugin_module: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    reg: Registry[Any] = Registry("shape", group="rliac.test-shapes")
    reg.add("square", Plugin)
    _entry_points(monkeypatch, "rliac.test-shapes", [("pentagon", f"{plugin_module}:Shape")])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a good plug-in warns of nothing
        assert reg.names() == ("pentagon", "square")
    shape = reg.get("pentagon")
    assert shape.sides == 5 and shape.name == "pentagon"  # gets its name like @register
    assert "pentagon" in reg and reg.plugins() == {"pentagon": f"{plugin_module}:Shape"}


def test_a_broken_or_clashing_plugin_is_left_out_with_one_warning_each(
    plugin_module: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    reg: Registry[Any] = Registry("shape", error=DatasetError, group="rliac.test-shapes")
    reg.add("square", Plugin)
    reg.lazy("circle", "json")
    eps = [
        ("broken", "rliac_test_broken:Shape"),
        ("square", f"{plugin_module}:Shape"),
        ("circle", f"{plugin_module}:Shape"),
        ("missing", f"{plugin_module}:NoSuchName"),
    ]
    _entry_points(monkeypatch, "rliac.test-shapes", eps)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert reg.names() == ("circle", "square")
        reg.names()  # loaded once: no second round of warnings
    lines = [str(w.message) for w in caught if issubclass(w.category, PluginWarning)]
    assert len(lines) == 4 and all("\n" not in line for line in lines)
    assert "'broken'" in lines[0] and "failed to import (ImportError: needs libfoo)" in lines[0]
    assert "'square'" in lines[1] and "taken by a built-in" in lines[1]
    assert "'circle'" in lines[2] and "taken by a built-in" in lines[2]
    assert "'missing'" in lines[3] and "AttributeError" in lines[3]
    assert reg.get("square") is Plugin
    with pytest.raises(DatasetError, match="Unknown shape 'broken'; expected one of: circle"):
        reg.get("broken")


def test_a_builtin_registered_after_the_scan_wins(
    plugin_module: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    reg: Registry[Any] = Registry("shape", group="rliac.test-shapes")
    _entry_points(monkeypatch, "rliac.test-shapes", [("square", f"{plugin_module}:Shape")])
    assert reg.names() == ("square",) and reg.get("square").sides == 5
    with pytest.warns(PluginWarning, match="'square'.*taken by a built-in"):
        reg.add("square", Plugin)
    assert reg.get("square") is Plugin and reg.plugins() == {}
    reg.refresh()
    with pytest.warns(PluginWarning, match="taken by a built-in"):
        assert reg.names() == ("square",)


def test_registry_without_group_reads_no_entry_points(monkeypatch: pytest.MonkeyPatch) -> None:
    def fail(**_: Any) -> Any:
        raise AssertionError("entry points read")

    monkeypatch.setattr(importlib.metadata, "entry_points", fail)
    reg: Registry[int] = Registry("widget")
    reg.add("one", 1)
    assert reg.names() == ("one",) and "two" not in reg
