"""One way to build things by name: a :class:`Registry` of lazy ``"module:Attribute"`` entries.

Robots, estimators, sources, model-file formats and configuration kinds are each one
registry. An entry is either an object or a string ``"package.module:Attribute"`` (dots in
the attribute reach nested names, ``"mod:Class.load"``) that is imported the first time it
is looked up, so listing names imports nothing heavy (the ROS 2 robot needs cyclonedds).
Looking up an unknown name raises one error everywhere, built by :meth:`Registry.unknown`:

    unknown robot 'sym' (did you mean 'sim'? known robots: log, ros2, sim)

Plug-ins add entries with :meth:`Registry.register`.
"""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Iterator
from typing import Any, Generic, TypeVar

from wigwag.errors import ConfigError, WigwagError

__all__ = ["Registry", "load_target"]

T = TypeVar("T")


def load_target(target: str) -> Any:
    """The object a ``"package.module:Attribute"`` string names, importing the module.

    Raises ImportError when the module cannot be imported and AttributeError when it has
    no such attribute (a broken entry is a bug, not a user's mistake).
    """
    module_name, sep, attribute = target.partition(":")
    if not sep or not module_name or not attribute:
        raise ValueError(f"a registry target is 'package.module:Attribute', got {target!r}")
    found: Any = importlib.import_module(module_name)
    for part in attribute.split("."):
        found = getattr(found, part)
    return found


def _target_of(value: object) -> str | None:
    """The ``"module:Qualname"`` string a lazy entry for ``value`` would hold, if any."""
    module = getattr(value, "__module__", None)
    qualname = getattr(value, "__qualname__", None)
    return f"{module}:{qualname}" if module and qualname else None


class Registry(Generic[T]):
    """Named entries of one kind (``kind`` is the singular a message uses: "robot").

    Entries keep their registration order (:meth:`items` walks them in it, which ordered
    lookups such as sniffing a source rely on); :meth:`names` lists them sorted. ``error``
    is the exception an unknown name raises (a :class:`~wigwag.errors.ConfigError` unless
    the registry's callers promised another).
    """

    def __init__(
        self, kind: str, *, plural: str | None = None, error: type[WigwagError] = ConfigError
    ) -> None:
        self.kind = kind
        self.plural = plural or f"{kind}s"
        self.error = error
        self._entries: dict[str, T | str] = {}

    def register(self, name: str, target: T | str, *, before: str | None = None) -> None:
        """Add ``target`` (an object, or a lazy ``"module:Attribute"`` string) as ``name``,
        last in order or just ahead of the entry ``before`` (for ordered lookups whose last
        entry catches everything).

        Registering the same target again is harmless, and so is registering an object
        under the name whose lazy string points at it (a class decorated with its own
        registration, say). Raises ValueError when another target already holds ``name``.
        """
        known = self._entries.get(name)
        if known is not None and known is not target and known != target:
            if not (isinstance(known, str) and known == _target_of(target)):
                raise ValueError(f"{self.kind} {name!r} is already registered by {known!r}")
            if isinstance(known, str) and not isinstance(target, str):
                # The object itself stands in for its lazy name from now on.
                self._entries[name] = target
            return
        if before is None or name in self._entries:
            self._entries[name] = target
            return
        if before not in self._entries:
            raise self.unknown(before)
        entries = list(self._entries.items())
        at = [key for key, _ in entries].index(before)
        self._entries = dict([*entries[:at], (name, target), *entries[at:]])

    def copy(self) -> Registry[T]:
        """A registry of the same kind holding the same entries (for tests that register
        plug-ins and throw them away)."""
        twin: Registry[T] = Registry(self.kind, plural=self.plural, error=self.error)
        twin._entries = dict(self._entries)
        return twin

    def names(self) -> list[str]:
        """The registered names, sorted; nothing is imported."""
        return sorted(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __len__(self) -> int:
        return len(self._entries)

    def __iter__(self) -> Iterator[str]:
        """The names in registration order."""
        return iter(self._entries)

    def get(self, name: str) -> T:
        """The entry ``name``, imported if it is lazy; raises :attr:`error` (see
        :meth:`unknown`) for a name nobody registered."""
        if name not in self._entries:
            raise self.unknown(name)
        entry = self._entries[name]
        if isinstance(entry, str):
            loaded: T = load_target(entry)
            self._entries[name] = loaded
            return loaded
        return entry

    def create(self, name: str, **options: Any) -> Any:
        """The entry ``name`` called with keyword ``options`` (entries that are factories)."""
        return self.get(name)(**options)  # type: ignore[operator]

    def items(self) -> Iterator[tuple[str, T]]:
        """``(name, entry)`` in registration order, importing each entry as it is reached."""
        for name in list(self._entries):
            yield name, self.get(name)

    def unknown(self, name: str) -> WigwagError:
        """The error for an unknown ``name``: a did-you-mean hint when one is close, and
        every known name."""
        close = difflib.get_close_matches(name, self._entries, n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        return self.error(
            f"unknown {self.kind} {name!r} ({hint}known {self.plural}: {', '.join(self.names())})"
        )
