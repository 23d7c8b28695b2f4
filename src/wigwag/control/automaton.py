"""Gesture-sequence automaton (seed 001): sequences of gestures in, robot commands out.

A finite-state automaton checks that the operator's gestures form a meaningful sequence
("go to", then a letter) before anything is sent to the robot. Seed 001's JSON loads
unchanged; the same keys in YAML load too, plus three optional extras of ours::

    initial_state: q0
    cooldown: 4.0                 # seconds between two accepted inputs (the seed's 4 s)
    always: {stop: stop, cancel: cancel}   # symbols that act in every state (the default)
    macros: {tour: macros/tour.txt}        # macro files in this file's folder (or below)
    aliases: {Y: go_to}                    # a recognizer's gesture name → the symbol it means
    transitions:
      - {from: q0, to: q2, with: go_to, action: null}
      - from: q2
        to: q0
        with: A-Z                  # a name, a range of single characters, or a list of those
        action: {type: set_navigation_goal, coordinate: $with}

Symbols match case-insensitively. ``$with`` in any string of an action is replaced by the
symbol that fired the transition: a range of letters gives its upper-case form (``d`` shown
for ``A-Z`` gives ``D``), a name gives its spelling in the file.

Actions: ``null`` / ``none``; ``set_navigation_goal`` (``coordinate``: a waypoint name,
``[x, y]``, ``[x, y, yaw]`` or ``{x, y, yaw}``) → :class:`~wigwag.types.NavigateTo`;
``send_message`` (``message: {type, topic, fields}``) → :class:`~wigwag.types.Publish` with
``data=fields``; ``velocity`` (``linear``, ``angular``); ``stop``; ``cancel``; ``run_macro``
(``macro``: a name from ``macros``).

The core is pure: :meth:`Machine.step` and :meth:`Machine.resolve` take a frozen
:class:`AutomatonState` and a time, and return a :class:`Step` with the next state and the
commands to send. No clock is read, so a recorded symbol stream replays to the same
commands. :class:`Automaton` is the thin stateful wrapper the pipeline holds.

Semantics (seed 001 section 3.3.3, made precise):

- **Waiting.** ``set_navigation_goal`` and ``send_message`` wait for their result: the robot
  returns a Task and the caller reports its final status with ``resolve`` (report
  ``succeeded`` at once when the robot returned no Task). Until then every input is
  rejected ("waiting for set_navigation_goal B"), except the ``always`` symbols. ``none``,
  ``velocity``, ``stop`` and ``cancel`` complete at once.
- **Cool-down.** An input is accepted only ``cooldown`` seconds or more after the previous
  accepted input (and once nothing is pending). Rejected inputs do not restart it. The
  wrapper keeps an onset that was refused only for the cool-down and takes it when the
  cool-down ends if the operator still holds that gesture, as the seed's controller took
  whatever gesture was shown once its four seconds were up.
- **Failure.** A ``failed`` or ``cancelled`` result returns the automaton to the source
  state of the transition that started the action (after "go to", "B" and a failed
  navigation the automaton waits for a letter again), so the operator can retry; a
  running macro is aborted.
- **Always symbols** act at once in every state, never wait for nor restart the cool-down,
  and are never matched by transitions. ``stop`` sends Stop and drops the rest of a running
  macro; it does not abort the pending action (the robot decides whether a Stop ends its
  task and reports that through ``resolve``). ``cancel`` sends Cancel, clears the pending
  action as a ``cancelled`` result would (back to the source state) and drops the macro.
- **Macros.** ``run_macro`` takes its transition, then feeds the macro's symbols one after
  the other, each as soon as the previous one's action has resolved; macro symbols are not
  subject to the cool-down. Macros are validated as a whole when the automaton is built,
  starting from the ``run_macro`` transition's target state, so one never half-runs for a
  symbol the automaton would refuse. A failed action aborts the rest of the macro; a
  macro cannot run another macro.
"""

from __future__ import annotations

import difflib
import logging
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from wigwag.config import LineMap, load_document, load_model, resolve_config
from wigwag.control.macros import read_macro_lines
from wigwag.errors import ConfigError
from wigwag.types import NOTHING, Cancel, Command, Event, NavigateTo, Publish, Stop, TaskStatus, Velocity

__all__ = [
    "ACTION_TYPES",
    "ActionSpec",
    "Automaton",
    "AutomatonSpec",
    "AutomatonState",
    "Coordinate",
    "Fired",
    "Machine",
    "MessageSpec",
    "PendingAction",
    "Problem",
    "Step",
    "Transition",
    "json_complexity",
    "load_automaton",
    "validate_automaton",
]

logger = logging.getLogger(__name__)

