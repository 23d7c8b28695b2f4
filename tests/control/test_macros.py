"""Macros (seed 001's macro mode): files, validation against an automaton, record and replay."""

from __future__ import annotations

from pathlib import Path

import pytest

from wigwag.control.automaton import Automaton, AutomatonState, Step, load_automaton
from wigwag.control.macros import (
    MAX_MACRO_BYTES,
    MacroRecorder,
    read_macro,
    read_macro_lines,
    validate_macro,
    validate_macro_file,
    write_macro,
)
from wigwag.errors import ConfigError
from wigwag.types import Command, NavigateTo, Publish, TaskStatus

CONTROLLER = Path("hand_landmarks/asl_jjocram/controller")
STRING = "std_msgs.msg.String"


@pytest.fixture
def seed_controller(shared_data: Path) -> Path:
    folder = shared_data / CONTROLLER
    if not (folder / "macro_test.txt").is_file():
        pytest.skip(f"seed 001's controller files not found in {folder}")
    return folder


def _run_macro(automaton: Automaton, symbols: list[str], t: float = 0.0) -> list[Step]:
    """Run a macro, reporting success for every action the robot starts."""
    steps = [automaton.run_macro(symbols, t, name="test")]
    while automaton.state.pending is not None:
        t += 1.0
        steps.append(automaton.resolve(TaskStatus.SUCCEEDED, t))
    return steps


def _commands(steps: list[Step]) -> list[Command]:
    return [command for step in steps for command in step.commands]


# --------------------------------------------------------------------------- files


def test_the_seeds_macro_file_reads_as_one_symbol_per_line(seed_controller: Path) -> None:
    assert read_macro(seed_controller / "macro_test.txt") == ["pick_up", "a", "go_to", "b", "drop_down"]


def test_blank_lines_and_comments_are_skipped_and_lines_are_kept(tmp_path: Path) -> None:
    path = tmp_path / "m.txt"
    path.write_text("# fetch a parcel\n\npick_up\n  a   # parcel A\n\n#go_to\ndrop_down\n")
    assert read_macro_lines(path) == [(3, "pick_up"), (4, "a"), (7, "drop_down")]


def test_two_symbols_on_one_line_are_an_error_naming_file_and_line(tmp_path: Path) -> None:
    path = tmp_path / "m.txt"
    path.write_text("go_to\ngo_to B\n")
    with pytest.raises(ConfigError, match=rf"^{path}:2: one symbol per line, got 2 words$"):
        read_macro(path)


def test_a_missing_or_binary_macro_file_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="Could not read macro"):
        read_macro(tmp_path / "absent.txt")
    binary = tmp_path / "b.txt"
    binary.write_bytes(b"\xff\xfe\x00go")
    with pytest.raises(ConfigError, match="not UTF-8"):
        read_macro(binary)


