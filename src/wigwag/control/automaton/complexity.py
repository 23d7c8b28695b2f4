"""The JSON complexity score of an automaton, the measure Ferrati's thesis uses to compare
automata (seed 001, docs/seeds.md)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["json_complexity"]


def json_complexity(value: Any, d: float = 1.05) -> float:
    """The JSON complexity score (the thesis' appendix A.1), computed as its JavaScript
    does.

    Strings, numbers and null score 1; an array scores 1 + the mean score of its items;
    an object scores what the array of its values scores; every level multiplies by the
    depth factor ``d``. As in the listing, an object's values are scored with the default
    ``d`` = 1.05 whatever ``d`` was passed (the recursive call omits it), and booleans
    (which the listing does not handle) raise ValueError. The seed's warehouse file scores
    3.72.
    """
    if isinstance(value, bool):
        raise ValueError(f"Couldn't get complexity of {value!r}")
    if value is None or isinstance(value, str | int | float):
        return d * 1
    if isinstance(value, list | tuple):
        total = 0.0
        for item in value:
            total = total + json_complexity(item, d)
        return d * (total / (len(value) or 1) + 1)
    if isinstance(value, Mapping):
        return d * json_complexity(list(value.values()))
    raise ValueError(f"Couldn't get complexity of {value!r}")