#: Every action ``type`` an automaton file may name.
ACTION_TYPES = ("none", "set_navigation_goal", "send_message", "velocity", "stop", "cancel", "run_macro")
# Actions whose result the automaton waits for (the robot returns a Task for them).
_WAITING = frozenset({"set_navigation_goal", "send_message"})
# What an ``always`` symbol may do: only things that complete at once.
_ALWAYS_TYPES = frozenset({"none", "velocity", "stop", "cancel"})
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
_WITH = "$with"
_PLACEHOLDER = re.compile(r"\$(\w+)")
_TERMINAL = frozenset({TaskStatus.SUCCEEDED, TaskStatus.FAILED, TaskStatus.CANCELLED})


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
    """An automaton file: seed 001's keys plus our optional ``cooldown``, ``always``, ``macros``."""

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
        """Parse and type-check a file (no graph checks: see :func:`validate_automaton`)."""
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


def _strings(value: Any) -> Iterable[str]:
    if isinstance(value, str):
        yield value
    elif isinstance(value, BaseModel):
        for item in value.__dict__.values():
            yield from _strings(item)
    elif isinstance(value, Mapping):
        for item in value.values():
            yield from _strings(item)
    elif isinstance(value, list | tuple):
        for item in value:
            yield from _strings(item)


def _interpolate(value: Any, symbol: str) -> Any:
    """``value`` with ``$with`` replaced by ``symbol`` in every string, recursively."""
    if isinstance(value, str):
        return value.replace(_WITH, symbol)
    if isinstance(value, Mapping):
        return {key: _interpolate(item, symbol) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_interpolate(item, symbol) for item in value]
    return value


def _command(action: ActionSpec, symbol: str) -> Command | None:
    """The command an action sends when fired by ``symbol`` (None for none and run_macro)."""
    if action.type == "set_navigation_goal":
        goal = action.coordinate
        assert goal is not None  # ActionSpec guarantees it
        if goal.waypoint is not None:
            return NavigateTo(waypoint=goal.waypoint.replace(_WITH, symbol))
        return NavigateTo(x=goal.x, y=goal.y, yaw=goal.yaw)
    if action.type == "send_message":
        message = action.message
        assert message is not None
        return Publish(
            topic=message.topic.replace(_WITH, symbol),
            type=message.type.replace(_WITH, symbol),
            data=_interpolate(message.fields, symbol),
        )
    if action.type == "velocity":
        return Velocity(action.linear or 0.0, action.angular or 0.0)
    if action.type == "stop":
        return Stop()
    if action.type == "cancel":
        return Cancel()
    return None


def _label(action: ActionSpec, command: Command | None) -> str:
    """How a pending action reads in messages: ``set_navigation_goal B``."""
    if isinstance(command, NavigateTo):
        if command.waypoint is not None:
            return f"set_navigation_goal {command.waypoint}"
        yaw = "" if command.yaw is None else f", {command.yaw:g}"
        return f"set_navigation_goal ({command.x:g}, {command.y:g}{yaw})"
    if isinstance(command, Publish):
        data = command.data
        if isinstance(data, dict) and list(data) == ["data"] and isinstance(data["data"], str):
            return f'send_message {command.topic} "{data["data"]}"'
        return f"send_message {command.topic}"
    return action.type


# --------------------------------------------------------------------------- state and steps


@dataclass(frozen=True)
class PendingAction:
    """An action whose result the automaton waits for."""

    label: str
    source: str
    dest: str
    command: Command


@dataclass(frozen=True)
class AutomatonState:
    """Everything the automaton remembers between inputs.

    ``current`` is the state reached (the target of the last transition, even while its
    action runs); ``pending`` the action waiting for its result; ``last_input_t`` when the
    last input was accepted; ``queue`` the macro symbols still to feed, ``macro`` the name
    of the running macro.
    """

    current: str
    pending: PendingAction | None = None
    last_input_t: float | None = None
    queue: tuple[str, ...] = ()
    macro: str | None = None

    @property
    def busy(self) -> bool:
        """True while an action runs or a macro has symbols left."""
        return self.pending is not None or bool(self.queue)


@dataclass(frozen=True)
class Fired:
    """One transition taken: by the operator's input, or by a macro symbol."""

    symbol: str
    transition: Transition
    index: int
    commands: tuple[Command, ...] = ()
    from_macro: bool = False


