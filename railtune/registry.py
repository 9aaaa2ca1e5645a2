"""Registries by name, and plugins from other installed packages (the ``railtune.plugins`` entry points).

A :class:`Registry` maps names (and documented aliases) to declarations — vehicles, controller families,
metrics — each with the provider that declared it. A duplicate name is an error naming both providers;
an unknown name is an error listing the valid ones and suggesting the nearest.

Plugins: an installed distribution declares, in its ``pyproject.toml``::

    [project.entry-points."railtune.plugins"]
    my_vehicles = "my_package.railtune_plugin:register"

The first lookup in any registry loads every entry point of the group (``importlib.metadata``, the
ecosystem's convention, as pytest's ``pytest11``): the object is imported and, if callable, called with no
arguments; it registers its declarations through the public functions
(:func:`railtune.controllers.registry.register_family`, :func:`railtune.models.registry.register_vehicle`).
What each plugin registered is recorded (``railtune plugins`` lists it with the distribution and version).
Set ``RAILTUNE_DISABLE_PLUGIN_AUTOLOAD=1`` (or pass ``--no-plugins`` to the CLI) to load none. Nothing a
study file says can import code: it names registry keys only.
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Generic, TypeVar

from railtune.errors import ParameterError, RailtuneError

__all__ = ["Registry", "PluginRecord", "ENTRY_POINT_GROUP", "DISABLE_ENV", "load_plugins", "plugin_records",
           "plugins_disabled", "BUILTIN", "choices_text"]

ENTRY_POINT_GROUP = "railtune.plugins"
DISABLE_ENV = "RAILTUNE_DISABLE_PLUGIN_AUTOLOAD"
#: Provider name of the declarations shipped with railtune.
BUILTIN = "railtune"

T = TypeVar("T")


@dataclass
class PluginRecord:
    """One entry point of the plugin group: where it came from and what it registered (or why it failed)."""

    name: str
    value: str
    distribution: str
    version: str
    registered: list[str] = field(default_factory=list)
    error: str = ""


_state = threading.local()
_lock = threading.RLock()
_loaded = False
_records: list[PluginRecord] = []


def _current_provider() -> str:
    return getattr(_state, "provider", BUILTIN)


@contextlib.contextmanager
def _providing(record: PluginRecord) -> Iterator[None]:
    prev = getattr(_state, "provider", BUILTIN)
    prev_rec = getattr(_state, "record", None)
    _state.provider = f"{record.distribution} {record.version} ({record.name})"
    _state.record = record
    try:
        yield
    finally:
        _state.provider = prev
        _state.record = prev_rec


@contextlib.contextmanager
def _builtin_provider() -> Iterator[None]:
    """Declarations made here are railtune's own, even when a plugin's lookup triggered them."""
    prev = getattr(_state, "provider", BUILTIN)
    prev_rec = getattr(_state, "record", None)
    _state.provider, _state.record = BUILTIN, None
    try:
        yield
    finally:
        _state.provider, _state.record = prev, prev_rec


def choices_text(names: list[str]) -> str:
    """"A", "A or B", "one of A, B, C": the valid names in an error message."""
    if len(names) == 1:
        return names[0]
    if len(names) == 2:
        return f"{names[0]} or {names[1]}"
    return "one of " + ", ".join(names)


def plugins_disabled() -> bool:
    return os.environ.get(DISABLE_ENV, "").strip().lower() not in ("", "0", "false", "no")


def load_plugins(force: bool = False) -> list[PluginRecord]:
    """Load every ``railtune.plugins`` entry point once (module docstring); returns the records.

    A plugin that fails to import or register is recorded with its error and skipped (the CLI's
    ``railtune plugins`` shows it); the rest of railtune keeps working.
    """
    global _loaded
    with _lock:
        if _loaded and not force:
            return list(_records)
        _loaded = True
        if plugins_disabled():
            return list(_records)
        from importlib.metadata import entry_points

        for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
            dist = getattr(ep, "dist", None)
            rec = PluginRecord(ep.name, ep.value, getattr(dist, "name", "?") if dist else "?",
                               getattr(dist, "version", "?") if dist else "?")
            if any(r.name == rec.name and r.value == rec.value for r in _records):
                continue
            _records.append(rec)
            with _providing(rec):
                try:
                    obj = ep.load()
                    if callable(obj):
                        obj()
                except Exception as exc:  # a broken plugin must not break railtune: recorded, shown by the CLI
                    rec.error = f"{type(exc).__name__}: {exc}"
        return list(_records)


def plugin_records() -> list[PluginRecord]:
    """The plugins loaded so far (loading them first unless disabled)."""
    return load_plugins()


def _reset_plugins_for_tests() -> None:
    global _loaded
    with _lock:
        _loaded = False
        _records.clear()


class Registry(Generic[T]):
    """Name → declaration, with aliases, providers and plugin autoloading (module docstring).

    ``what`` names the kind of declaration in messages ("controller family", "vehicle") and ``error_name``
    the parameter an unknown name is reported as (``controller``, ``model``); ``builtins`` is a
    function registering the built-in declarations, called on first use (so importing the registry module
    costs nothing and there is no import cycle with the modules declaring them).
    """

    def __init__(self, what: str, builtins: Callable[[], None] | None = None, error_name: str | None = None) -> None:
        self.what = what
        #: the parameter name an unknown-name error reports (e.g. ``controller``, ``model``)
        self.error_name = error_name or what.replace(" ", "_")
        self._items: dict[str, T] = {}
        self._aliases: dict[str, str] = {}
        self._providers: dict[str, str] = {}
        self._builtins = builtins
        self._ready = builtins is None

    def _ensure(self, plugins: bool = True) -> None:
        if not self._ready:
            with _lock:
                if not self._ready:
                    self._ready = True
                    if self._builtins is not None:
                        with _builtin_provider():
                            self._builtins()
        if plugins:
            load_plugins()

    def builtin(self, name: str) -> T | None:
        """The built-in declaration ``name`` without loading plugins (``None`` when absent) — for lookups at
        import time, which must not import plugin code while railtune itself is being imported."""
        self._ensure(plugins=False)
        return self._items.get(self._aliases.get(name, name))

    def register(self, name: str, item: T, aliases: tuple[str, ...] = (), replace: bool = False) -> T:
        """Add ``item`` under ``name`` (and ``aliases``); a taken name raises unless ``replace``."""
        if not isinstance(name, str) or not name or name != name.strip():
            raise ParameterError(f"{self.what} name", name, "a non-empty name without surrounding spaces")
        provider = _current_provider()
        for key in (name, *aliases):
            owner = self._items.get(key) is not None and key or self._aliases.get(key)
            if owner and not replace:
                raise RailtuneError(f"{self.what} {key!r} is declared twice: by {self._providers[owner]} and by "
                                    f"{provider}")
        self._items[name] = item
        self._providers[name] = provider
        for a in aliases:
            self._aliases[a] = name
        rec = getattr(_state, "record", None)
        if rec is not None:
            rec.registered.append(f"{self.what} {name}")
        return item

    def unregister(self, name: str) -> None:
        """Remove a declaration (tests, interactive sessions)."""
        self._items.pop(name, None)
        self._providers.pop(name, None)
        for a in [a for a, n in self._aliases.items() if n == name]:
            del self._aliases[a]

    def canonical(self, name: str) -> str:
        """The registered name for ``name`` or one of its aliases (raises for an unknown name)."""
        self._ensure()
        if name in self._items:
            return name
        if isinstance(name, str) and name in self._aliases:
            return self._aliases[name]
        from railtune.params import suggest

        hint = suggest(str(name), self.names())
        raise ParameterError(self.error_name, name, choices_text(self.names()), hint)

    def get(self, name: str) -> T:
        return self._items[self.canonical(name)]

    def __getitem__(self, name: str) -> T:
        return self.get(name)

    def __contains__(self, name: object) -> bool:
        self._ensure()
        return name in self._items or name in self._aliases

    def names(self) -> list[str]:
        self._ensure()
        return list(self._items)

    def items(self) -> list[tuple[str, T]]:
        self._ensure()
        return list(self._items.items())

    def provider(self, name: str) -> str:
        return self._providers[self.canonical(name)]

    def aliases(self, name: str) -> tuple[str, ...]:
        canon = self.canonical(name)
        return tuple(a for a, n in self._aliases.items() if n == canon)

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())

    def __repr__(self) -> str:
        return f"Registry({self.what!r}, {self.names() if self._ready else '...'})"


def as_mapping(registry: Registry[T], select: Callable[[T], bool] | None = None) -> dict[str, T]:
    """A plain dict view (name → item) of ``registry``, optionally filtered."""
    return {k: v for k, v in registry.items() if select is None or select(v)}
