"""The automaton file format (seed 001, docs/seeds.md): the typed schema, its parser, and
the syntax of the symbols a transition fires ``with`` (names, and ranges such as ``A-Z``).

:mod:`wigwag.control.automaton` describes the keys and what they mean;
:func:`~wigwag.control.automaton.load_automaton` loads a file into a validated machine.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from wigwag.config import LineMap, load_document, load_model

__all__ = ["ACTION_TYPES", "ActionSpec", "AutomatonSpec", "Coordinate", "MessageSpec", "Transition"]

#: Every action ``type`` an automaton file may name.
ACTION_TYPES = ("none", "set_navigation_goal", "send_message", "velocity", "stop", "cancel", "run_macro")
# Actions whose result the automaton waits for (the robot returns a Task for them).
_WAITING = frozenset({"set_navigation_goal", "send_message"})
# The keys each action type takes besides ``type``.
_ACTION_KEYS: dict[str, frozenset[str]] = {
    "none": frozenset(),
    "set_navigation_goal": frozenset({"coordinate"}),
    "send_message": frozenset({"message"}),
    "velocity": frozenset({"linear", "angular"}),
    "stop": frozenset(),
    "cancel": frozenset(),
    "run_macro": frozenset({"macro"}),
}
_REQUIRED_KEYS: dict[str, frozenset[str]] = {
    "set_navigation_goal": frozenset({"coordinate"}),
    "send_message": frozenset({"message"}),
    "run_macro": frozenset({"macro"}),
}
# The placeholder an action's strings may hold, replaced by the symbol that fired it.
_WITH = "$with"


# --------------------------------------------------------------------------- configuration


class Coordinate(BaseModel):
    """A navigation goal: a named waypoint, or x, y (metres) and an optional yaw (radians).

    Written as a string (``"$with"``, ``"dock"``), ``[x, y]``, ``[x, y, yaw]`` or a mapping.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    x: float | None = Field(default=None, allow_inf_nan=False)
    y: float | None = Field(default=None, allow_inf_nan=False)
    yaw: float | None = Field(default=None, allow_inf_nan=False)
    waypoint: str | None = Field(default=None, min_length=1)

    @model_validator(mode="before")
    @classmethod
    def _short_forms(cls, data: Any) -> Any:
        if isinstance(data, str):
            return {"waypoint": data}
        if isinstance(data, list | tuple):
            if len(data) not in (2, 3):
                raise ValueError(f"a coordinate list is [x, y] or [x, y, yaw], got {len(data)} values")
            return dict(zip(("x", "y", "yaw"), data, strict=False))
        return data

    @model_validator(mode="after")
    def _waypoint_or_position(self) -> Coordinate:
        has_position = self.x is not None or self.y is not None or self.yaw is not None
        if self.waypoint is not None and has_position:
            raise ValueError("give either a waypoint name or x, y (and yaw), not both")
        if self.waypoint is None and (self.x is None or self.y is None):
            raise ValueError("a coordinate needs a waypoint name, or both x and y")
        return self


