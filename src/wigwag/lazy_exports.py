"""A package's API names imported on first access (PEP 562), so that importing the
package does not import every module its names come from."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, namespace: dict[str, Any], lazy: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of ``package`` (whose globals are ``namespace``)
    for the names in ``lazy``, each mapped to the module that holds it.

    A name is imported when first asked for and kept in ``namespace``, so later lookups
    are plain attribute reads. Any other name raises AttributeError, which lets
    ``from package import submodule`` fall back to importing the submodule."""

    def attribute(name: str) -> Any:
        module = lazy.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value
        return value

    def names() -> list[str]:
        return sorted({*namespace, *lazy})

    return attribute, names
