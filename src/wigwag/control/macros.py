"""Macros (the macro mode of seed 001, docs/seeds.md): a saved sequence of gesture symbols,
replayed later.

A macro file holds one symbol per line, as the seed's ``macro_test.txt``::

    # fetch parcel A and bring it to B
    pick_up
    a
    go_to
    b
    drop_down

Blank lines and ``#`` comments are skipped; symbols match the automaton case-insensitively.
A macro file must be a regular file of UTF-8 text of at most :data:`MAX_MACRO_BYTES`.
A macro is checked as a whole against an automaton (:func:`validate_macro`) before anything
of it runs; :class:`MacroRecorder` collects the symbols an automaton accepted, for
``wigwag macro record``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from wigwag.config import read_config_text
from wigwag.errors import ConfigError

if TYPE_CHECKING:
    from wigwag.control.automaton import Automaton, AutomatonSpec, Machine, Step

__all__ = [
    "MAX_MACRO_BYTES",
    "MacroRecorder",
    "read_macro",
    "read_macro_lines",
    "validate_macro",
    "validate_macro_file",
    "write_macro",
]


#: Largest macro file read, in bytes; a macro of ten thousand symbols takes about 100 kB.
MAX_MACRO_BYTES = 1024 * 1024


def read_macro_lines(path: str | Path) -> list[tuple[int, str]]:
    """(line number, symbol) for every symbol of a macro file; ConfigError names file:line."""
    text = read_config_text(Path(path), what="macro", max_bytes=MAX_MACRO_BYTES)
    found: list[tuple[int, str]] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if len(words := line.split()) > 1:
            # The line's text is not quoted: a file given as a macro may be any file.
            raise ConfigError(f"{path}:{number}: one symbol per line, got {len(words)} words")
        found.append((number, line))
    return found


def read_macro(path: str | Path) -> list[str]:
    """The symbols of a macro file, in order."""
    return [symbol for _, symbol in read_macro_lines(path)]


def write_macro(path: str | Path, symbols: Iterable[str], *, header: str | None = None) -> None:
    """Write a macro file that :func:`read_macro` reads back to the same symbols.

    ``header`` becomes ``#`` comment lines at the top. Raises ValueError for a symbol that
    could not be read back (empty, with spaces, or with ``#``).
    """
    lines = [f"# {line}".rstrip() for line in header.splitlines()] if header else []
    for symbol in symbols:
        if not symbol or symbol != symbol.strip() or len(symbol.split()) != 1 or "#" in symbol:
            raise ValueError(f"macro symbol {symbol!r} cannot be written one per line")
        lines.append(symbol)
    Path(path).write_text("".join(f"{line}\n" for line in lines), encoding="utf-8")


def _machine_and_start(
    automaton: AutomatonSpec | Machine | Automaton, start_state: str | None
) -> tuple[Machine, str]:
    from wigwag.control.automaton import Automaton, Machine

    if isinstance(automaton, Automaton):
        return automaton.machine, start_state or automaton.state.current
    machine = automaton if isinstance(automaton, Machine) else Machine(automaton)
    return machine, start_state or machine.spec.initial_state


def validate_macro(
    automaton: AutomatonSpec | Machine | Automaton,
    symbols: Sequence[str],
    start_state: str | None = None,
    *,
    path: str | Path | None = None,
    lines: Sequence[int] | None = None,
) -> None:
    """Raise ConfigError unless the automaton would accept the whole macro.

    The macro is simulated from ``start_state`` (default: an Automaton's current state, or
    the initial state) with every action taken to succeed and no cool-down. The error
    names ``path:line`` of the first symbol that would be refused, and why; ``lines`` gives
    each symbol's line (default: one symbol per line from line 1).
    """
    machine, start = _machine_and_start(automaton, start_state)
    if start not in machine.states:
        raise ConfigError(f"cannot check a macro from unknown state {start!r}")
    found = machine.simulate(symbols, start)
    if found is None:
        return
    index, reason = found
    line = lines[index] if lines is not None else index + 1
    where = f"{path}:{line}" if path is not None else f"macro symbol {index + 1}"
    # The symbol is not quoted (nor in the reason): a file given as a macro may be any file.
    reason = reason.replace(repr(symbols[index]), "this symbol")
    raise ConfigError(f"{where}: this symbol would be refused: {reason}")


def validate_macro_file(
    automaton: AutomatonSpec | Machine | Automaton, path: str | Path, start_state: str | None = None
) -> list[str]:
    """Read and validate a macro file; returns its symbols."""
    found = read_macro_lines(path)
    symbols = [symbol for _, symbol in found]
    validate_macro(automaton, symbols, start_state, path=path, lines=[number for number, _ in found])
    return symbols


class MacroRecorder:
    """Collects the symbols that fired transitions, from the Steps an automaton returns.

    Feed it every Step (of ``feed`` and of ``resolve``). Rejected inputs and ``always``
    symbols (stop, cancel) are not recorded; a macro run while recording is recorded as
    its symbols, since macros cannot run macros. Symbols are stored in the automaton's
    spelling (``D`` for a ``d`` shown to ``A-Z``). Record with a dry-run automaton
    (``Automaton(..., dry_run=True)``) so that waiting actions do not block the sequence.
    """

    def __init__(self) -> None:
        self.symbols: list[str] = []

    def __len__(self) -> int:
        return len(self.symbols)

    def add(self, step: Step) -> list[str]:
        """Record what ``step`` fired; returns the symbols added."""
        added = [
            fired.symbol
            for fired in step.fired
            if fired.transition.action is None or fired.transition.action.type != "run_macro"
        ]
        self.symbols.extend(added)
        return added

    def clear(self) -> None:
        self.symbols.clear()

    def save(self, path: str | Path, *, header: str | None = None) -> None:
        write_macro(path, self.symbols, header=header)