@dataclass(frozen=True)
class Step:
    """What one input (or one result) did.

    ``reason`` says why a rejected input was refused ("cool-down: 1.2 s left"); ``note``
    says what else an accepted one changed ("set_navigation_goal B failed: back in q2").
    ``transition`` is the one the input took (None for always symbols and results);
    ``fired`` lists every transition taken, macro symbols included. ``retry_at`` is set when
    the input was refused only for the cool-down: the time it would be accepted.
    ``ignored`` marks inputs the wrapper did not pass to the core (held gestures, nothing).
    """

    state: AutomatonState
    commands: list[Command] = field(default_factory=list)
    accepted: bool = True
    reason: str = ""
    note: str = ""
    symbol: str | None = None
    transition: Transition | None = None
    fired: tuple[Fired, ...] = ()
    retry_at: float | None = None
    ignored: bool = False


def _reject(state: AutomatonState, reason: str, symbol: str | None = None, **extra: Any) -> Step:
    return Step(state=state, accepted=False, reason=reason, symbol=symbol, **extra)


def _waiting_reason(state: AutomatonState) -> str:
    text = f"waiting for {state.pending.label}" if state.pending is not None else "running a macro"
    if state.macro is not None:
        left = len(state.queue)
        text += f" (macro {state.macro}, {left} symbol{'s' if left != 1 else ''} left)"
    return text


# --------------------------------------------------------------------------- the pure core


@dataclass(frozen=True)
class _Compiled:
    index: int
    transition: Transition
    entries: tuple[_Entry, ...]


