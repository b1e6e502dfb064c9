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

A registry made with a ``group`` also holds the plug-ins other installed
distributions declare as :mod:`importlib.metadata` entry points of that group
(``rliac.methods``, ``rliac.generators``, ...; see docs/plugins.md)::

    [project.entry-points."rliac.methods"]
    mine = "my_package.saliency:MyMethod"

They are loaded once, the first time the registry is listed or asked for a
name it does not hold, after the built-ins. A plug-in that fails to import, or
whose name is already taken (by a built-in or by an earlier plug-in), is left
out with one :class:`PluginWarning` line naming it: built-ins win.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import warnings
from collections.abc import Callable, Iterator
from typing import Generic, TypeVar

from rliac_data.errors import RliacError, RliacWarning

T = TypeVar("T")
P = TypeVar("P")


class PluginWarning(RliacWarning):
    """An installed plug-in was left out (it failed to import, or its name is taken)."""


class Registry(Generic[T]):
    """Plug-ins of one kind, by name.

    Args:
        kind: what the plug-ins are, for messages (``"saliency method"``).
        error: exception raised for an unknown or clashing name.
        group: the entry-point group whose plug-ins join (``"rliac.methods"``);
            None: built-ins only.
    """

    def __init__(
        self, kind: str, *, error: type[RliacError] = RliacError, group: str | None = None
    ) -> None:
        self.kind = kind
        self.error = error
        self.group = group
        self._items: dict[str, T] = {}
        self._lazy: dict[str, str] = {}
        self._plugins: dict[str, str] = {}  # name -> where it came from, for messages
        self._scanned = group is None

    def register(self, name: str) -> Callable[[P], P]:
        """Decorator adding the decorated object under ``name``."""

        def decorate(obj: P) -> P:
            _set_name(obj, name)
            self.add(name, obj)  # type: ignore[arg-type]
            return obj

        return decorate

    def add(self, name: str, obj: T) -> T:
        """Add ``obj`` under ``name``; re-adding the same object is a no-op.

        A plug-in already loaded under ``name`` gives way (built-ins win).

        Raises:
            RliacError (the registry's ``error``): ``name`` holds another object.
        """
        self._yield_to_builtin(name)
        held = self._items.get(name)
        if held is not None and held is not obj:
            msg = f"{self.kind} {name!r} is already registered ({_describe(held)})"
            raise self.error(msg)
        self._items[name] = obj
        self._lazy.pop(name, None)
        return obj

    def lazy(self, name: str, target: str) -> None:
        """Add ``name`` as ``"module"`` or ``"module:attribute"``, imported on first :meth:`get`."""
        self._yield_to_builtin(name)
        if name in self._items:
            msg = f"{self.kind} {name!r} is already registered ({_describe(self._items[name])})"
            raise self.error(msg)
        self._lazy[name] = target

    def plugins(self) -> dict[str, str]:
        """Name -> origin (``"module:attr (distribution)"``) of the loaded entry-point plug-ins."""
        self._scan()
        return dict(self._plugins)

    def refresh(self) -> None:
        """Forget the loaded plug-ins; the next listing loads the group's entry points again.

        For a long-lived process after installing a plug-in, and for tests.
        """
        for name in self._plugins:
            self._items.pop(name, None)
        self._plugins.clear()
        self._scanned = self.group is None

    def _scan(self) -> None:
        """Load the entry points of :attr:`group` once (the built-ins are registered by then)."""
        if self._scanned:
            return
        self._scanned = True
        for ep in importlib.metadata.entry_points(group=self.group or ""):
            dist = getattr(ep, "dist", None)
            origin = ep.value + (f" ({dist.name})" if dist is not None else "")
            if ep.name in self._items or ep.name in self._lazy:
                taken = "a built-in" if ep.name not in self._plugins else "another plug-in"
                self._leave_out(ep.name, origin, f"the name is taken by {taken}")
                continue
            try:
                obj = ep.load()
            except Exception as err:  # any error of foreign code: leave it out, go on
                self._leave_out(
                    ep.name, origin, f"it failed to import ({type(err).__name__}: {err})"
                )
                continue
            _set_name(obj, ep.name)
            self._items[ep.name] = obj
            self._plugins[ep.name] = origin

    def _yield_to_builtin(self, name: str) -> None:
        origin = self._plugins.pop(name, None)
        if origin is not None:
            del self._items[name]
            self._leave_out(name, origin, "the name is taken by a built-in")

    def _leave_out(self, name: str, origin: str, why: str) -> None:
        msg = f"{self.kind} plug-in {name!r} from {self.group} ({origin}) left out: {why}"
        warnings.warn(msg, PluginWarning, stacklevel=4)

    def get(self, name: str) -> T:
        """The plug-in registered as ``name``.

        Raises:
            RliacError (the registry's ``error``): unknown name; the message
                lists the known ones.
        """
        if name in self._items:
            return self._items[name]
        if name not in self._lazy:
            self._scan()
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
        self._plugins.pop(name, None)

    def names(self) -> tuple[str, ...]:
        """Registered names (built-ins and loaded plug-ins), sorted."""
        self._scan()
        return tuple(sorted({*self._items, *self._lazy}))

    def __contains__(self, name: object) -> bool:
        if name in self._items or name in self._lazy:
            return True
        self._scan()
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}: {', '.join(self.names())})"


def _set_name(obj: object, name: str) -> None:
    if isinstance(obj, type) and "name" in _annotations(obj):
        obj.name = name  # type: ignore[attr-defined]


def _annotations(cls: type) -> set[str]:
    names: set[str] = set()
    for klass in cls.__mro__:
        names.update(getattr(klass, "__annotations__", {}))
    return names


def _describe(obj: object) -> str:
    return getattr(obj, "__qualname__", None) or getattr(obj, "__name__", None) or repr(obj)


__all__ = ["PluginWarning", "Registry"]
