"""The gesture-sequence automaton of seed 001: config, pure core, wrapper, validation, complexity."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from wigwag.config import load_document, resolve_config
from wigwag.control.automaton import (
    Automaton,
    AutomatonSpec,
    AutomatonState,
    Machine,
    Step,
    json_complexity,
    load_automaton,
    validate_automaton,
)
from wigwag.errors import ConfigError, WigwagError
from wigwag.types import Cancel, Command, Event, NavigateTo, Publish, Stop, TaskStatus, Velocity

SEED_AUTOMATON = Path("hand_landmarks/asl_jjocram/controller/automata_descriptor.json")
STRING = "std_msgs.msg.String"
#: The start of most small automata written by these tests.
HEAD = "initial_state: q0\ntransitions:\n"

WAREHOUSE_SEQUENCE = ["go_to", "B", "pick_up", "D", "go_to", "C", "drop_down"]
WAREHOUSE_COMMANDS: list[Command] = [
    NavigateTo(waypoint="B"),
    Publish("/control_arm", STRING, {"data": "pick_up D"}),
    NavigateTo(waypoint="C"),
    Publish("/control_arm", STRING, {"data": "drop_down"}),
]


@pytest.fixture
def seed_automaton(shared_data: Path) -> Path:
    path = shared_data / SEED_AUTOMATON
    if not path.is_file():
        pytest.skip(f"seed 001's automaton not found at {path}")
    return path


@pytest.fixture
def warehouse() -> Automaton:
    return Automaton.load("warehouse")


def _write(tmp_path: Path, text: str, name: str = "automaton.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _automaton(tmp_path: Path, text: str) -> Automaton:
    return Automaton.load(_write(tmp_path, text))


def _run(automaton: Automaton, symbols: list[str], *, start: float = 0.0, dt: float = 5.0) -> list[Step]:
    """Feed each symbol ``dt`` apart; every action the robot starts succeeds a second later."""
    steps = []
    for i, symbol in enumerate(symbols):
        t = start + i * dt
        steps.append(automaton.feed(symbol, t))
        if automaton.state.pending is not None:
            steps.append(automaton.resolve(TaskStatus.SUCCEEDED, t + 1.0))
    return steps


def _commands(steps: list[Step]) -> list[Command]:
    return [command for step in steps for command in step.commands]


# --------------------------------------------------------------------------- configuration


def test_the_seed_json_loads_unchanged(seed_automaton: Path) -> None:
    machine = load_automaton(seed_automaton)
    assert machine.spec.initial_state == "q0"
    assert len(machine.spec.transitions) == 7
    assert machine.states == {"q0", "q1", "q2", "q3", "q4"}
    assert machine.spec.cooldown == 4.0
    assert set(machine.spec.always) == {"stop", "cancel"}
    assert machine.warnings == []


def test_the_shipped_warehouse_yaml_is_the_seed_automaton(seed_automaton: Path) -> None:
    seed = load_automaton(seed_automaton).spec
    ours = load_automaton("warehouse").spec
    assert ours.initial_state == seed.initial_state
    assert sorted(ours.transitions, key=repr) == sorted(seed.transitions, key=repr)
    assert (ours.cooldown, ours.always, ours.macros) == (seed.cooldown, seed.always, seed.macros)


def test_the_warehouse_automaton_is_shipped_by_name() -> None:
    assert resolve_config("automata", "warehouse").name == "warehouse.yaml"


def test_a_yaml_file_with_the_seed_keys_loads_like_the_json(tmp_path: Path) -> None:
    document = {
        "initial_state": "q0",
        "transitions": [
            {"from": "q0", "to": "q1", "with": "go_to", "action": None},
            {
                "from": "q1",
                "to": "q0",
                "with": "A-Z",
                "action": {"type": "set_navigation_goal", "coordinate": "$with"},
            },
        ],
    }
    from_json = AutomatonSpec.load(_write(tmp_path, json.dumps(document, indent=2), "a.json"))
    from_yaml = AutomatonSpec.load(_write(tmp_path, yaml.safe_dump(document), "a.yaml"))
    assert from_json == from_yaml


def test_a_spec_dumped_to_yaml_loads_back_equal(tmp_path: Path) -> None:
    spec = load_automaton("warehouse").spec
    dumped = yaml.safe_dump(spec.model_dump(by_alias=True, exclude_none=True, mode="json"))
    assert AutomatonSpec.load(_write(tmp_path, dumped)) == spec


# --------------------------------------------------------------------------- the warehouse sequence


@pytest.mark.parametrize("source", [pytest.param("seed json", marks=pytest.mark.realdata), "shipped yaml"])
def test_the_seed_warehouse_sequence_yields_its_four_commands_and_ends_in_q0(
    source: str, request: pytest.FixtureRequest
) -> None:
    if source == "seed json":
        automaton = Automaton.load(request.getfixturevalue("seed_automaton"))
    else:
        automaton = Automaton.load("warehouse")
    steps = _run(automaton, WAREHOUSE_SEQUENCE)
    assert all(step.accepted for step in steps), [step.reason for step in steps]
    assert _commands(steps) == WAREHOUSE_COMMANDS
    assert automaton.state == AutomatonState(current="q0", last_input_t=30.0)


def test_lowercase_letters_drive_the_same_sequence(warehouse: Automaton) -> None:
    steps = _run(warehouse, ["GO_TO", "b", "Pick_Up", "d", "go_to", "c", "DROP_DOWN"])
    assert _commands(steps) == WAREHOUSE_COMMANDS


def test_each_transition_taken_is_reported_with_its_symbol(warehouse: Automaton) -> None:
    step = _run(warehouse, ["go_to", "b"])[1]
    assert step.transition is not None
    assert (step.transition.source, step.transition.dest) == ("q2", "q0")
    (fired,) = step.fired
    assert fired.symbol == "B"
    assert warehouse.machine.spec.transitions[fired.index] == step.transition


@pytest.mark.parametrize(
    ("before", "symbol", "reason"),
    [
        ([], "B", "no transition from q0 with 'B' (expects pick_up, go_to)"),
        ([], "drop_down", "no transition from q0 with 'drop_down' (expects pick_up, go_to)"),
        (["go_to"], "pick_up", "no transition from q2 with 'pick_up' (expects A-Z)"),
        (["go_to"], "7", "no transition from q2 with '7' (expects A-Z)"),
        (["go_to"], "AB", "no transition from q2 with 'AB' (expects A-Z)"),
        (["pick_up", "D"], "pick_up", "no transition from q3 with 'pick_up' (expects drop_down, go_to)"),
    ],
)
def test_an_invalid_sequence_is_rejected_with_a_reason_and_no_command(
    warehouse: Automaton, before: list[str], symbol: str, reason: str
) -> None:
    _run(warehouse, before)
    state = warehouse.state
    step = warehouse.feed(symbol, 100.0)
    assert not step.accepted
    assert step.reason == reason
    assert step.commands == []
    assert warehouse.state == state
    assert warehouse.last_rejection == reason


def test_an_accepted_input_clears_the_last_rejection(warehouse: Automaton) -> None:
    warehouse.feed("B", 0.0)
    assert warehouse.last_rejection is not None
    warehouse.feed("go_to", 1.0)
    assert warehouse.last_rejection is None


# --------------------------------------------------------------------------- waiting for results


def test_input_while_an_action_runs_is_rejected_until_its_result(warehouse: Automaton) -> None:
    warehouse.feed("go_to", 0.0)
    warehouse.feed("B", 5.0)
    step = warehouse.feed("pick_up", 20.0)
    assert (step.accepted, step.reason, step.commands) == (False, "waiting for set_navigation_goal B", [])
    assert warehouse.resolve(TaskStatus.ACTIVE, 21.0).reason == "set_navigation_goal B is still active"
    assert warehouse.resolve(TaskStatus.SUCCEEDED, 22.0).accepted
    assert warehouse.feed("pick_up", 23.0).accepted


def test_send_message_waits_for_its_result_too(warehouse: Automaton) -> None:
    _run(warehouse, ["pick_up"])
    warehouse.feed("D", 10.0)
    assert warehouse.feed("go_to", 20.0).reason == 'waiting for send_message /control_arm "pick_up D"'


def test_a_result_with_nothing_pending_is_rejected(warehouse: Automaton) -> None:
    step = warehouse.resolve(TaskStatus.SUCCEEDED, 0.0)
    assert not step.accepted
    assert "nothing is waiting" in step.reason


@pytest.mark.parametrize("status", [TaskStatus.FAILED, TaskStatus.CANCELLED])
def test_a_failed_action_returns_to_its_source_state_so_the_operator_can_retry(
    warehouse: Automaton, status: TaskStatus
) -> None:
    warehouse.feed("go_to", 0.0)
    warehouse.feed("B", 5.0)
    step = warehouse.resolve(status, 8.0)
    assert step.accepted
    assert step.note == f"set_navigation_goal B {status.value}: back in q2"
    assert warehouse.state.current == "q2"
    assert warehouse.state.pending is None
    assert warehouse.feed("C", 10.0).commands == [NavigateTo(waypoint="C")]


def test_instant_actions_do_not_wait_for_a_result(tmp_path: Path) -> None:
    automaton = _automaton(
        tmp_path,
        "initial_state: q0\ncooldown: 0\ntransitions:\n"
        "  - {from: q0, to: q0, with: forward, action: {type: velocity, linear: 0.3}}\n"
        "  - {from: q0, to: q0, with: halt, action: stop}\n",
    )
    assert automaton.feed("forward", 0.0).commands == [Velocity(0.3, 0.0)]
    assert automaton.state.pending is None
    assert automaton.feed("halt", 0.1).commands == [Stop()]
    assert automaton.feed("forward", 0.2).accepted


# --------------------------------------------------------------------------- always symbols


def test_stop_acts_in_every_state_even_during_the_cool_down(warehouse: Automaton) -> None:
    warehouse.feed("go_to", 0.0)
    step = warehouse.feed("STOP", 0.5)
    assert (step.accepted, step.commands, step.transition) == (True, [Stop()], None)
    assert warehouse.state.current == "q2"


def test_stop_while_an_action_runs_sends_stop_and_keeps_waiting_for_the_result(warehouse: Automaton) -> None:
    warehouse.feed("go_to", 0.0)
    warehouse.feed("B", 5.0)
    assert warehouse.feed("stop", 6.0).commands == [Stop()]
    assert warehouse.state.pending is not None


def test_cancel_sends_cancel_and_clears_the_pending_action(warehouse: Automaton) -> None:
    warehouse.feed("go_to", 0.0)
    warehouse.feed("B", 5.0)
    step = warehouse.feed("cancel", 6.0)
    assert step.commands == [Cancel()]
    assert step.note == "set_navigation_goal B cancelled: back in q2"
    assert warehouse.state.pending is None
    assert warehouse.state.current == "q2"
    assert warehouse.feed("C", 9.0).commands == [NavigateTo(waypoint="C")]


def test_always_symbols_do_not_restart_the_cool_down(warehouse: Automaton) -> None:
    warehouse.feed("go_to", 0.0)
    warehouse.feed("cancel", 3.0)
    assert warehouse.feed("B", 4.0).accepted


def test_the_always_table_can_be_replaced(tmp_path: Path) -> None:
    automaton = _automaton(
        tmp_path,
        "initial_state: q0\nalways: {halt: stop, slow: {type: velocity, linear: 0.1}}\n"
        "transitions:\n  - {from: q0, to: q0, with: stop}\n",
    )
    assert automaton.feed("halt", 0.0).commands == [Stop()]
    assert automaton.feed("slow", 0.0).commands == [Velocity(0.1, 0.0)]
    assert automaton.feed("stop", 0.0).commands == []  # an ordinary transition now


# --------------------------------------------------------------------------- cool-down


def test_input_within_the_cool_down_is_rejected_with_the_time_left(warehouse: Automaton) -> None:
    warehouse.feed("go_to", 0.0)
    step = warehouse.feed("B", 2.8)
    assert (step.accepted, step.reason, step.retry_at) == (False, "cool-down: 1.2 s left", 4.0)
    assert warehouse.feed("B", 3.9).reason == "cool-down: 0.1 s left"  # rejections do not restart it
    assert warehouse.feed("B", 4.0).accepted


def test_the_cool_down_comes_from_the_config(tmp_path: Path) -> None:
    automaton = _automaton(
        tmp_path, "initial_state: q0\ncooldown: 0.5\ntransitions:\n  - {from: q0, to: q0, with: wave}\n"
    )
    automaton.feed("wave", 0.0)
    assert not automaton.feed("wave", 0.4).accepted
    assert automaton.feed("wave", 0.5).accepted


def test_time_that_goes_backwards_is_rejected(warehouse: Automaton) -> None:
    warehouse.feed("go_to", 10.0)
    assert "backwards" in warehouse.feed("B", 5.0).reason


# --------------------------------------------------------------------------- events


def test_events_act_at_their_onset_only_and_nothing_is_ignored(warehouse: Automaton) -> None:
    assert warehouse.feed(Event("go_to", 0.0, since=0.0), 0.0).accepted
    held = warehouse.feed(Event("go_to", 0.1, since=0.0), 0.1)
    assert held.ignored and not held.accepted
    nothing = warehouse.feed(Event("nothing", 5.0, since=5.0), 5.0)
    assert nothing.ignored
    assert warehouse.last_rejection is None
    step = warehouse.feed(Event("B", 6.0, since=6.0), 6.0)
    assert step.commands == [NavigateTo(waypoint="B")]


def test_an_onset_refused_for_the_cool_down_is_taken_when_it_ends_if_still_held(warehouse: Automaton) -> None:
    warehouse.feed(Event("go_to", 0.0, since=0.0), 0.0)
    assert not warehouse.feed(Event("B", 1.0, since=1.0), 1.0).accepted
    assert warehouse.feed(Event("B", 3.0, since=1.0), 3.0).ignored
    step = warehouse.feed(Event("B", 4.0, since=1.0), 4.0)
    assert step.commands == [NavigateTo(waypoint="B")]


def test_a_refused_onset_is_forgotten_once_the_gesture_changes(warehouse: Automaton) -> None:
    warehouse.feed(Event("go_to", 0.0, since=0.0), 0.0)
    warehouse.feed(Event("B", 1.0, since=1.0), 1.0)
    warehouse.feed(Event("nothing", 2.0, since=2.0), 2.0)
    assert warehouse.feed(Event("B", 4.5, since=1.0), 4.5).ignored
    assert warehouse.state.current == "q2"


# --------------------------------------------------------------------------- $with, ranges, actions


def test_with_is_interpolated_into_every_string_of_the_action(tmp_path: Path) -> None:
    automaton = _automaton(
        tmp_path,
        "initial_state: q0\ntransitions:\n"
        "  - from: q0\n    to: q0\n    with: A-Z\n    action:\n      type: send_message\n"
        "      message:\n        type: std_msgs.msg.String\n        topic: /bins/$with\n"
        "        fields: {data: pick_up $with, nested: {items: [$with, 3, {letter: $with$with}]}}\n",
    )
    (command,) = automaton.feed("d", 0.0).commands
    assert command == Publish(
        "/bins/D", STRING, {"data": "pick_up D", "nested": {"items": ["D", 3, {"letter": "DD"}]}}
    )


def test_digit_ranges_lists_and_names_match_case_insensitively(tmp_path: Path) -> None:
    automaton = _automaton(
        tmp_path,
        "initial_state: q0\ncooldown: 0\ntransitions:\n"
        "  - {from: q0, to: q0, with: 0-9, action: {type: set_navigation_goal, coordinate: shelf_$with}}\n"
        "  - {from: q0, to: q0, with: [a-c, Dock], action: {type: set_navigation_goal, coordinate: $with}}\n",
    )
    assert automaton.feed("7", 0.0).commands == [NavigateTo(waypoint="shelf_7")]
    automaton.resolve("succeeded", 0.0)
    assert automaton.feed("B", 1.0).commands == [NavigateTo(waypoint="B")]
    automaton.resolve("succeeded", 1.0)
    assert automaton.feed("DOCK", 2.0).commands == [NavigateTo(waypoint="Dock")]
    automaton.resolve("succeeded", 2.0)
    assert automaton.feed("d", 3.0).reason == "no transition from q0 with 'd' (expects 0-9, a-c, Dock)"


@pytest.mark.parametrize(
    ("coordinate", "command"),
    [
        ("[1.5, -2]", NavigateTo(x=1.5, y=-2.0)),
        ("[1.5, -2, 0.5]", NavigateTo(x=1.5, y=-2.0, yaw=0.5)),
        ("{x: 1.5, y: -2, yaw: 0.5}", NavigateTo(x=1.5, y=-2.0, yaw=0.5)),
        ("{waypoint: dock}", NavigateTo(waypoint="dock")),
        ("dock", NavigateTo(waypoint="dock")),
    ],
)
def test_navigation_goals_take_waypoints_and_positions(
    tmp_path: Path, coordinate: str, command: NavigateTo
) -> None:
    automaton = _automaton(
        tmp_path,
        HEAD + "  - {from: q0, to: q0, with: go, action: {type: set_navigation_goal, coordinate: "
        f"{coordinate}}}}}\n",
    )
    assert automaton.feed("go", 0.0).commands == [command]


# --------------------------------------------------------------------------- macros in the automaton

_MACRO_AUTOMATON = """\
initial_state: q0
cooldown: 4
macros:
  fetch: macros/fetch.txt