class Machine:
    """A validated automaton: its transitions, always symbols and loaded macros.

    Building one validates the spec (see :func:`validate_automaton`) and raises ConfigError
    listing every error; warnings are logged. All methods are pure: they never change the
    machine and return new states.
    """

    def __init__(
        self,
        spec: AutomatonSpec,
        *,
        path: Path | None = None,
        lines: LineMap | None = None,
        vocabulary: Iterable[str] | None = None,
    ) -> None:
        problems, macros = _check(spec, path, lines or {}, vocabulary)
        for problem in problems:
            if problem.severity == "warning":
                logger.warning("%s", problem)
        errors = [str(p) for p in problems if p.severity == "error"]
        if errors:
            raise ConfigError("\n".join(errors))
        self._setup(spec, path, macros)
        self.warnings: list[Problem] = [p for p in problems if p.severity == "warning"]

    @classmethod
    def _unchecked(cls, spec: AutomatonSpec, path: Path | None, macros: Mapping[str, _Macro]) -> Machine:
        machine = cls.__new__(cls)
        machine._setup(spec, path, macros)
        machine.warnings = []
        return machine

    def _setup(self, spec: AutomatonSpec, path: Path | None, macros: Mapping[str, _Macro]) -> None:
        self.spec = spec
        self.path = path
        self._macros = dict(macros)
        self._by_state: dict[str, list[_Compiled]] = {}
        for i, transition in enumerate(spec.transitions):
            entries = tuple(e for e in map(_parse_entry, transition.trigger) if isinstance(e, _Entry))
            self._by_state.setdefault(transition.source, []).append(_Compiled(i, transition, entries))
        self._always = {key.casefold(): (key, action) for key, action in spec.always.items()}
        # An alias wins over a range: with Y: go_to, showing Y never means waypoint Y.
        self._aliases = {name.casefold(): symbol for name, symbol in spec.aliases.items()}
        self.states = frozenset(
            [spec.initial_state, *(s for t in spec.transitions for s in (t.source, t.dest))]
        )

    # -- queries

    @property
    def macros(self) -> dict[str, tuple[str, ...]]:
        """The loaded macros: name → symbols."""
        return {name: macro.symbols for name, macro in self._macros.items()}

    def initial_state(self) -> AutomatonState:
        return AutomatonState(current=self.spec.initial_state)

    def expects(self, state: str) -> list[str]:
        """What ``state`` accepts, as written in the file (``["A-Z"]``), in file order."""
        return [e.text for c in self._by_state.get(state, []) for e in c.entries]

    def is_always(self, symbol: str) -> bool:
        return symbol.casefold() in self._always

    def _expects_text(self, state: str) -> str:
        expected = self.expects(state)
        if expected:
            return f"expects {', '.join(expected)}"
        return f"nothing but {', '.join(self.spec.always) or 'no symbol'} acts there"

    # -- input

    def step(self, state: AutomatonState, symbol: str, t: float) -> Step:
        """Feed one symbol at time ``t`` (seconds); a gesture name in ``aliases`` stands for
        its symbol."""
        symbol = self._aliases.get(symbol.casefold(), symbol)
        always = self._always.get(symbol.casefold())
        if always is not None:
            return self._act_always(state, symbol, always[0], always[1])
        if state.busy:
            return _reject(state, _waiting_reason(state), symbol)
        if not math.isfinite(t):
            return _reject(state, f"time {t!r} is not finite", symbol)
        last = state.last_input_t
        if last is not None and t < last:
            return _reject(state, f"time went backwards ({t:.3f} s < {last:.3f} s)", symbol)
        if last is not None and t < last + self.spec.cooldown:
            ready = last + self.spec.cooldown
            return _reject(state, f"cool-down: {ready - t:.1f} s left", symbol, retry_at=ready)
        taken = self._take(state, symbol, from_macro=False)
        if not taken.accepted:
            return taken
        new_state, commands, fired, note = self._drain(replace(taken.state, last_input_t=t))
        return replace(
            taken,
            state=new_state,
            commands=[*taken.commands, *commands],
            fired=(*taken.fired, *fired),
            note=note,
        )

    def resolve(self, state: AutomatonState, status: TaskStatus | str, t: float) -> Step:
        """Report the final status of the pending action; ``t`` is when it arrived.

        ``succeeded`` lets input (and a running macro) go on; ``failed`` and ``cancelled``
        return to the source state of the action's transition and abort a running macro.
        Non-final statuses (pending, active) are rejected and change nothing.
        """
        status = TaskStatus(status)
        pending = state.pending
        if pending is None:
            return _reject(state, f"nothing is waiting for a result ({status.value} ignored)")
        if status not in _TERMINAL:
            return _reject(state, f"{pending.label} is still {status.value}")
        if status is TaskStatus.SUCCEEDED:
            new_state, commands, fired, note = self._drain(replace(state, pending=None))
            return Step(state=new_state, commands=commands, fired=tuple(fired), note=note)
        note = f"{pending.label} {status.value}: back in {pending.source}"
        if state.macro is not None:
            note += f"; macro {state.macro} aborted with {len(state.queue)} symbols not run"
        return Step(
            state=replace(state, current=pending.source, pending=None, queue=(), macro=None), note=note
        )

    def run_macro(
        self, state: AutomatonState, symbols: Sequence[str], t: float, *, name: str = "macro"
    ) -> Step:
        """Start a macro (a list of symbols) from the current state.

        The whole macro is simulated first (every action assumed to succeed); if the
        automaton would refuse one of its symbols nothing runs and the step says which.
        """
        if state.busy:
            return _reject(state, _waiting_reason(state))
        found = self.simulate(symbols, state.current)
        if found is not None:
            index, reason = found
            return _reject(state, f"macro {name}: symbol {index + 1} {symbols[index]!r}: {reason}")
        new_state, commands, fired, note = self._drain(replace(state, queue=tuple(symbols), macro=name))
        return Step(state=new_state, commands=commands, fired=tuple(fired), note=note)

    def simulate(self, symbols: Sequence[str], start: str) -> tuple[int, str] | None:
        """Run ``symbols`` as a macro from ``start`` assuming every action succeeds.

        Returns (index, reason) of the first symbol the automaton would refuse, or None.
        """
        state = AutomatonState(current=start)
        for index, symbol in enumerate(symbols):
            always = self._always.get(symbol.casefold())
            if always is not None:
                if always[1].type == "cancel" and index < len(symbols) - 1:
                    return index, "cancel ends a macro, so the symbols after it would never run"
                continue
            taken = self._take(state, symbol, from_macro=True)
            if not taken.accepted:
                return index, taken.reason
            state = replace(taken.state, pending=None)
        return None

    # -- internals

    def _act_always(self, state: AutomatonState, symbol: str, key: str, action: ActionSpec) -> Step:
        command = _command(action, key)
        commands: list[Command] = [command] if command is not None else []
        note = ""
        if action.type in ("stop", "cancel") and state.macro is not None and state.queue:
            note = f"macro {state.macro} dropped with {len(state.queue)} symbols not run"
            state = replace(state, queue=(), macro=None)
        if action.type == "cancel" and state.pending is not None:
            pending = state.pending
            back = f"{pending.label} cancelled: back in {pending.source}"
            note = f"{back}; {note}" if note else back
            state = replace(state, current=pending.source, pending=None, queue=(), macro=None)
        return Step(state=state, commands=commands, note=note, symbol=symbol)

    def _match(self, current: str, symbol: str) -> tuple[_Compiled, str] | None:
        """The transition ``symbol`` fires from ``current`` and its canonical spelling."""
        key = symbol.casefold()
        for compiled in self._by_state.get(current, []):
            for entry in compiled.entries:
                canonical = entry.match(key)
                if canonical is not None:
                    return compiled, canonical
        return None

    def _take(self, state: AutomatonState, symbol: str, *, from_macro: bool) -> Step:
        """Take the transition ``symbol`` fires from ``state.current`` (nothing pending)."""
        found = self._match(state.current, symbol)
        if found is None:
            reason = (
                f"no transition from {state.current} with {symbol!r} ({self._expects_text(state.current)})"
            )
            return _reject(state, reason, symbol)
        compiled, canonical = found
        transition, action = compiled.transition, compiled.transition.action
        if action is not None and action.type == "run_macro" and action.macro is not None:
            name = action.macro.replace(_WITH, canonical)
            if from_macro:
                return _reject(state, f"a macro cannot run another macro (run_macro {name})", symbol)
            macro = self._macros.get(name)
            if macro is None:
                return _reject(state, f"no macro named {name!r}", symbol)
            fired = Fired(canonical, transition, compiled.index, (), from_macro)
            new_state = replace(state, current=transition.dest, queue=macro.symbols, macro=name)
            return Step(state=new_state, symbol=symbol, transition=transition, fired=(fired,))
        command = _command(action, canonical) if action is not None else None
        commands: list[Command] = [command] if command is not None else []
        pending = None
        if action is not None and action.waits and command is not None:
            pending = PendingAction(_label(action, command), transition.source, transition.dest, command)
        fired = Fired(canonical, transition, compiled.index, tuple(commands), from_macro)
        return Step(
            state=replace(state, current=transition.dest, pending=pending),
            commands=commands,
            symbol=symbol,
            transition=transition,
            fired=(fired,),
        )

    def _drain(self, state: AutomatonState) -> tuple[AutomatonState, list[Command], list[Fired], str]:
        """Feed queued macro symbols until one waits for a result or the queue is empty."""
        commands: list[Command] = []
        fired: list[Fired] = []
        note = ""
        while state.queue and state.pending is None:
            symbol, rest = state.queue[0], state.queue[1:]
            state = replace(state, queue=rest)
            always = self._always.get(symbol.casefold())
            if always is not None:
                command = _command(always[1], always[0])
                if command is not None:
                    commands.append(command)
                if always[1].type == "cancel":
                    state = replace(state, queue=())
                continue
            taken = self._take(state, symbol, from_macro=True)
            if not taken.accepted:
                note = f"macro {state.macro} aborted at {symbol!r}: {taken.reason}"
                state = replace(state, queue=())
                break
            state = taken.state
            commands.extend(taken.commands)
            fired.extend(taken.fired)
        if not state.queue and state.pending is None and state.macro is not None:
            state = replace(state, macro=None)
        return state, commands, fired, note


