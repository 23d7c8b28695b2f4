"""Runs a macro (a file of gesture symbols) through an automaton on a robot, in simulated time."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from wigwag import jit
from wigwag.app import check_robot_carries_out
from wigwag.control.macros import validate_macro_file
from wigwag.errors import ConfigError
from wigwag.robots import Robot
from wigwag.stages import Actuation
from wigwag.types import Command, command_as_dict

if TYPE_CHECKING:
    from wigwag.control.sequencer import Sequencer

__all__ = [
    "run_macro",
]


def run_macro(
    macro: Path,
    *,
    automaton: str | Path,
    robot: Robot,
    dt: float = 0.1,
    timeout: float = 600.0,
) -> dict[str, Any]:
    """Validate a macro file against the automaton, then execute it on ``robot``.

    The whole macro is checked before anything moves (a ConfigError names the macro's
    file:line and why); then its symbols are fed one by one in simulated time, each after
    the previous action's Task has ended. Returns the commands sent (with their times), the
    task results, the final automaton state, and whether every symbol was taken.
    """
    from wigwag.control.automaton import Automaton, load_automaton
    from wigwag.control.sequencer import Sequencer

    machine = load_automaton(automaton)
    symbols = validate_macro_file(machine, macro)
    sequencer = Sequencer(Automaton(machine))
    try:
        check_robot_carries_out(sequencer, robot)
    except ConfigError:
        robot.close(0.0)  # as after a run: the macro ends here
        raise
    step = sequencer.automaton.run_macro(symbols, 0.0, name=macro.stem)
    if not step.accepted:
        raise ConfigError(f"{macro}: the automaton refused the macro: {step.reason}")
    jit.warm_up(robot)
    log, t = _drive(sequencer, robot, list(step.commands), dt=dt, timeout=timeout)
    state = sequencer.automaton.state
    finished = state.macro is None and state.pending is None and t <= timeout
    results = [entry["result"] for entry in log if "result" in entry]
    failed = [r for r in results if r["status"] != "succeeded"]
    return {
        "macro": str(macro),
        "symbols": symbols,
        "completed": finished and not failed,
        "state": state.current,
        "seconds": round(t, 3),
        "log": log,
        "failed": failed,
    }


def _drive(
    sequencer: Sequencer, robot: Robot, pending: list[Command], *, dt: float, timeout: float
) -> tuple[list[dict[str, Any]], float]:
    """Step ``sequencer`` on ``robot`` in simulated time, from the ``pending`` commands,
    until its macro is done or ``timeout``: the log of commands and task results, and the
    time reached. The robot is closed at the end."""
    actuation = Actuation(controller=sequencer, robot=robot)
    log: list[dict[str, Any]] = []
    t = 0.0
    try:
        while t <= timeout:
            # What the automaton asked for at the last step goes out one step later, after
            # the robot has moved on to now: the macro's symbols wait for each Task to end.
            robot.update(t)
            actuation.send(pending, t)
            log += [{"t": round(t, 3), "command": command_as_dict(command)} for command in pending]
            pending = sequencer.step(None, t)
            log += [{"t": round(t, 3), "result": r} for r in sequencer.report.results]
            state = sequencer.automaton.state
            if not pending and state.pending is None and state.macro is None:
                break
            t += dt
    finally:
        actuation.close(t)
    return log, t