def test_a_macro_that_is_no_regular_file_or_too_large_is_refused_unread(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"Could not read macro /dev/zero: not a regular file"):
        read_macro("/dev/zero")
    large = tmp_path / "large.txt"
    large.write_text("go_to\n" * (MAX_MACRO_BYTES // 6 + 1))
    with pytest.raises(
        ConfigError, match=rf"large\.txt: macro file larger than the limit of {MAX_MACRO_BYTES}"
    ):
        read_macro(large)


def test_a_written_macro_reads_back_to_the_same_symbols(tmp_path: Path) -> None:
    path = tmp_path / "m.txt"
    symbols = ["go_to", "B", "pick_up", "D"]
    write_macro(path, symbols, header="warehouse run\nrecorded by a test")
    assert path.read_text().startswith("# warehouse run\n# recorded by a test\ngo_to\n")
    assert read_macro(path) == symbols


@pytest.mark.parametrize("symbol", ["", "go to", " B", "a#b"])
def test_a_symbol_that_could_not_be_read_back_is_not_written(tmp_path: Path, symbol: str) -> None:
    with pytest.raises(ValueError, match="cannot be written"):
        write_macro(tmp_path / "m.txt", ["go_to", symbol])


# --------------------------------------------------------------------------- validation


def test_the_seeds_macro_is_valid_for_the_seeds_automaton(seed_controller: Path) -> None:
    machine = load_automaton(seed_controller / "automata_descriptor.json")
    assert validate_macro_file(machine, seed_controller / "macro_test.txt") == [
        "pick_up",
        "a",
        "go_to",
        "b",
        "drop_down",
    ]


def test_the_seeds_macro_drives_the_warehouse_robot(seed_controller: Path) -> None:
    automaton = Automaton.load(seed_controller / "automata_descriptor.json")
    steps = _run_macro(automaton, read_macro(seed_controller / "macro_test.txt"))
    assert _commands(steps) == [
        Publish("/control_arm", STRING, {"data": "pick_up A"}),
        NavigateTo(waypoint="B"),
        Publish("/control_arm", STRING, {"data": "drop_down"}),
    ]
    assert automaton.state == AutomatonState(current="q0")


def test_the_warehouse_sequence_as_a_lowercase_macro_file_yields_the_seeds_commands(tmp_path: Path) -> None:
    path = tmp_path / "warehouse.txt"
    path.write_text("go_to\nb\npick_up\nd\ngo_to\nc\ndrop_down\n")
    automaton = Automaton.load("warehouse")
    steps = _run_macro(automaton, validate_macro_file(automaton, path))
    assert _commands(steps) == [
        NavigateTo(waypoint="B"),
        Publish("/control_arm", STRING, {"data": "pick_up D"}),
        NavigateTo(waypoint="C"),
        Publish("/control_arm", STRING, {"data": "drop_down"}),
    ]
    assert automaton.state.current == "q0"


def test_a_macro_the_automaton_would_refuse_names_the_file_line_and_reason(tmp_path: Path) -> None:
    path = tmp_path / "bad.txt"
    path.write_text("# bring parcel A to B\npick_up\na\n\ngo_to\npick_up\n")
    with pytest.raises(ConfigError) as err:
        validate_macro_file(load_automaton("warehouse"), path)
    assert str(err.value) == (
        f"{path}:6: this symbol would be refused: no transition from q4 with this symbol (expects A-Z)"
    )


def test_a_macro_is_checked_from_the_given_state_or_where_the_automaton_is() -> None:
    machine = load_automaton("warehouse")
    validate_macro(machine, ["b"], start_state="q2")
    with pytest.raises(
        ConfigError, match=r"^macro symbol 1: this symbol would be refused: no transition from q0"
    ):
        validate_macro(machine, ["b"])
    automaton = Automaton(machine)
    automaton.feed("go_to", 0.0)
    validate_macro(automaton, ["b"])
    validate_macro(machine.spec, ["go_to", "b"])
    with pytest.raises(ConfigError, match="unknown state 'q7'"):
        validate_macro(machine, ["b"], start_state="q7")


def test_cancel_inside_a_macro_must_be_its_last_symbol() -> None:
    machine = load_automaton("warehouse")
    validate_macro(machine, ["go_to", "stop", "b", "cancel"])
    with pytest.raises(
        ConfigError, match=r"macro symbol 2: this symbol would be refused: cancel ends a macro"
    ):
        validate_macro(machine, ["go_to", "cancel", "b"])


def test_nothing_of_a_refused_macro_runs() -> None:
    automaton = Automaton.load("warehouse")
    step = automaton.run_macro(["go_to", "b", "go_to", "pick_up"], 0.0, name="bad")
    assert not step.accepted
    assert step.commands == []
    assert automaton.state == AutomatonState(current="q0")


# --------------------------------------------------------------------------- recording


def test_the_recorder_keeps_accepted_symbols_in_the_automatons_spelling() -> None:
    automaton = Automaton.load("warehouse", dry_run=True)
    recorder = MacroRecorder()
    for t, symbol in enumerate(
        ["go_to", "b", "drop_down", "pick_up", "stop", "d", "go_to", "c", "drop_down"]
    ):
        step = automaton.feed(symbol, t * 5.0)
        recorder.add(step)
    # drop_down in q0 was refused and stop is an always symbol: neither is recorded.
    assert recorder.symbols == ["go_to", "B", "pick_up", "D", "go_to", "C", "drop_down"]
    assert len(recorder) == 7


def test_a_recorded_macro_replays_to_the_commands_of_the_live_run(tmp_path: Path) -> None:
    live = Automaton.load("warehouse")
    recorder = MacroRecorder()
    commands: list[Command] = []
    for t, symbol in enumerate(["go_to", "b", "pick_up", "d", "go_to", "c", "drop_down"]):
        steps = [live.feed(symbol, t * 5.0)]
        if live.state.pending is not None:
            steps.append(live.resolve(TaskStatus.SUCCEEDED, t * 5.0 + 1.0))
        for step in steps:
            recorder.add(step)
            commands.extend(step.commands)
    path = tmp_path / "recorded.txt"
    recorder.save(path, header="live run")
    replay = Automaton.load("warehouse")
    assert _commands(_run_macro(replay, validate_macro_file(replay, path))) == commands
    assert replay.state.current == live.state.current == "q0"


def test_a_macro_run_while_recording_is_recorded_as_its_symbols(tmp_path: Path) -> None:
    (tmp_path / "go_b.txt").write_text("go_to\nb\n")
    (tmp_path / "a.yaml").write_text(
        "initial_state: q0\ncooldown: 0\nmacros: {go_b: go_b.txt}\ntransitions:\n"
        "  - {from: q0, to: q2, with: go_to}\n"
        "  - {from: q2, to: q0, with: A-Z, action: {type: set_navigation_goal, coordinate: $with}}\n"
        "  - {from: q0, to: q0, with: tour, action: {type: run_macro, macro: go_b}}\n"
    )
    automaton = Automaton.load(tmp_path / "a.yaml", dry_run=True)
    recorder = MacroRecorder()
    recorder.add(automaton.feed("tour", 0.0))
    assert recorder.symbols == ["go_to", "B"]
    recorder.clear()
    assert recorder.symbols == []


# ------------------------------------------------------------------ wigwag check on a macro


def test_check_validates_the_seeds_macro_as_a_macro_and_against_an_automaton(
    seed_controller: Path, tmp_path: Path
) -> None:
    from typer.testing import CliRunner

    from wigwag.cli import app

    runner = CliRunner()
    seed = str(seed_controller / "macro_test.txt")
    plain = runner.invoke(app, ["check", seed])
    assert plain.exit_code == 0, plain.output
    assert "valid macro of 5 symbols" in " ".join(plain.stdout.split())
    taken = runner.invoke(app, ["check", seed, "--automaton", "warehouse"])
    assert taken.exit_code == 0, taken.output
    assert "taken whole by automaton warehouse" in " ".join(taken.stdout.split())
    refused = tmp_path / "refused.txt"
    refused.write_text("go_to\nnowhere\n", encoding="utf-8")
    said = runner.invoke(app, ["check", str(refused), "--automaton", "warehouse"])
    assert said.exit_code == 1
    assert f"{refused}:2: this symbol would be refused" in " ".join(said.stderr.split())
    two = tmp_path / "two.txt"
    two.write_text("pick_up\ngo_to B\n", encoding="utf-8")
    said = runner.invoke(app, ["check", str(two)])
    assert said.exit_code == 1 and f"{two}:2: one symbol per line" in " ".join(said.stderr.split())
