"""Configuration files: errors name file, line and field; unknown keys get a hint."""

from __future__ import annotations

from pathlib import Path

import pytest

from wigwag.app import check_file
from wigwag.cli import check
from wigwag.config import resolve_config, shipped_configs
from wigwag.control.teleop import TeleopProfile
from wigwag.errors import ConfigError
from wigwag.recognizers import AngleTemplates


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
