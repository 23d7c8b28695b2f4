"""Configuration files: errors name file, line and field; unknown keys get a hint."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from tests.fuzzing import HOSTILE_YAML
from wigwag.app import automaton_controller, load_teleop, teleop_stages
from wigwag.checks import check_file
from wigwag.cli.configs import check
from wigwag.config import (
    MAX_CONFIG_BYTES,
    MAX_CONFIG_VALUES,
    SHIPPED_ALIASES,
    load_document,
    resolve_config,
    shipped_aliases,
    shipped_configs,
)
from wigwag.control.teleop import TeleopProfile
from wigwag.errors import ConfigError, MalformedConfigError
from wigwag.filter import MAX_WINDOW
from wigwag.learn.sequence_training import load_recognizer_options
from wigwag.recognizers import AngleTemplates
from wigwag.robots.options import build_robot, load_robot_options


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_wrong_type_is_reported_with_file_line_and_field(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        "g.yaml",
        "gestures:\n"
        "  - gesture_name: wave\n"
        "    right_shoulder: {angle: 90, error: 20}\n"
        "    right_elbow:\n"
        "      angle: ninety\n"
        "      error: 20\n",
    )
    with pytest.raises(ConfigError) as err:
        AngleTemplates.load(path)
    assert f"{path}:5: gestures[0].right_elbow.angle:" in str(err.value)


def test_an_unknown_key_suggests_the_nearest_field(tmp_path: Path) -> None:
    path = _write(
        tmp_path, "g.yaml", "gestures:\n  - gesture_name: wave\n    right_sholder: {angle: 90, error: 20}\n"
    )
    with pytest.raises(
        ConfigError,
        match=r"g\.yaml:3: gestures\[0\]\.right_sholder: unknown key .*did you mean 'right_shoulder'",
    ):
        AngleTemplates.load(path)


def test_an_out_of_range_angle_is_rejected(tmp_path: Path) -> None:
    path = _write(
        tmp_path, "g.yaml", "gestures:\n  - gesture_name: w\n    right_elbow: {angle: 400, error: 20}\n"
    )
    with pytest.raises(
        ConfigError, match=r":3: gestures\[0\]\.right_elbow\.angle: .*less than or equal to 360"
    ):
        AngleTemplates.load(path)


def test_malformed_yaml_names_the_line(tmp_path: Path) -> None:
    path = _write(tmp_path, "g.yaml", "gestures:\n  - gesture_name: w\n    right_elbow: {angle: 4\n")
    with pytest.raises(ConfigError, match=r"g\.yaml:\d+: invalid YAML"):
        AngleTemplates.load(path)


def test_an_empty_or_missing_file_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="empty"):
        AngleTemplates.load(_write(tmp_path, "e.yaml", ""))
    with pytest.raises(ConfigError, match="Could not read"):
        AngleTemplates.load(tmp_path / "missing.yaml")


def test_yaml_is_loaded_safely_without_constructing_python_objects(tmp_path: Path) -> None:
    path = _write(tmp_path, "g.yaml", "gestures: !!python/object/apply:os.system ['echo pwned']\n")
    with pytest.raises(ConfigError):
        AngleTemplates.load(path)


def test_teleop_mapping_errors_name_the_gesture(tmp_path: Path) -> None:
    path = _write(tmp_path, "t.yaml", "mappings:\n  forward: {linear: 0.3}\n  left: {angualr: 1.0}\n")
    with pytest.raises(ConfigError, match=r"t\.yaml:3: mappings\.left.*angualr"):
        TeleopProfile.load(path)


def test_teleop_rejects_infinite_speeds_and_a_filter_window_smaller_than_k(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="linear"):
        TeleopProfile.load(_write(tmp_path, "a.yaml", "mappings:\n  forward: {linear: .inf}\n"))
    with pytest.raises(ConfigError, match=r"b\.yaml:1: filter: .*cannot exceed"):
        TeleopProfile.load(_write(tmp_path, "b.yaml", "filter: {k: 5, n: 3}\nmappings:\n  stop: stop\n"))


def test_shipped_configs_resolve_by_name_and_unknown_names_get_a_hint() -> None:
    assert resolve_config("gestures", "marshalling") == shipped_configs("gestures")["marshalling"]
    with pytest.raises(ConfigError, match="did you mean 'marshalling'"):
        resolve_config("gestures", "marshaling")


def test_a_former_shipped_name_resolves_to_the_renamed_file_and_is_listed_only_as_an_alias() -> None:
    for kind in ("finger_codes", "teleop"):
        assert resolve_config(kind, "seed002") == shipped_configs(kind)["finger_bits"]
        assert resolve_config(kind, "seed002_literal") == shipped_configs(kind)["finger_bits_literal"]
        assert "seed002" not in shipped_configs(kind)
        assert shipped_configs(kind, aliases=True)["seed002"] == shipped_configs(kind)["finger_bits"]
        former = {"finger_bits": ["seed002"], "finger_bits_literal": ["seed002_literal"]}
        assert shipped_aliases(kind) == former
    assert shipped_aliases("gestures") == {}


def test_every_alias_names_a_shipped_file() -> None:
    for kind, aliases in SHIPPED_ALIASES.items():
        assert set(aliases.values()) <= set(shipped_configs(kind)), kind
        assert not set(aliases) & set(shipped_configs(kind)), kind


def test_check_validates_every_shipped_file() -> None:
    shipped = ("gestures", "teleop", "finger_codes")
    kinds = {check_file(path) for kind in shipped for path in shipped_configs(kind).values()}
    assert kinds == set(shipped)


def test_check_command_returns_1_and_names_the_bad_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    good = shipped_configs("gestures")["custom"]
    bad = _write(tmp_path, "bad.yaml", "gestures:\n  - gesture_name: x\n    left_elbow: {angle: 1}\n")
    assert check([good]) == 0
    assert check([good, bad]) == 1
    assert "bad.yaml:3" in capsys.readouterr().err


def test_check_refuses_a_file_of_unknown_kind(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot tell what this file configures"):
        check_file(_write(tmp_path, "x.yaml", "speed: 3\n"))


# --------------------------------------------------------------------------- limits and malformed files


def test_an_alias_bomb_is_refused_in_well_under_a_second_naming_file_and_line(tmp_path: Path) -> None:
    path = tmp_path / "bomb.yaml"
    path.write_bytes(dict(HOSTILE_YAML)["alias bomb"])
    started = time.perf_counter()
    with pytest.raises(
        MalformedConfigError, match=rf"bomb\.yaml:\d+: .*more than {MAX_CONFIG_VALUES} values"
    ):
        load_document(path)
    assert time.perf_counter() - started < 1.0


def test_anchors_aliases_and_merge_keys_still_work(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        "p.yaml",
        "slow: &slow {linear: 0.1}\n"
        "base: &base {deadman_timeout: 0.4, description: base}\n"
        "profile:\n"
        "  <<: *base\n"
        "  description: mine\n"
        "  mappings: {forward: *slow, crawl: *slow}\n",
    )
    data, lines = load_document(path)
    assert data["profile"] == {
        "deadman_timeout": 0.4,
        "description": "mine",
        "mappings": {"forward": {"linear": 0.1}, "crawl": {"linear": 0.1}},
    }
    assert lines[("profile", "mappings", "crawl")] == 6


@pytest.mark.parametrize(
    ("name", "document", "message"),
    [
        ("invalid UTF-8", b"mappings:\n  stop: \xff\xfe\n", r"t\.yaml:2: file is not UTF-8"),
        ("NUL byte", b"mappings:\n  stop: stop\x00\n", r"t\.yaml:2: invalid YAML: character #x0000"),
        ("recursive alias", b"mappings: &m {a: *m}\n", r"t\.yaml:1: mappings\.a: recursive alias"),
        ("deep nesting", b"mappings: " + b"[" * 5000 + b"]" * 5000, r"t\.yaml:1: invalid YAML: .*nesting"),
        (
            "unhashable key",
            b"mappings:\n  ? [1, 2]\n  : stop\n",
            r"t\.yaml:2: mappings: a key must be a plain",
        ),
        (
            "huge integer",
            b"deadman_timeout: " + b"9" * 5000 + b"\n",
            r"t\.yaml:1: deadman_timeout: integer too",
        ),
        ("python tag", b"mappings: !!python/name:os.system\n", r"t\.yaml:1: mappings: unsupported YAML tag"),
    ],
)
def test_a_malformed_file_is_a_config_error_naming_file_and_line_for_check_and_run(
    name: str, document: bytes, message: str, tmp_path: Path
) -> None:
    path = tmp_path / "t.yaml"
    path.write_bytes(document)
    with pytest.raises(MalformedConfigError, match=message):
        check_file(path)
    with pytest.raises(MalformedConfigError, match=message):
        TeleopProfile.load(path)


@pytest.mark.parametrize(
    ("document", "message"),
    [
        (
            b'{"mappings": {"stop": "stop"}, "deadman_timeout": ' + b"9" * 5000 + b"}",
            r"t\.json:1: integer too",
        ),
        (b'{"mappings": ' + b"[" * 100000 + b"]" * 100000 + b"}", r"t\.json: JSON nested deeper"),
        (b'{"mappings": {"stop": "stop"},\n "deadman_timeout": NaN}', r"t\.json:2: invalid JSON: NaN"),
        (b'{"mappings": {"stop": "\xff"}}', r"t\.json:1: file is not UTF-8"),
    ],
    ids=["huge integer", "deep nesting", "NaN", "invalid UTF-8"],
)
def test_a_malformed_json_file_is_a_config_error_naming_the_file(
    document: bytes, message: str, tmp_path: Path
) -> None:
    path = tmp_path / "t.json"
    path.write_bytes(document)
    with pytest.raises(MalformedConfigError, match=message):
        TeleopProfile.load(path)


def test_a_json_file_gets_lines_in_its_errors(tmp_path: Path) -> None:
    path = _write(tmp_path, "t.json", '{\n  "mappings": {\n    "left": {"angualr": 1.0}\n  }\n}\n')
    with pytest.raises(ConfigError, match=r"t\.json:3: mappings\.left\..*angualr.*unknown key"):
        TeleopProfile.load(path)


def test_a_config_larger_than_the_limit_is_refused_without_reading_it_all(tmp_path: Path) -> None:
    large = tmp_path / "large.yaml"
    with large.open("wb") as handle:
        handle.truncate(MAX_CONFIG_BYTES + 1)  # sparse: nothing to read, but too large all the same
    with pytest.raises(
        MalformedConfigError, match=rf"large\.yaml: file larger than the limit of {MAX_CONFIG_BYTES}"
    ):
        load_document(large)


def test_a_device_given_as_a_config_is_refused_unread() -> None:
    with pytest.raises(MalformedConfigError, match="Could not read /dev/zero: not a regular file"):
        load_document(Path("/dev/zero"))


def test_check_accepts_an_automaton_holding_a_boolean_as_run_does(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(
        tmp_path,
        "a.yaml",
        "initial_state: q0\ntransitions:\n"
        "  - {from: q0, to: q0, with: go, action: {type: send_message,\n"
        "     message: {type: std_msgs.msg.Bool, topic: /go, fields: {data: true}}}}\n",
    )
    automaton_controller(path)
    assert check([path]) == 0
    assert "valid automata file" in " ".join(capsys.readouterr().out.split())


def test_check_refuses_a_teleop_window_that_run_could_not_build(tmp_path: Path) -> None:
    path = _write(tmp_path, "t.yaml", "filter: {k: 2, n: 10000000000000000000}\nmappings: {stop: stop}\n")
    with pytest.raises(ConfigError, match=rf"t\.yaml:1: filter\.n: .*less than or equal to {MAX_WINDOW}"):
        check_file(path)
    with pytest.raises(ConfigError, match=r"t\.yaml:1: filter\.n"):
        teleop_stages(load_teleop(path, gestures="marshalling"))


def test_robot_options_are_checked_against_the_back_end_naming_file_line_and_a_hint(tmp_path: Path) -> None:
    path = _write(tmp_path, "robot.yaml", "max_linear: 0.3\nmax_angualr: 1.0\n")
    with pytest.raises(
        ConfigError, match=r"robot\.yaml:2: max_angualr: unknown key .*did you mean 'max_angular'"
    ):
        build_robot("sim", options=path)
    path = _write(tmp_path, "robot.yaml", "max_linear: fast\n")
    with pytest.raises(ConfigError, match=r"robot\.yaml:1: max_linear: Input should be a valid number"):
        build_robot("sim", options=path)
    path = _write(tmp_path, "robot.yaml", "max_linear: -1\n")
    with pytest.raises(ConfigError, match=r"robot\.yaml: robot sim refused these options: .*max_linear"):
        build_robot("sim", options=path)
    path = _write(tmp_path, "robot.yaml", "stamped: maybe\nnamespace: /r1\n")
    with pytest.raises(ConfigError, match=r"robot\.yaml:1: stamped: Input should be a valid boolean"):
        load_robot_options(path, "ros2")
    path = _write(tmp_path, "robot.yaml", "x: 1.0e300\ny: 1.0\n")
    with pytest.raises(ConfigError, match=r"robot\.yaml:1: x: Input should be less than or equal to"):
        build_robot("sim", world="warehouse", options=path)
    assert build_robot("sim", options=_write(tmp_path, "robot.yaml", "max_linear: 0.3\n")).max_linear == 0.3


def test_recognizer_options_are_checked_before_training_naming_file_and_line(tmp_path: Path) -> None:
    path = _write(tmp_path, "hmm.yaml", "n_states: 9\nn_state: 3\n")
    with pytest.raises(ConfigError, match=r"hmm\.yaml:2: n_state: unknown key .*did you mean 'n_states'"):
        load_recognizer_options(path, "hmm")
    path = _write(tmp_path, "hmm.yaml", "n_states: 90\nresample_to: 60\n")
    with pytest.raises(ConfigError, match=r"hmm\.yaml: hmm: need 1 <= n_states <= resample_to"):
        load_recognizer_options(path, "hmm")
    path.write_bytes(b"n_states: \xff\n")
    with pytest.raises(ConfigError, match=r"hmm\.yaml:1: file is not UTF-8"):
        load_recognizer_options(path, "hmm")
    assert load_recognizer_options(_write(tmp_path, "hmm.yaml", "# none yet\n"), "hmm") == {}
    assert load_recognizer_options(_write(tmp_path, "hmm.yaml", "n_states: 5\n"), "hmm") == {"n_states": 5}
