"""The one registry type of every plug-in kind."""

from __future__ import annotations

from typing import ClassVar

import pytest

from rliac_data.errors import DatasetError, RliacError
from rliac_data.registry import Registry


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
