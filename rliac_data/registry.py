"""One registry type for every plug-in kind: converters, native writers, methods, ...

A :class:`Registry` maps names to plug-ins of one kind. A plug-in joins it
with the :meth:`Registry.register` decorator (or :meth:`Registry.add`), or
lazily by import path (:meth:`Registry.lazy`), so that listing the names, as
``--help`` does, imports nothing heavy, and a registration never depends on
the order in which modules happen to be imported::

    from rliac_data.registry import Registry

    SHAPES: Registry[type] = Registry("shape")

    @SHAPES.register("square")
    class Square: ...

    SHAPES.lazy("circle", "mypackage.circle:Circle")   # imported on first get()
    SHAPES.get("square"), SHAPES.names()               # (Square, ('circle', 'square'))

A class registered with the decorator gets its registry name in its ``name``
attribute when it declares one (``name: ClassVar[str]``).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator
from typing import Generic, TypeVar

from rliac_data.errors import RliacError

T = TypeVar("T")
P = TypeVar("P")


class Registry(Generic[T]):
    """Plug-ins of one kind, by name.

    Args:
        kind: what the plug-ins are, for messages (``"saliency method"``).
        error: exception raised for an unknown or clashing name.
    """

    def __init__(self, kind: str, *, error: type[RliacError] = RliacError) -> None:
        self.kind = kind
        self.error = error
        self._items: dict[str, T] = {}
        self._lazy: dict[str, str] = {}

    def register(self, name: str) -> Callable[[P], P]:
        """Decorator adding the decorated object under ``name``."""

        def decorate(obj: P) -> P:
            if isinstance(obj, type) and "name" in _annotations(obj):
                obj.name = name  # type: ignore[attr-defined]
            self.add(name, obj)  # type: ignore[arg-type]
            return obj

        return decorate

    def add(self, name: str, obj: T) -> T:
        """Add ``obj`` under ``name``; re-adding the same object is a no-op.

        Raises:
            RliacError (the registry's ``error``): ``name`` holds another object.
        """
        held = self._items.get(name)
        if held is not None and held is not obj:
            msg = f"{self.kind} {name!r} is already registered ({_describe(held)})"
            raise self.error(msg)
        self._items[name] = obj
        self._lazy.pop(name, None)
        return obj

    def lazy(self, name: str, target: str) -> None:
        """Add ``name`` as ``"module"`` or ``"module:attribute"``, imported on first :meth:`get`."""
        if name in self._items:
            msg = f"{self.kind} {name!r} is already registered ({_describe(self._items[name])})"
            raise self.error(msg)
        self._lazy[name] = target

    def get(self, name: str) -> T:
        """The plug-in registered as ``name``.

        Raises:
            RliacError (the registry's ``error``): unknown name; the message
                lists the known ones.
        """
        if name in self._items:
            return self._items[name]
        target = self._lazy.get(name)
        if target is None:
            known = ", ".join(self.names()) or "none"
            msg = f"Unknown {self.kind} {name!r}; expected one of: {known}"
            raise self.error(msg)
        module_name, _, attribute = target.partition(":")
        module = importlib.import_module(module_name)
        obj: T = getattr(module, attribute) if attribute else module  # type: ignore[assignment]
        # The module may have registered the object itself while importing.
        return self._items.get(name) or self.add(name, obj)

    def remove(self, name: str) -> None:
        """Forget ``name`` (a test's temporary plug-in, say); unknown names are ignored."""
        self._items.pop(name, None)
        self._lazy.pop(name, None)

    def names(self) -> tuple[str, ...]:
        """Registered names, sorted."""
        return tuple(sorted({*self._items, *self._lazy}))

    def __contains__(self, name: object) -> bool:
        return name in self._items or name in self._lazy

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}: {', '.join(self.names())})"


def _annotations(cls: type) -> set[str]:
    names: set[str] = set()
    for klass in cls.__mro__:
        names.update(getattr(klass, "__annotations__", {}))
    return names


def _describe(obj: object) -> str:
    return getattr(obj, "__qualname__", None) or getattr(obj, "__name__", None) or repr(obj)


__all__ = ["Registry"]
