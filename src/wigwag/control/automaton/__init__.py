"""Gesture-sequence automaton (seed 001, docs/seeds.md): sequences of gestures in, robot
commands out.

A finite-state automaton checks that the operator's gestures form a meaningful sequence
("go to", then a letter) before anything is sent to the robot. Its source's JSON loads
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

The package: :mod:`~wigwag.control.automaton.spec` (the file's schema and the syntax of
symbols), :mod:`~wigwag.control.automaton.machine` (the pure core and the wrapper),
:mod:`~wigwag.control.automaton.check` (the checks a file passes before it runs) and
:mod:`~wigwag.control.automaton.complexity` (the JSON complexity score).

The core is pure: :meth:`Machine.step` and :meth:`Machine.resolve` take a frozen
:class:`AutomatonState` and a time, and return a :class:`Step` with the next state and the
commands to send. No clock is read, so a recorded symbol stream replays to the same
commands. :class:`Automaton` is the thin stateful wrapper the pipeline holds.

Semantics (the thesis' section 3.3.3, made precise):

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

from wigwag.control.automaton.check import Problem, validate_automaton
from wigwag.control.automaton.complexity import json_complexity
from wigwag.control.automaton.machine import (
    Automaton,
    AutomatonState,
    Fired,
    Machine,
    PendingAction,
    Step,
    load_automaton,
)
from wigwag.control.automaton.spec import (
    ACTION_TYPES,
    ActionSpec,
    AutomatonSpec,
    Coordinate,
    MessageSpec,
    Transition,
)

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