class MessageSpec(BaseModel):
    """A message to publish: its ROS type (kept as written), topic and field values."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    type: str = Field(min_length=1, description="Message type, e.g. std_msgs.msg.String.")
    topic: str = Field(min_length=1)
    fields: dict[str, Any] = Field(default_factory=dict)


class ActionSpec(BaseModel):
    """What a transition (or an ``always`` symbol) does; a bare string is shorthand for
    ``{type: <string>}`` (``stop``, ``cancel``, ``none``)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    type: str
    coordinate: Coordinate | None = None
    message: MessageSpec | None = None
    linear: float | None = Field(default=None, allow_inf_nan=False, description="m/s, forward positive.")
    angular: float | None = Field(default=None, allow_inf_nan=False, description="rad/s, CCW positive.")
    macro: str | None = Field(default=None, min_length=1, description="A name from the macros table.")

    @model_validator(mode="before")
    @classmethod
    def _shorthand(cls, data: Any) -> Any:
        return {"type": data} if isinstance(data, str) else data

    @field_validator("type")
    @classmethod
    def _known_type(cls, value: str) -> str:
        if value not in ACTION_TYPES:
            close = difflib.get_close_matches(value, ACTION_TYPES, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(f"unknown action type {value!r}{hint}; known: {', '.join(ACTION_TYPES)}")
        return value

    @model_validator(mode="after")
    def _keys_fit_type(self) -> ActionSpec:
        given = {
            key
            for key in ("coordinate", "message", "linear", "angular", "macro")
            if getattr(self, key) is not None
        }
        allowed = _ACTION_KEYS[self.type]
        extra = sorted(given - allowed)
        if extra:
            takes = f"takes {', '.join(sorted(allowed))}" if allowed else "takes no other keys"
            raise ValueError(
                f"{', '.join(map(repr, extra))} does not belong to a {self.type} action ({takes})"
            )
        missing = sorted(_REQUIRED_KEYS.get(self.type, frozenset()) - given)
        if missing:
            raise ValueError(f"a {self.type} action needs {', '.join(map(repr, missing))}")
        return self

    @property
    def waits(self) -> bool:
        """True when the automaton waits for this action's result before taking input."""
        return self.type in _WAITING


def _as_symbols(value: Any) -> Any:
    # YAML reads `with: 5` as a number; a digit gesture is meant.
    if isinstance(value, int) and not isinstance(value, bool):
        return (str(value),)
    if isinstance(value, str):
        return (value,)
    if isinstance(value, list):
        return tuple(str(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in value)
    return value


class Transition(BaseModel):
    """``from`` a state ``to`` a state ``with`` a symbol, doing ``action``."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    source: str = Field(alias="from", min_length=1)
    dest: str = Field(alias="to", min_length=1)
    trigger: tuple[str, ...] = Field(
        alias="with", min_length=1, description="A name, a range such as A-Z or 0-9, or a list of those."
    )
    action: ActionSpec | None = None

    @field_validator("trigger", mode="before")
    @classmethod
    def _listify(cls, value: Any) -> Any:
        return _as_symbols(value)

    @field_validator("action", mode="after")
    @classmethod
    def _none_is_null(cls, value: ActionSpec | None) -> ActionSpec | None:
        return None if value is not None and value.type == "none" else value


def _default_always() -> dict[str, ActionSpec]:
    return {"stop": ActionSpec(type="stop"), "cancel": ActionSpec(type="cancel")}


class AutomatonSpec(BaseModel):
    """An automaton file: the original format's keys plus our optional ``cooldown``,
    ``always``, ``macros``."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    description: str | None = None
    initial_state: str = Field(min_length=1)
    transitions: list[Transition] = Field(min_length=1)
    cooldown: float = Field(
        default=4.0, ge=0.0, allow_inf_nan=False, description="Seconds between two accepted inputs."
    )
    always: dict[str, ActionSpec] = Field(
        default_factory=_default_always, description="Symbols that act in every state; replaces the default."
    )
    macros: dict[str, str] = Field(
        default_factory=dict,
        description="Macro name → macro file, relative to this file and in its folder (or below).",
    )
    aliases: dict[str, str] = Field(
        default_factory=dict,
        description="Gesture name → the symbol it stands for (e.g. Y: go_to), matched case-insensitively.",
    )

    @classmethod
    def load(cls, path: str | Path) -> AutomatonSpec:
        """Parse and type-check a file; the graph is not checked (see
        :func:`~wigwag.control.automaton.check.validate_automaton`)."""
        spec, _ = _load_spec(Path(path))
        return spec


def _load_spec(path: Path) -> tuple[AutomatonSpec, LineMap]:
    data, lines = load_document(path)
    return load_model(AutomatonSpec, path, data, lines), lines


# --------------------------------------------------------------------------- symbols


@dataclass(frozen=True)
class _Entry:
    """One element of a ``with``: a name, or a range of single letters or digits."""

    text: str
    lo: str = ""
    hi: str = ""

    @property
    def is_range(self) -> bool:
        return bool(self.lo)

    def match(self, key: str) -> str | None:
        """The canonical symbol when ``key`` (a casefolded input) matches, else None."""
        if not self.is_range:
            return self.text if key == self.text.casefold() else None
        if len(key) == 1 and self.lo <= key <= self.hi:
            return key.upper()
        return None

    def inputs(self) -> frozenset[str]:
        """Every casefolded input this entry matches."""
        if not self.is_range:
            return frozenset({self.text.casefold()})
        return frozenset(chr(c) for c in range(ord(self.lo), ord(self.hi) + 1))


def _parse_entry(text: str) -> _Entry | str:
    """An entry, or a message saying why ``text`` is not one."""
    if not text.strip():
        return "an empty symbol"
    if any(ch.isspace() for ch in text):
        return f"symbol {text!r} contains spaces"
    left, dash, right = text.partition("-")
    if dash and len(left) == 1 and len(right) == 1:
        lo, hi = left, right
        same_kind = (lo.isdigit() and hi.isdigit()) or (
            lo.isascii() and hi.isascii() and lo.isalpha() and hi.isalpha() and lo.islower() == hi.islower()
        )
        if not same_kind:
            return f"malformed range {text!r}: both ends must be digits, or letters of the same case"
        if lo > hi:
            return f"malformed range {text!r}: it runs backwards (write {hi}-{lo})"
        return _Entry(text=text, lo=lo.casefold(), hi=hi.casefold())
    if dash and (not left or not right or (left.isdigit() and right.isdigit())):
        return f"malformed range {text!r}: a range is two single characters joined by '-', like A-Z or 0-9"
    return _Entry(text=text)
