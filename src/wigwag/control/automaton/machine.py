"""The automaton's pure core (:class:`Machine`) and the stateful wrapper the pipeline holds
(:class:`Automaton`): symbols and task results in, commands out.

The semantics (waiting, cool-down, failure, always symbols, macros) are described in
:mod:`wigwag.control.automaton`.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from wigwag.config import LineMap, resolve_config
from wigwag.control.automaton.spec import (
    _WITH,
    ActionSpec,
    AutomatonSpec,
    Transition,
    _Entry,
    _load_spec,
    _parse_entry,
)
from wigwag.errors import ConfigError
from wigwag.types import NOTHING, Cancel, Command, Event, NavigateTo, Publish, Stop, TaskStatus, Velocity

if TYPE_CHECKING:
    from wigwag.control.automaton.check import Problem, _Macro

__all__ = ["Automaton", "AutomatonState", "Fired", "Machine", "PendingAction", "Step", "load_automaton"]

logger = logging.getLogger(__name__)

_TERMINAL = frozenset({TaskStatus.SUCCEEDED, TaskStatus.FAILED, TaskStatus.CANCELLED})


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

    Building one validates the spec (see
    :func:`~wigwag.control.automaton.check.validate_automaton`) and raises ConfigError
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
        # check.py runs macros on an unchecked Machine, so it imports this module; importing
        # it here, when a machine is built, keeps the two modules free of an import cycle.
        from wigwag.control.automaton.check import _check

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

    def commands(self) -> list[Command]:
        """One command per action of the file (transitions and ``always`` symbols) that
        sends one, with ``$with`` left unreplaced: what a robot must be able to carry out
        for this automaton to work (a NavigateTo by waypoint needs the robot to know
        waypoints), asked before a run starts."""
        actions = [t.action for t in self.spec.transitions if t.action is not None]
        actions += list(self.spec.always.values())
        sent = (_command(action, _WITH) for action in actions)
        return [command for command in sent if command is not None]

    @property
    def stop_symbols(self) -> list[str]:
        """The ``always`` symbols that stop the robot (their action is ``stop`` or ``cancel``)."""
        return [key for key, action in self.spec.always.items() if action.type in ("stop", "cancel")]

    def stop_gestures(self, vocabulary: Iterable[str]) -> list[str]:
        """The gestures of ``vocabulary`` that stop the robot: those that are, or through
        ``aliases`` stand for, one of :attr:`stop_symbols`. Empty when the operator has no
        way to stop the robot during a long action, when every other input is refused."""
        stops = {symbol.casefold() for symbol in self.stop_symbols}
        return [g for g in vocabulary if self._aliases.get(g.casefold(), g).casefold() in stops]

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