transitions:
  - {from: q0, to: q2, with: go_to}
  - {from: q2, to: q0, with: A-Z, action: {type: set_navigation_goal, coordinate: $with}}
  - {from: q0, to: q1, with: pick_up}
  - from: q1
    to: q0
    with: A-Z
    action: {type: send_message, message: {type: t, topic: /arm, fields: {data: $with}}}
  - {from: q0, to: q0, with: fetch, action: {type: run_macro, macro: fetch}}
"""


def _macro_automaton(tmp_path: Path, macro: str) -> Automaton:
    (tmp_path / "macros").mkdir()
    (tmp_path / "macros" / "fetch.txt").write_text(macro)
    return _automaton(tmp_path, _MACRO_AUTOMATON)


def test_run_macro_feeds_its_symbols_as_each_action_resolves_without_cool_down(tmp_path: Path) -> None:
    automaton = _macro_automaton(tmp_path, "go_to\nb\npick_up\nc\n")
    first = automaton.feed("fetch", 0.0)
    assert first.commands == [NavigateTo(waypoint="B")]
    assert first.state.queue == ("pick_up", "c")
    assert (
        automaton.feed("go_to", 1.0).reason
        == "waiting for set_navigation_goal B (macro fetch, 2 symbols left)"
    )
    second = automaton.resolve("succeeded", 1.5)
    assert second.commands == [Publish("/arm", "t", {"data": "C"})]
    assert automaton.resolve("succeeded", 2.0).state == AutomatonState(current="q0", last_input_t=0.0)


def test_a_failed_action_aborts_the_rest_of_the_macro(tmp_path: Path) -> None:
    automaton = _macro_automaton(tmp_path, "go_to\nb\npick_up\nc\n")
    automaton.feed("fetch", 0.0)
    step = automaton.resolve("failed", 1.0)
    assert step.commands == []
    assert "macro fetch aborted with 2 symbols not run" in step.note
    assert automaton.state == AutomatonState(current="q2", last_input_t=0.0)


def test_cancel_drops_a_running_macro(tmp_path: Path) -> None:
    automaton = _macro_automaton(tmp_path, "go_to\nb\npick_up\nc\n")
    automaton.feed("fetch", 0.0)
    assert automaton.feed("cancel", 1.0).commands == [Cancel()]
    assert not automaton.state.busy


def test_a_macro_the_automaton_would_refuse_is_an_error_naming_its_file_and_line(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"fetch\.txt:4: macro fetch: 'drop_down': no transition from q0"):
        _macro_automaton(tmp_path, "go_to\nb\n# then\ndrop_down\n")


def test_a_macro_cannot_run_a_macro(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"fetch\.txt:1: .*cannot run another macro"):
        _macro_automaton(tmp_path, "fetch\n")


def test_a_missing_macro_file_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"automaton\.yaml:4: macros\.fetch: macro fetch: Could not read"):
        _automaton(tmp_path, _MACRO_AUTOMATON)


@pytest.mark.parametrize(
    "where", ["../secret.txt", "/dev/zero", "{outside}/secret.txt", "macros/link.txt"], ids=str
)
def test_an_automaton_cannot_name_a_macro_outside_its_folder_nor_quote_one(
    tmp_path: Path, where: str
) -> None:
    (tmp_path / "secret.txt").write_text("password123\n")
    folder = tmp_path / "automaton"
    (folder / "macros").mkdir(parents=True)
    (folder / "macros" / "link.txt").symlink_to(tmp_path / "secret.txt")
    text = _MACRO_AUTOMATON.replace("macros/fetch.txt", where.format(outside=tmp_path))
    with pytest.raises(
        ConfigError, match=r"automaton\.yaml:4: macros\.fetch: .*outside the automaton's folder"
    ) as err:
        _automaton(folder, text)
    assert "password123" not in str(err.value)


def test_a_macro_file_given_in_python_with_no_automaton_file_may_lie_anywhere(tmp_path: Path) -> None:
    (tmp_path / "fetch.txt").write_text("go_to\nb\n")
    data = yaml.safe_load(_MACRO_AUTOMATON.replace("macros/fetch.txt", str(tmp_path / "fetch.txt")))
    automaton = Automaton.from_spec(AutomatonSpec.model_validate(data))
    assert automaton.machine.macros == {"fetch": ("go_to", "b")}


def test_a_macro_run_from_the_wrapper_is_validated_first(warehouse: Automaton) -> None:
    refused = warehouse.run_macro(["go_to", "b", "drop_down"], 0.0, name="bad")
    assert not refused.accepted
    assert refused.reason.startswith("macro bad: symbol 3 'drop_down': no transition from q0")
    assert warehouse.state == AutomatonState(current="q0")
    assert warehouse.run_macro(["go_to", "b"], 0.0).commands == [NavigateTo(waypoint="B")]


# --------------------------------------------------------------------------- purity and replay


def test_the_core_never_changes_the_state_it_is_given() -> None:
    machine = load_automaton("warehouse")
    start = machine.initial_state()
    first = machine.step(start, "go_to", 0.0)
    again = machine.step(start, "go_to", 0.0)
    assert start == AutomatonState(current="q0")
    assert first == again
    with pytest.raises(AttributeError):
        start.current = "q1"  # type: ignore[misc]


def test_a_recorded_stream_replays_to_the_same_commands() -> None:
    recording: list[tuple[float, str, str]] = [
        (0.0, "event", "go_to"),
        (0.1, "held", "go_to"),
        (1.0, "event", "B"),
        (4.2, "held", "B"),
        (5.0, "event", "pick_up"),
        (9.0, "result", "succeeded"),
        (10.0, "event", "pick_up"),
        (14.5, "event", "d"),
        (15.0, "result", "failed"),
        (20.0, "event", "e"),
        (21.0, "event", "stop"),
        (22.0, "result", "succeeded"),
        (23.0, "event", "nothing"),
        (27.0, "event", "go_to"),
        (31.0, "event", "c"),
        (32.0, "event", "cancel"),
    ]

    def replay() -> list[tuple[bool, str, list[Command]]]:
        automaton = Automaton.load("warehouse")
        since: dict[str, float] = {}
        out = []
        for t, kind, value in recording:
            if kind == "result":
                step = automaton.resolve(value, t)
            else:
                since = since if kind == "held" else {value: t}
                step = automaton.feed(Event(value, t, since=since.get(value, t)), t)
            out.append((step.accepted, step.reason, step.commands))
        return out

    first, second = replay(), replay()
    assert first == second
    commands = [c for _, _, cs in first for c in cs]
    assert commands == [
        NavigateTo(waypoint="B"),
        Publish("/control_arm", STRING, {"data": "pick_up D"}),
        Publish("/control_arm", STRING, {"data": "pick_up E"}),
        Stop(),
        NavigateTo(waypoint="C"),
        Cancel(),
    ]


# --------------------------------------------------------------------------- validation


def _problems(tmp_path: Path, text: str, vocabulary: list[str] | None = None) -> list[str]:
    path = _write(tmp_path, text)
    data, lines = load_document(path)
    spec = AutomatonSpec.model_validate(data)
    return [str(p) for p in validate_automaton(spec, path, lines, vocabulary)]


def test_the_shipped_automaton_has_no_problems() -> None:
    path = resolve_config("automata", "warehouse")
    spec = AutomatonSpec.load(path)
    assert validate_automaton(spec, path) == []


def test_an_unknown_initial_state_is_reported_on_its_line(tmp_path: Path) -> None:
    problems = _problems(tmp_path, "transitions:\n  - {from: q0, to: q1, with: a}\ninitial_state: q00\n")
    assert problems == [
        f"{tmp_path}/automaton.yaml:3: initial_state: initial state 'q00' is not the source or target of "
        "any transition (did you mean 'q0'?); states: q0, q1"
    ]


def test_unreachable_states_and_states_with_no_way_out_are_reported(tmp_path: Path) -> None:
    problems = _problems(
        tmp_path,
        "initial_state: q0\n"
        "transitions:\n"
        "  - {from: q0, to: q1, with: a}\n"
        "  - {from: q1, to: q0, with: b}\n"
        "  - {from: q0, to: trap, with: c}\n"
        "  - from: island\n"
        "    to: q0\n"
        "    with: d\n",
    )
    assert problems == [
        f"{tmp_path}/automaton.yaml:6: transitions[3].from: state 'island' is unreachable from the initial "
        "state 'q0'",
        f"{tmp_path}/automaton.yaml:5: warning: transitions[2].to: state 'trap' has no way out: only stop, "
        "cancel act there",
    ]


def test_two_transitions_matching_one_symbol_are_reported(tmp_path: Path) -> None:
    problems = _problems(
        tmp_path,
        HEAD + "  - {from: q0, to: q0, with: A-Z}\n  - {from: q0, to: q0, with: b}\n",
    )
    assert problems == [
        f"{tmp_path}/automaton.yaml:4: transitions[1].with: two transitions leave 'q0' with 'b': this one "
        "and transitions[0] (line 3)"
    ]


@pytest.mark.parametrize(
    ("trigger", "message"),
    [
        ("Z-A", "malformed range 'Z-A': it runs backwards (write A-Z)"),
        ("A-z", "malformed range 'A-z': both ends must be digits, or letters of the same case"),
        ("A-9", "malformed range 'A-9': both ends must be digits, or letters of the same case"),
        ("0-10", "malformed range '0-10': a range is two single characters joined by '-', like A-Z or 0-9"),
        ("A-", "malformed range 'A-': a range is two single characters joined by '-', like A-Z or 0-9"),
        ("'go to'", "symbol 'go to' contains spaces"),
    ],
)
def test_malformed_ranges_are_reported_on_their_line(tmp_path: Path, trigger: str, message: str) -> None:
    problems = _problems(
        tmp_path, f"initial_state: q0\ntransitions:\n  - from: q0\n    to: q0\n    with: {trigger}\n"
    )
    assert problems == [f"{tmp_path}/automaton.yaml:5: transitions[0].with: {message}"]


def test_a_malformed_item_of_a_with_list_is_reported_on_its_own_line(tmp_path: Path) -> None:
    problems = _problems(
        tmp_path,
        "initial_state: q0\ntransitions:\n  - from: q0\n    to: q0\n    with:\n      - A-C\n      - 9-0\n",
    )
    assert problems == [
        f"{tmp_path}/automaton.yaml:7: transitions[0].with[1]: malformed range '9-0': it runs backwards "
        "(write 0-9)"
    ]


def test_with_is_reported_where_one_symbol_has_two_spellings(tmp_path: Path) -> None:
    problems = _problems(
        tmp_path,
        "initial_state: q0\ntransitions:\n  - from: q0\n    to: q0\n    with: [b, A-Z]\n"
        "    action: {type: set_navigation_goal, coordinate: $with}\n",
    )
    assert problems == [
        f"{tmp_path}/automaton.yaml:5: transitions[0].with: $with is ambiguous: 'b' matches both 'b' and "
        "'A-Z', which spell it 'b' and 'B'"
    ]


def test_transitions_on_always_symbols_or_nothing_are_reported(tmp_path: Path) -> None:
    problems = _problems(
        tmp_path,
        HEAD + "  - {from: q0, to: q0, with: Stop}\n  - {from: q0, to: q0, with: nothing}\n",
    )
    assert problems == [
        f"{tmp_path}/automaton.yaml:3: transitions[0].with: 'Stop' always acts, so this transition "
        "never fires",
        f"{tmp_path}/automaton.yaml:4: transitions[1].with: 'nothing' means no gesture; the automaton "
        "ignores it",
    ]


def test_symbols_outside_the_gesture_vocabulary_are_reported(tmp_path: Path) -> None:
    vocabulary = [*"ABCDEFGHIKLMNOPQRSTUVWXY", "go_to", "pick_up", "stop"]
    problems = _problems(
        tmp_path,
        HEAD + "  - {from: q0, to: q1, with: pikc_up}\n  - {from: q1, to: q0, with: A-Z}\n",
        vocabulary,
    )
    assert problems == [
        f"{tmp_path}/automaton.yaml:3: transitions[0].with: 'pikc_up' is not a gesture of the vocabulary "
        "(did you mean 'pick_up'?)",
        f"{tmp_path}/automaton.yaml:4: warning: transitions[1].with: J, Z of A-Z are not gestures of the "
        "vocabulary",
        f"{tmp_path}/automaton.yaml:1: warning: always.cancel: always symbol 'cancel' is not a gesture of "
        "the vocabulary",
    ]


def test_an_invalid_automaton_cannot_be_built_and_the_error_lists_every_problem(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        HEAD + "  - {from: q0, to: q0, with: Z-A}\n  - {from: q9, to: q0, with: b}\n",
    )
    with pytest.raises(ConfigError) as err:
        load_automaton(path)
    assert str(err.value).splitlines() == [
        f"{path}:3: transitions[0].with: malformed range 'Z-A': it runs backwards (write A-Z)",
        f"{path}:4: transitions[1].from: state 'q9' is unreachable from the initial state 'q0'",
    ]


def test_problems_in_a_json_automaton_name_their_line(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        '{\n  "initial_state": "q0",\n  "transitions": [\n    {"from": "q0", "to": "q0", "with": "b"},\n'
        '    {"form": "q0", "to": "q0", "with": "c"}\n  ]\n}\n',
        "a.json",
    )
    with pytest.raises(
        ConfigError, match=r"a\.json:5: transitions\[1\]\.form: unknown key 'form' \(did you mean 'from'\?\)"
    ):
        load_automaton(path)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", r":1: the file is empty"),
        ("initial_state: [q0\n", r"invalid YAML"),
        ("initial_state: q0\ntransitions: go_to\n", r":2: transitions: Input should be a valid list"),
        ("initial_state: q0\ntransitions: []\n", r":2: transitions: List should have at least 1 item"),
        ("transitions:\n  - {from: q0, to: q0, with: a}\n", r":1: initial_state: Field required"),
        (
            "initial_state: q0\ntransitions:\n  - {form: q0, to: q0, with: a}\n",
            r":3: transitions\[0\]\.form: unknown key 'form' \(did you mean 'from'\?\)",
        ),
        (
            "initial_state: q0\ntransitions:\n  - {from: q0, to: q0, with: a, action: send_mesage}\n",
            r":3: transitions\[0\]\.action\.type: .*unknown action type 'send_mesage' "
            r"\(did you mean 'send_message'\?\)",
        ),
        (
            HEAD + "  - {from: q0, to: q0, with: a, action: {type: set_navigation_goal}}\n",
            r":3: transitions\[0\]\.action: .*a set_navigation_goal action needs 'coordinate'",
        ),
        (
            "initial_state: q0\ntransitions:\n  - from: q0\n    to: q0\n    with: a\n    action:\n"
            "      type: velocity\n      coordinate: dock\n",
            r":6: transitions\[0\]\.action: .*'coordinate' does not belong to a velocity action",
        ),
        (
            "initial_state: q0\ntransitions:\n  - from: q0\n    to: q0\n    with: a\n    action:\n"
            "      type: set_navigation_goal\n      coordinate: [1]\n",
            r":8: transitions\[0\]\.action\.coordinate: .*\[x, y\] or \[x, y, yaw\], got 1 values",
        ),
        (
            "initial_state: q0\ntransitions:\n  - from: q0\n    to: q0\n    with: a\n    action:\n"
            "      type: send_message\n      message: {type: t, topc: /x}\n",
            r":8: transitions\[0\]\.action\.message\.topc: unknown key 'topc' \(did you mean 'topic'\?\)",
        ),
        (
            "initial_state: q0\ncooldown: -1\ntransitions:\n  - {from: q0, to: q0, with: a}\n",
            r":2: cooldown:",
        ),
        (
            "initial_state: q0\ntransitions:\n  - {from: q0, to: q0, with: {a: 1}}\n",
            r":3: transitions\[0\]\.with:",
        ),
        (
            "initial_state: q0\nalways: {stop: {type: run_macro, macro: m}}\n"
            "transitions:\n  - {from: q0, to: q0, with: a}\n",
            r":2: always\.stop: an always symbol must act at once",
        ),
    ],
)
def test_a_malformed_config_is_a_config_error_naming_file_and_line(
    tmp_path: Path, text: str, expected: str
) -> None:
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError, match=expected) as err:
        load_automaton(path)
    assert str(path) in str(err.value)
    assert isinstance(err.value, WigwagError)


def test_invalid_json_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"a\.json:1: invalid JSON"):
        load_automaton(_write(tmp_path, '{"initial_state": q0}', "a.json"))


def test_building_a_machine_from_a_spec_validates_it_too() -> None:
    spec = AutomatonSpec.model_validate(
        {"initial_state": "q0", "transitions": [{"from": "q0", "to": "q0", "with": "Z-A"}]}
    )
    with pytest.raises(ConfigError, match=r"<automaton>:1: transitions\[0\]\.with: malformed range"):
        Machine(spec)


# --------------------------------------------------------------------------- complexity

# Listing B.1 exactly as printed in seed 001: its messages have only "type" (the topic) and "data".
LISTING_B1 = {
    "initial_state": "q0",
    "transitions": [
        {"from": "q0", "to": "q1", "with": "pick_up", "action": None},
        {"from": "q0", "to": "q2", "with": "go_to", "action": None},
        {
            "from": "q2",
            "to": "q0",
            "with": "A-Z",
            "action": {"type": "set_navigation_goal", "coordinate": "$with"},
        },
        {
            "from": "q1",
            "to": "q3",
            "with": "A-Z",
            "action": {"type": "send_message", "message": {"type": "/control_arm", "data": "pick_up $with"}},
        },
        {
            "from": "q3",
            "to": "q0",
            "with": "drop_down",
            "action": {"type": "send_message", "message": {"type": "/control_arm", "data": "drop_down"}},
        },
        {"from": "q3", "to": "q4", "with": "go_to", "action": None},
        {
            "from": "q4",
            "to": "q3",
            "with": "A-Z",
            "action": {"type": "set_navigation_goal", "coordinate": "$with"},
        },
    ],
}


def test_the_shipped_seed_descriptor_scores_the_seeds_3_72(seed_automaton: Path) -> None:
    score = json_complexity(json.loads(seed_automaton.read_text()))
    assert score == pytest.approx(3.720213160872652, abs=1e-12)
    assert round(score, 2) == 3.72


def test_listing_b1_as_printed_scores_3_71_so_the_seeds_figure_is_for_the_shipped_file() -> None:
    assert json_complexity(LISTING_B1) == pytest.approx(3.709038749816932, abs=1e-12)


@pytest.mark.parametrize(
    ("value", "score"),
    [
        ("text", 1.05),
        (3, 1.05),
        (None, 1.05),
        ([], 1.05),
        ([1, 2], 1.05 * (1.05 + 1)),
        ({}, 1.05 * 1.05),
        ({"a": 1, "b": "x"}, 1.05 * 1.05 * (1.05 + 1)),
    ],
)
def test_complexity_scores_scalars_arrays_and_objects_as_the_javascript_does(
    value: object, score: float
) -> None:
    assert json_complexity(value) == pytest.approx(score, abs=1e-12)


def test_complexity_scores_object_values_with_the_default_depth_factor_as_the_listing_does() -> None:
    # The listing's object branch calls getComplexity(Object.values(json)) without d.
    assert json_complexity([1, {"a": [2, 3]}], d=2.0) == pytest.approx(10.62025, abs=1e-12)


def test_complexity_of_a_boolean_is_an_error_as_in_the_listing() -> None:
    with pytest.raises(ValueError, match="Couldn't get complexity"):
        json_complexity({"a": True})