# --------------------------------------------------------------------------- the wrapper


class Automaton:
    """The stateful automaton the pipeline holds: :meth:`feed` events, :meth:`resolve` results.

    Events act only at their onset (``event.is_onset``); ``nothing`` is ignored. With
    ``dry_run=True`` every waiting action is taken to succeed at once, as when recording
    a macro (the seed's MacroController sends nothing to the robot).
    """

    def __init__(self, machine: Machine, *, dry_run: bool = False) -> None:
        self.machine = machine
        self.dry_run = dry_run
        self._state = machine.initial_state()
        self._last_rejection: str | None = None
        # An onset refused for the cool-down: (name, since, retry_at).
        self._armed: tuple[str, float, float] | None = None

    @classmethod
    def load(
        cls, name_or_path: str | Path, *, vocabulary: Iterable[str] | None = None, dry_run: bool = False
    ) -> Automaton:
        """A shipped automaton by name (``warehouse``) or a file."""
        return cls(load_automaton(name_or_path, vocabulary=vocabulary), dry_run=dry_run)

    @classmethod
    def from_spec(
        cls,
        spec: AutomatonSpec,
        *,
        path: Path | None = None,
        lines: LineMap | None = None,
        vocabulary: Iterable[str] | None = None,
        dry_run: bool = False,
    ) -> Automaton:
        return cls(Machine(spec, path=path, lines=lines, vocabulary=vocabulary), dry_run=dry_run)

    @property
    def state(self) -> AutomatonState:
        return self._state

    @property
    def last_rejection(self) -> str | None:
        """Why the last input was refused; None once an input has been accepted since."""
        return self._last_rejection

    def reset(self) -> None:
        self._state = self.machine.initial_state()
        self._last_rejection = None
        self._armed = None

    def feed(self, item: str | Event, t: float) -> Step:
        """Feed a symbol, or an event from the filter (acted on at its onset only)."""
        if isinstance(item, str):
            if item.casefold() == NOTHING:
                return self._ignored(item, "nothing is shown")
            return self._apply(self.machine.step(self._state, item, t), t)
        if item.name.casefold() == NOTHING:
            self._armed = None
            return self._ignored(item.name, "nothing is shown")
        armed = self._armed
        retry = armed is not None and armed[:2] == (item.name, item.since) and t >= armed[2]
        if not item.is_onset and not retry:
            return self._ignored(item.name, "held gesture (acts at its onset)")
        self._armed = None
        step = self._apply(self.machine.step(self._state, item.name, t), t)
        if step.retry_at is not None:
            self._armed = (item.name, item.since, step.retry_at)
        return step

    def resolve(self, status: TaskStatus | str, t: float) -> Step:
        """Report the final status of the pending action's Task."""
        return self._apply(self.machine.resolve(self._state, status, t), t)

    def run_macro(self, symbols: Sequence[str], t: float, *, name: str = "macro") -> Step:
        """Run a macro from the current state (validated as a whole first)."""
        return self._apply(self.machine.run_macro(self._state, symbols, t, name=name), t)

    def _ignored(self, symbol: str, why: str) -> Step:
        return Step(state=self._state, accepted=False, reason=f"ignored: {why}", symbol=symbol, ignored=True)

    def _apply(self, step: Step, t: float) -> Step:
        while self.dry_run and step.state.pending is not None:
            result = self.machine.resolve(step.state, TaskStatus.SUCCEEDED, t)
            step = replace(
                step,
                state=result.state,
                commands=[*step.commands, *result.commands],
                fired=(*step.fired, *result.fired),
                note="; ".join(n for n in (step.note, result.note) if n),
            )
        self._state = step.state
        if step.accepted:
            self._last_rejection = None
        elif step.symbol is not None:
            self._last_rejection = step.reason
        return step


