"""Checks of an automaton before it runs: its graph (a known initial state, states reachable
from it and with a way out, one transition per symbol and state), its symbols (ranges,
``$with``, placeholders, symbols that can never fire), the gesture vocabulary, and its
macros (readable, in the file's folder, and accepted where they run).
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel

from wigwag.config import LineMap, format_loc, line_of
from wigwag.control.automaton.machine import Machine
from wigwag.control.automaton.spec import _WITH, AutomatonSpec, _Entry, _parse_entry
from wigwag.control.macros import read_macro_lines
from wigwag.errors import ConfigError
from wigwag.types import NOTHING

__all__ = ["Problem", "validate_automaton"]

# What an ``always`` symbol may do: only things that complete at once.
_ALWAYS_TYPES = frozenset({"none", "velocity", "stop", "cancel"})
_PLACEHOLDER = re.compile(r"\$(\w+)")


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
        line = line_of(self.lines, loc, None)
        self.problems.append(Problem(message, line, format_loc(loc, top=""), self.path, severity))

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
            other = line_of(self.lines, ("transitions", a), None)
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
                line = line_of(self.lines, ("transitions", i), None)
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
