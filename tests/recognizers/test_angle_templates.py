"""Seed 000's template classifier: its own file, its Figure 20 rules, our shipped sets."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wigwag import jit
from wigwag.app import load_gestures
from wigwag.config import shipped_configs
from wigwag.errors import ConfigError
from wigwag.features.arm_angles import ARM_ANGLE_NAMES
from wigwag.recognizers import AngleTemplates, angle_row, literal_figure20_classify
from wigwag.recognizers.angle_templates import _TEMPLATE_RULE
from wigwag.types import NOTHING

TWO = """\
gestures:
  - gesture_name: "out"
    right_shoulder: {angle: 90.0, error: 20.0}
    right_elbow: {angle: 90.0, error: 20.0}
    left_shoulder: {angle: 0.0, error: 360.0}
    left_elbow: {angle: 0.0, error: 360.0}
  - gesture_name: "up"
    right_shoulder: {angle: 355.0, error: 20.0}
    right_elbow: {angle: 0.0, error: 181.0}
    left_shoulder: {angle: 0.0, error: 360.0}
    left_elbow: {angle: 0.0, error: 360.0}
"""


@pytest.fixture
def two(tmp_path: Path) -> AngleTemplates:
    path = tmp_path / "two.yaml"
    path.write_text(TWO)
    return AngleTemplates.load(path)


@pytest.fixture
def seed_file(shared_data: Path) -> Path:
    return shared_data / "body_poses" / "openpose_gesture_control" / "gestures.yaml"


def test_seed_000_gestures_yaml_loads_unchanged(seed_file: Path) -> None:
    templates = AngleTemplates.load(seed_file)
    assert templates.names == ["right", "left", "forward", "stop"]
    assert templates.angles[0].tolist() == [90.0, 0.0, 0.0, 0.0]
    assert templates.errors[2].tolist() == [45.0, 360.0, 45.0, 360.0]


# Golden table for the seed's own file: angles (rs, re, ls, le) -> gesture.
SEED_GOLDEN = [
    ((90, 0, 123, 321), "right"),  # right arm out, forearm up; left arm anything
    ((70, 20, 0, 0), "right"),  # both right joints exactly at their tolerance
    ((69.5, 0, 0, 0), NOTHING),  # shoulder half a degree over its tolerance
    ((12, 211, 270, 0), "left"),
    ((0, 150, 350, 10), "forward"),
    ((0, 90, 340, 10), "stop"),  # matches forward too; stop has the lower mean error (0 vs 5)
    ((0, 90, 350, 10), "forward"),  # equal mean errors (0): the first in the file wins
    ((180, 90, 0, 90), NOTHING),  # arms down
]


@pytest.mark.parametrize(("angles", "expected"), SEED_GOLDEN)
def test_seed_file_classifies_as_figure_20(seed_file: Path, angles: tuple[float, ...], expected: str) -> None:
    templates = AngleTemplates.load(seed_file)
    named = dict(zip(ARM_ANGLE_NAMES, angles, strict=True))
    assert templates.predict(angle_row(named))[0] == expected
    assert literal_figure20_classify(templates.names, templates.angles, templates.errors, angles) == expected


def test_angle_differences_wrap_around_360(two: AngleTemplates) -> None:
    assert two.predict(angle_row({"right_shoulder": 10.0, "right_elbow": 0.0}))[0] == "up"
    assert two.predict(angle_row({"right_shoulder": 340.0, "right_elbow": 0.0}))[0] == "up"
    assert two.predict(angle_row({"right_shoulder": 370.0, "right_elbow": 0.0}))[0] == "up"


def test_a_tolerance_above_180_ignores_the_joint_even_when_it_is_missing(two: AngleTemplates) -> None:
    assert two.predict(angle_row({"right_shoulder": 0.0}))[0] == "up"


def test_a_missing_checked_joint_gives_nothing(two: AngleTemplates) -> None:
    assert two.predict(angle_row({"right_shoulder": 90.0, "right_elbow": float("nan")}))[0] == NOTHING
    assert two.predict(angle_row({}))[0] == NOTHING


def test_unknown_joint_names_are_refused(two: AngleTemplates) -> None:
    with pytest.raises(KeyError, match="right_knee"):
        two.predict(angle_row({"right_knee": 10.0}))[0]


def _named_decision(templates: AngleTemplates, angles: dict[str, float]) -> tuple[str, float]:
    names, scores = templates.decision(angle_row(angles))
    return str(names[0]), float(scores[0])


def test_score_is_one_at_the_reference_and_falls_towards_the_tolerance(two: AngleTemplates) -> None:
    assert _named_decision(two, {"right_shoulder": 90.0, "right_elbow": 90.0}) == ("out", 1.0)
    name, score = _named_decision(two, {"right_shoulder": 100.0, "right_elbow": 90.0})
    assert name == "out"
    assert score == pytest.approx(1 - (10 / 20) / 2)
    assert _named_decision(two, {"right_shoulder": 180.0, "right_elbow": 90.0}) == (NOTHING, 0.0)


def test_vectorised_batch_agrees_with_the_literal_figure_20_loop_on_random_angles(
    two: AngleTemplates,
) -> None:
    rng = np.random.default_rng(7)
    angles = rng.uniform(0, 360, size=(3000, 4))
    angles[:1000, 0] = rng.normal(90, 15, 1000) % 360
    angles[:1000, 1] = rng.normal(90, 15, 1000) % 360
    angles[1000:2000, 0] = rng.normal(0, 15, 1000) % 360
    batch = two.predict(angles).tolist()
    literal = [literal_figure20_classify(two.names, two.angles, two.errors, row) for row in angles]
    assert batch == literal
    assert {"out", "up", NOTHING} <= set(batch)


def test_predict_and_score_follow_the_scikit_learn_shape(two: AngleTemplates) -> None:
    x = np.array([[90, 90, 0, 0], [0, 0, 0, 0], [200, 0, 0, 0]], dtype=float)
    assert two.predict(x).tolist() == ["out", "up", NOTHING]
    assert two.score(x, ["out", "up", "up"]) == pytest.approx(2 / 3)


@pytest.mark.parametrize("name", ["marshalling", "cycling", "custom"])
def test_shipped_sets_load_by_name_and_have_their_robot_meanings(name: str) -> None:
    templates = load_gestures(name)
    assert all(meaning for meaning in templates.meanings)
    expected = {
        "marshalling": {"forward", "left", "right", "stop", "slow_down"},
        "cycling": {"left", "left_alt", "right", "right_alt", "stop"},
        "custom": {"left", "right", "stop", "forward", "backward"},
    }[name]
    assert set(templates.classes_) == expected


def test_every_shipped_gesture_set_has_a_teleop_profile_mapping_all_its_gestures() -> None:
    from wigwag.app import load_teleop

    for name in shipped_configs("gestures"):
        profile = load_teleop(None, gestures=name)
        assert set(load_gestures(name).classes_) <= set(profile.mappings), name


def test_a_gesture_ignoring_every_joint_is_a_config_error_with_its_line(tmp_path: Path) -> None:
    path = tmp_path / "g.yaml"
    path.write_text("gestures:\n  - gesture_name: any\n    right_shoulder: {angle: 0, error: 200}\n")
    with pytest.raises(ConfigError, match=r"g\.yaml:2: gestures\[0\]: .*ignores every joint"):
        AngleTemplates.load(path)


needs_jit = pytest.mark.jit


def _both(templates: AngleTemplates, angles: np.ndarray) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """(compiled, numpy) decisions of a batch, after checking the scalar path gives the
    numpy answers too (names, and scores bit for bit)."""
    compiled = templates.decision(angles)
    with jit.disabled():
        reference = templates.decision(angles)
    scalar_names, scalar_scores = templates._scalar_decision(np.asarray(angles, dtype=float).tolist())
    assert scalar_names.tolist() == reference[0].tolist()
    np.testing.assert_array_equal(scalar_scores, reference[1])
    return compiled, reference


@needs_jit
@pytest.mark.parametrize("count", [1, 10, 300])
def test_the_compiled_rule_gives_the_numpy_rules_names_and_exact_scores(count: int) -> None:
    rng = np.random.default_rng(count)
    refs = rng.choice([0.0, 45.0, 90.0, 180.0, 270.0, 355.0], (count, 4)) + rng.uniform(-5, 5, (count, 4))
    errors = rng.choice([0.0, 10.0, 30.0, 90.0, 180.0, 181.0, 360.0], (count, 4))
    errors[:, 0] = np.minimum(errors[:, 0], 90.0)  # every template checks a joint
    templates = AngleTemplates([f"g{i % 4}" for i in range(count)], np.mod(refs, 360.0), errors)
    angles = rng.uniform(-720, 720, (4000, 4))
    angles[:1500] = np.round(refs[rng.integers(count, size=1500)] + rng.normal(0, 8, (1500, 4)))
    angles[:100] = np.mod(refs[rng.integers(count, size=100)], 360.0)  # exact: zero tolerances match
    angles[rng.random(angles.shape) < 0.05] = np.nan
    (names, scores), (ref_names, ref_scores) = _both(templates, angles)
    assert names.tolist() == ref_names.tolist()
    np.testing.assert_array_equal(scores, ref_scores)
    assert (names != NOTHING).sum() > 100


@needs_jit
def test_equal_templates_tie_to_the_first_in_both_forms() -> None:
    angles = np.array([[90.0, 90.0, 0.0, 0.0]] * 2)
    errors = np.array([[20.0, 20.0, 360.0, 360.0]] * 2)
    templates = AngleTemplates(["first", "second"], angles, errors)
    (names, _), (ref_names, _) = _both(templates, np.array([[95.0, 85.0, 1.0, 2.0]]))
    assert names.tolist() == ref_names.tolist() == ["first"]


def test_one_frame_takes_the_scalar_path_with_the_numpy_answers() -> None:
    templates = load_gestures("marshalling")
    rows = np.array(
        [[90.0, 90.0, 90.0, 90.0], [175.0, 182.0, 5.0, np.nan], [np.nan] * 4, [-270.0, 450.0, 0, 0]]
    )
    reference = templates._reference_decision(rows)
    for row, name, score in zip(rows, *reference, strict=True):
        for frame in (row, row[None], row.tolist()):  # (4,), (1, 4), a list
            names, scores = templates.decision(frame)  # type: ignore[arg-type]
            assert names.tolist() == [name] and scores.tolist() == [score]
        assert templates.decision_of_row(row.tolist()) == (name, score)
    assert reference[0].tolist()[2] == NOTHING


def test_a_row_short_of_the_batch_size_never_compiles(monkeypatch: pytest.MonkeyPatch) -> None:
    templates = load_gestures("marshalling")

    def refuse(*args: object) -> None:
        raise AssertionError("the kernel ran for a live-sized call")

    monkeypatch.setattr(_TEMPLATE_RULE, "_dispatcher", refuse)
    names, _ = templates.decision(np.zeros((jit.BATCH_ROWS - 1, 4)))
    assert len(names) == jit.BATCH_ROWS - 1


@needs_jit
@pytest.mark.realdata
def test_the_compiled_rule_agrees_with_numpy_on_every_real_body25_row(
    shared_data: Path, seed_file: Path
) -> None:
    from wigwag.features.arm_angles import ARM_JOINT_NAMES, arm_angles_from_joints
    from wigwag.skeletons import joints
    from wigwag.sources.datasets import read_body_pose_csv

    path = shared_data / "body_poses" / "body25_poses" / "BodyPose_Dataset.csv"
    if not path.exists():
        pytest.skip(f"real data not found at {path}")
    data = read_body_pose_csv(path)
    angles = arm_angles_from_joints(joints(data.layout, data.points, ARM_JOINT_NAMES))
    for templates in (load_gestures("marshalling"), AngleTemplates.load(seed_file)):
        (names, scores), (ref_names, ref_scores) = _both(templates, angles)
        assert names.tolist() == ref_names.tolist()
        np.testing.assert_array_equal(scores, ref_scores)