def load_automaton(name_or_path: str | Path, *, vocabulary: Iterable[str] | None = None) -> Machine:
    """Load, type-check and validate an automaton file (or a shipped one by name)."""
    path = resolve_config("automata", name_or_path)
    spec, lines = _load_spec(path)
    return Machine(spec, path=path, lines=lines, vocabulary=vocabulary)


# --------------------------------------------------------------------------- validation


@dataclass(frozen=True)
class Problem:
    """One thing :func:`validate_automaton` found; reads as ``file:line: field: message``."""

    message: str
    line: int | None = None
    field: str = ""
    path: Path | None = None
    severity: Literal["error", "warning"] = "error"

    def __str__(self) -> str:
        where = f"{self.path if self.path is not None else '<automaton>'}:{self.line or 1}: "
        what = f"{self.field}: " if self.field else ""
        kind = "warning: " if self.severity == "warning" else ""
        return f"{where}{kind}{what}{self.message}"


@dataclass(frozen=True)
class _Macro:
    path: Path
    symbols: tuple[str, ...]
    lines: tuple[int, ...]


def _line_of(lines: LineMap, loc: tuple[str | int, ...]) -> int | None:
    for end in range(len(loc), -1, -1):
        if loc[:end] in lines:
            return lines[loc[:end]]
    return None


def _format_loc(loc: tuple[str | int, ...]) -> str:
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text


def _hint(word: str, choices: Iterable[str]) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def validate_automaton(
    spec: AutomatonSpec,
    path: Path | None = None,
    lines: LineMap | None = None,
    vocabulary: Iterable[str] | None = None,
) -> list[Problem]:
    """Everything wrong (errors) or suspicious (warnings) with an automaton, with lines.

    Errors: an unknown initial state; states unreachable from it; malformed ranges;
    two transitions from one state matching one symbol; transitions on an ``always``
    symbol or on ``nothing``; ``$with`` where one symbol matches two spellings of the
    trigger; unknown or unreadable macros, and macros the automaton would refuse; names not
    in ``vocabulary`` (when given). Warnings: states with no way out, letters of a range
    missing from the vocabulary, unknown ``$placeholders``, empty macros.
    """
    problems, _ = _check(spec, path, lines or {}, vocabulary)
    return problems


class _Checker:
    """Collects the problems of one spec; each ``check_*`` method looks at one aspect."""

    def __init__(self, spec: AutomatonSpec, path: Path | None, lines: LineMap) -> None:
        self.spec = spec
        self.path = path
        self.lines = lines
        self.problems: list[Problem] = []
        self.entries: list[tuple[_Entry, ...]] = []
        self.macros: dict[str, _Macro] = {}

    def report(
        self, loc: tuple[str | int, ...], message: str, severity: Literal["error", "warning"] = "error"
    ) -> None:
        line = _line_of(self.lines, loc)
        self.problems.append(Problem(message, line, _format_loc(loc), self.path, severity))

    def trigger_loc(self, i: int, j: int) -> tuple[str | int, ...]:
        if len(self.spec.transitions[i].trigger) > 1:
            return ("transitions", i, "with", j)
        return ("transitions", i, "with")

    @property
    def has_errors(self) -> bool:
        return any(p.severity == "error" for p in self.problems)

    def check_always(self) -> None:
        for key, action in self.spec.always.items():
            if _parse_entry(key) != _Entry(key):
                self.report(("always", key), f"an always symbol is a plain name, not {key!r}")
            if action.type not in _ALWAYS_TYPES:
                allowed = ", ".join(sorted(_ALWAYS_TYPES))
                self.report(
                    ("always", key), f"an always symbol must act at once ({allowed}), not {action.type}"
                )

    def check_symbols(self) -> None:
        """Ranges, symbols that can never fire, ``$with`` and placeholders."""
        always = {key.casefold() for key in self.spec.always}
        for i, transition in enumerate(self.spec.transitions):
            parsed: list[_Entry] = []
            for j, text in enumerate(transition.trigger):
                entry = _parse_entry(text)
                if isinstance(entry, str):
                    self.report(self.trigger_loc(i, j), entry)
                    continue
                parsed.append(entry)
                if not entry.is_range and entry.text.casefold() in always:
                    self.report(
                        self.trigger_loc(i, j), f"{text!r} always acts, so this transition never fires"
                    )
                if not entry.is_range and entry.text.casefold() == NOTHING:
                    self.report(
                        self.trigger_loc(i, j), f"{text!r} means no gesture; the automaton ignores it"
                    )
            self.entries.append(tuple(parsed))
            strings = list(_strings(transition.action))
            if any(_WITH in s for s in strings):
                self._check_with(i, parsed)
            for text in strings:
                for name in _PLACEHOLDER.findall(text):
                    if name != "with":
                        message = f"unknown placeholder ${name} in {text!r} (only $with is replaced)"
                        self.report(("transitions", i, "action"), message, "warning")

    def _check_with(self, i: int, parsed: list[_Entry]) -> None:
        # $with is ambiguous when one input matches two entries that spell it differently.
        for a, first in enumerate(parsed):
            for second in parsed[a + 1 :]:
                for key in sorted(first.inputs() & second.inputs()):
                    one, two = first.match(key), second.match(key)
                    if one != two:
                        self.report(
                            ("transitions", i, "with"),
                            f"$with is ambiguous: {key!r} matches both {first.text!r} and {second.text!r}, "
                            f"which spell it {one!r} and {two!r}",
                        )
                        return

    def check_graph(self) -> None:
        """The initial state, reachability, ways out and determinism."""
        transitions = self.spec.transitions
        states = {s for t in transitions for s in (t.source, t.dest)}
        outgoing: dict[str, list[int]] = {}
        for i, transition in enumerate(transitions):
            outgoing.setdefault(transition.source, []).append(i)
        initial = self.spec.initial_state
        if initial not in states:
            self.report(
                ("initial_state",),
                f"initial state {initial!r} is not the source or target of any transition"
                f"{_hint(initial, states)}; states: {', '.join(sorted(states))}",
            )
        else:
            reached = {initial}
            frontier = [initial]
            while frontier:
                for i in outgoing.get(frontier.pop(), []):
                    if transitions[i].dest not in reached:
                        reached.add(transitions[i].dest)
                        frontier.append(transitions[i].dest)
            for state in sorted(states - reached):
                i = next(i for i, t in enumerate(transitions) if state in (t.source, t.dest))
                side = "from" if transitions[i].source == state else "to"
                message = f"state {state!r} is unreachable from the initial state {initial!r}"
                self.report(("transitions", i, side), message)
            for state in sorted(reached - set(outgoing)):
                into = next((i for i, t in enumerate(transitions) if t.dest == state), None)
                loc: tuple[str | int, ...] = (
                    ("initial_state",) if into is None else ("transitions", into, "to")
                )
                acting = ", ".join(self.spec.always) or "no symbol"
                self.report(loc, f"state {state!r} has no way out: only {acting} act there", "warning")
        for source, indices in outgoing.items():
            for position, a in enumerate(indices):
                for b in indices[position + 1 :]:
                    self._check_overlap(source, a, b)

    def _check_overlap(self, source: str, a: int, b: int) -> None:
        a_keys = frozenset[str]().union(*(e.inputs() for e in self.entries[a]))
        b_keys = frozenset[str]().union(*(e.inputs() for e in self.entries[b]))
        shared = sorted(a_keys & b_keys)
        if shared:
            shown = ", ".join(map(repr, shared[:3])) + (", ..." if len(shared) > 3 else "")
            other = _line_of(self.lines, ("transitions", a))
            at = f" (line {other})" if other is not None else ""
            message = f"two transitions leave {source!r} with {shown}: this one and transitions[{a}]{at}"
            self.report(("transitions", b, "with"), message)

    def check_vocabulary(self, vocabulary: Iterable[str]) -> None:
        known = {v.casefold(): v for v in vocabulary}
        for i, entries in enumerate(self.entries):
            for j, entry in enumerate(entries):
                if entry.is_range:
                    missing = sorted(k.upper() for k in entry.inputs() - set(known))
                    if missing:
                        message = f"{', '.join(missing)} of {entry.text} are not gestures of the vocabulary"
                        self.report(self.trigger_loc(i, j), message, "warning")
                elif entry.text.casefold() not in known:
                    hint = _hint(entry.text, known.values())
                    self.report(
                        self.trigger_loc(i, j), f"{entry.text!r} is not a gesture of the vocabulary{hint}"
                    )
        for key in self.spec.always:
            if key.casefold() not in known:
                message = f"always symbol {key!r} is not a gesture of the vocabulary"
                self.report(("always", key), message, "warning")

    def load_macros(self) -> None:
        # An automaton file may name macros in its own folder (or below) only, so that a
        # shared automaton cannot make wigwag read, and quote in errors, any other file.
        # A spec built in Python has no file: its macro paths are the caller's own.
        for name, file in self.spec.macros.items():
            macro_path = Path(file)
            if self.path is None:
                if not macro_path.is_absolute():
                    message = f"macro file {file!r} is relative, but the automaton has no file"
                    self.report(("macros", name), message)
                    continue
            else:
                folder = self.path.parent.resolve()
                macro_path = self.path.parent / macro_path
                if not macro_path.resolve().is_relative_to(folder):
                    message = (
                        f"macro {name}: {file!r} is outside the automaton's folder {folder}; an "
                        "automaton file may only name macro files in its folder or below it"
                    )
                    self.report(("macros", name), message)
                    continue
            try:
                found = read_macro_lines(macro_path)
            except ConfigError as err:
                self.report(("macros", name), f"macro {name}: {err}")
                continue
            self.macros[name] = _Macro(macro_path, tuple(s for _, s in found), tuple(n for n, _ in found))
            if not found:
                self.report(("macros", name), f"macro {name} ({macro_path}) is empty", "warning")

    def check_macros(self) -> None:
        """Every run_macro names a macro, and the automaton accepts each macro where it runs."""
        runs: list[tuple[int, str]] = []
        for i, transition in enumerate(self.spec.transitions):
            action = transition.action
            if action is None or action.macro is None:
                continue
            names = {action.macro}
            if _WITH in action.macro:
                names = {
                    action.macro.replace(_WITH, s) for e in self.entries[i] for s in _canonical_symbols(e)
                }
            for name in sorted(names):
                if name not in self.spec.macros:
                    known = ", ".join(self.spec.macros) or "none"
                    message = f"no macro named {name!r}{_hint(name, self.spec.macros)}; macros: {known}"
                    self.report(("transitions", i, "action", "macro"), message)
                elif name in self.macros:
                    runs.append((i, name))
        if self.has_errors:
            return  # the automaton itself is broken; simulating macros on it would mislead
        machine = Machine._unchecked(self.spec, self.path, self.macros)
        seen: set[tuple[str, str]] = set()
        for i, name in runs:
            start = self.spec.transitions[i].dest
            if (name, start) in seen:
                continue
            seen.add((name, start))
            macro = self.macros[name]
            found = machine.simulate(macro.symbols, start)
            if found is not None:
                index, reason = found
                line = _line_of(self.lines, ("transitions", i))
                run_by = f"transitions[{i}]" + (f" on line {line}" if line is not None else "")
                message = f"{macro.symbols[index]!r}: {reason} (the macro runs in {start!r} after {run_by})"
                self.problems.append(Problem(message, macro.lines[index], f"macro {name}", macro.path))


def _check(
    spec: AutomatonSpec, path: Path | None, lines: LineMap, vocabulary: Iterable[str] | None
) -> tuple[list[Problem], dict[str, _Macro]]:
    checker = _Checker(spec, path, lines)
    checker.check_always()
    checker.check_symbols()
    checker.check_graph()
    if vocabulary is not None:
        # A gesture with an alias provides the symbol it stands for, and no longer itself.
        shown = {v.casefold(): v for v in vocabulary}
        aliased = {name.casefold() for name in spec.aliases if name.casefold() in shown}
        provided = [v for key, v in shown.items() if key not in aliased]
        checker.check_vocabulary(
            [*provided, *(spec.aliases[n] for n in spec.aliases if n.casefold() in aliased)]
        )
    checker.load_macros()
    checker.check_macros()
    return checker.problems, checker.macros


def _canonical_symbols(entry: _Entry) -> list[str]:
    if not entry.is_range:
        return [entry.text]
    return sorted(k.upper() for k in entry.inputs())


# --------------------------------------------------------------------------- complexity


def json_complexity(value: Any, d: float = 1.05) -> float:
    """Seed 001's JSON complexity score (appendix A.1), computed as its JavaScript does.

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
