"""Arm templates learnt from labelled body poses: wigwag train on poses writes seed 000 YAML."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from wigwag.app import load_gestures
from wigwag.cli.configs import check
from wigwag.cli.evaluate import eval_
from wigwag.cli.record import record
from wigwag.cli.train import train
from wigwag.errors import ConfigError, SourceError
from wigwag.features.arm_angles import ARM_JOINT_NAMES, arm_angles_from_joints, arm_joints_for_angles
from wigwag.learn.splits import blocked_split
from wigwag.learn.templates import (
    IGNORED_ERROR,
    TemplateOptions,
    circular_deviation,
    circular_mean,
    gesture_set_yaml,
    learn_templates,
    to_recognizer,
    train_templates,
)
from wigwag.skeletons import BODY25, joints
from wigwag.sources.datasets import append_body_pose_rows, read_body_pose_csv, read_body_poses
from wigwag.types import NOTHING

BODY_POSES = SHARED_DATA / "body_poses" / "body25_poses" / "BodyPose_Dataset.csv"
VIDEOS = SHARED_DATA / "media" / "videos"

# Seed 000 convention, person facing the camera: arms out, forearms up ("forward").
FORWARD = (90.0, 0.0, 90.0, 180.0)
ARMS_DOWN = (180.0, 90.0, 0.0, 90.0)


def _around(centre: tuple[float, ...], n: int, spread: float, rng: np.random.Generator) -> np.ndarray:
    return np.mod(np.asarray(centre) + rng.normal(0.0, spread, (n, len(centre))), 360.0)


def _body(angles: np.ndarray) -> np.ndarray:
    """BODY_25 poses (N, 25, 2) whose four arm angles are ``angles`` (the other joints NaN)."""
    poses = np.full((len(angles), len(BODY25), 2), np.nan)
    rows = [BODY25.index(name) for name in ARM_JOINT_NAMES]
    for i, row in enumerate(angles):
        poses[i, rows] = arm_joints_for_angles(row) * 100.0
    return poses


def test_circular_mean_and_deviation_wrap_around_zero() -> None:
    assert circular_mean(np.array([350.0, 10.0])) == pytest.approx(0.0, abs=1e-9) or circular_mean(
        np.array([350.0, 10.0])
    ) == pytest.approx(360.0)
    assert circular_mean(np.array([[170.0, 80.0], [190.0, 100.0]])) == pytest.approx([180.0, 90.0])
    assert circular_deviation(np.array([355.0, 5.0, 180.0]), np.array(0.0)) == pytest.approx(
        [5.0, 5.0, 180.0]
    )


def test_a_tight_class_gets_its_centre_and_a_tolerance_from_its_spread() -> None:
    rng = np.random.default_rng(0)
    angles = _around(FORWARD, 400, 4.0, rng)
    (template,) = learn_templates(angles, ["forward"] * 400)
    deviation = circular_deviation(template.angles, np.array(FORWARD))
    assert (deviation < 1.5).all()
    # 99% of a normal's absolute deviations lie within 2.58 sigma; plus the 10 degree margin.
    assert template.errors == pytest.approx(2.58 * 4.0 + 10.0, abs=2.5)
    assert template.modes == 1 and template.quantile == 0.99


def test_a_joint_that_varies_freely_is_ignored() -> None:
    rng = np.random.default_rng(1)
    angles = _around(FORWARD, 300, 4.0, rng)
    angles[:, 1] = rng.uniform(0.0, 360.0, 300)  # the right forearm does anything
    (template,) = learn_templates(angles, ["left_arm_signal"] * 300)
    assert template.errors[1] == IGNORED_ERROR
    assert (template.errors[[0, 2, 3]] < 40).all()
    names = to_recognizer([template]).predict(np.array([[90.0, 123.0, 90.0, 180.0]])).tolist()
    assert names == ["left_arm_signal"]


def test_two_ways_of_showing_a_gesture_become_two_templates_of_one_name() -> None:
    rng = np.random.default_rng(2)
    front = _around((20.0, 75.0, 100.0, 80.0), 200, 4.0, rng)
    raised = _around((20.0, 350.0, 100.0, 80.0), 120, 4.0, rng)
    templates = learn_templates(np.vstack([front, raised]), ["back_stop"] * 320)
    assert [t.name for t in templates] == ["back_stop", "back_stop"]
    assert [t.rows for t in templates] == [200, 120]  # the larger mode first
    assert circular_deviation(templates[1].angles[1], np.array(350.0)) < 2.0
    # One template for both would need a tolerance of about 45 on the right elbow.
    assert all(t.errors[1] < 30 for t in templates)


def test_none_rows_narrow_a_template_that_accepts_them() -> None:
    rng = np.random.default_rng(3)
    gesture = _around(FORWARD, 400, 8.0, rng)
    # People doing something else whose right shoulder sits at the gesture's fringe.
    other = _around((90.0 + 26.0, 0.0, 90.0, 180.0), 300, 1.0, rng)
    loose = learn_templates(np.vstack([gesture, other]), ["forward"] * 400 + ["stand"] * 300, none_labels=[])
    assert len({t.name for t in loose}) == 2  # without a none class, both are gestures
    (narrow,) = learn_templates(
        np.vstack([gesture, other]), ["forward"] * 400 + ["stand"] * 300, none_labels=["stand"]
    )
    assert narrow.quantile < 0.99
    assert narrow.none_accepted <= TemplateOptions().none_accept
    assert "narrowed" in narrow.notes[0]


def test_a_gesture_whose_every_joint_varies_is_refused() -> None:
    rng = np.random.default_rng(4)
    with pytest.raises(ConfigError, match="every joint varies"):
        learn_templates(rng.uniform(0.0, 360.0, (200, 4)), ["flail"] * 200)
    with pytest.raises(ConfigError, match="no row with all four"):
        learn_templates(np.full((5, 4), np.nan), ["gone"] * 5)
    with pytest.raises(ConfigError, match="min_quantile"):
        TemplateOptions(quantile=0.5, min_quantile=0.6).validate()


def test_the_yaml_loads_as_a_gesture_set_that_classifies_like_the_learnt_one(tmp_path: Path) -> None:
    rng = np.random.default_rng(5)
    angles = np.vstack([_around(FORWARD, 200, 5.0, rng), _around(ARMS_DOWN, 200, 5.0, rng)])
    templates = learn_templates(angles, ["forward"] * 200 + ["stop"] * 200)  # both in the default profile
    path = tmp_path / "mine.yaml"
    path.write_text(gesture_set_yaml(templates, description='arms "learnt"', header=["made by a test"]))
    loaded = load_gestures(path)
    probe = np.vstack([_around(FORWARD, 50, 10.0, rng), rng.uniform(0, 360, (50, 4))])
    assert loaded.predict(probe).tolist() == to_recognizer(templates).predict(probe).tolist()
    assert path.read_text().startswith("# made by a test\n")
    assert check([path]) == 0


def test_class_patterns_choose_gestures_and_none_and_catch_mistakes() -> None:
    rng = np.random.default_rng(6)
    angles = np.vstack([_around(FORWARD, 100, 5.0, rng), _around(ARMS_DOWN, 100, 5.0, rng)])
    labels = np.array(["Traffic_Go"] * 100 + ["Stand"] * 100, dtype=object)
    train_rows, test_rows = blocked_split(labels)
    result = train_templates(angles, labels, train_rows, test_rows, gestures=["Traffic_*"])
    assert result.gestures == ["Traffic_Go"] and result.none_classes == ["Stand"]
    assert result.per_class["Stand"]["answers"] == {NOTHING: 25}
    assert result.gesture_accuracy == 1.0 and result.none_accuracy == 1.0
    with pytest.raises(ConfigError, match="names no class"):
        train_templates(angles, labels, train_rows, test_rows, none=["Sitting"])
    with pytest.raises(ConfigError, match="both gesture and none"):
        train_templates(angles, labels, train_rows, test_rows, gestures=["*"], none=["Stand"])


def test_body_pose_rows_written_by_wigwag_read_back_with_their_angles(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    angles = _around(FORWARD, 20, 10.0, rng)
    path = tmp_path / "poses.csv"
    assert append_body_pose_rows(path, "forward", _body(angles)) == 20
    append_body_pose_rows(path, "rest", _body(_around(ARMS_DOWN, 5, 10.0, rng)))
    data = read_body_pose_csv(path)
    assert data.labels.tolist() == ["forward"] * 20 + ["rest"] * 5
    back = arm_angles_from_joints(joints(data.layout, data.points, ARM_JOINT_NAMES))[:20]
    assert circular_deviation(back, angles).max() < 1e-6
    other = tmp_path / "hands.csv"
    other.write_text("0,1,2\n")
    with pytest.raises(SourceError, match="not a pose-kit body CSV"):
        append_body_pose_rows(other, "x", _body(angles))
    with pytest.raises(SourceError, match="without commas"):
        append_body_pose_rows(path, "a,b", _body(angles))


def _openpose_folder(root: Path, classes: dict[str, np.ndarray]) -> Path:
    for name, angles in classes.items():
        folder = root / name
        folder.mkdir(parents=True)
        for i, pose in enumerate(_body(angles)):
            flat = np.column_stack([np.nan_to_num(pose + 500.0), np.isfinite(pose[:, 0]).astype(float)])
            bystander = np.zeros((len(BODY25), 3))
            bystander[1] = (40.0, 40.0, 0.9)  # someone far off: one keypoint seen
            people = [
                {"pose_keypoints_2d": bystander.ravel().tolist()},
                {"pose_keypoints_2d": flat.ravel().tolist()},
            ]
            (folder / f"{i:04d}_keypoints.json").write_text(json.dumps({"people": people}))
    return root


def test_train_on_body_poses_writes_a_gesture_set_from_csv_or_openpose_folders(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rng = np.random.default_rng(8)
    forward, rest = _around(FORWARD, 80, 5.0, rng), _around(ARMS_DOWN, 80, 5.0, rng)
    csv_path = tmp_path / "poses.csv"
    append_body_pose_rows(csv_path, "forward", _body(forward))
    append_body_pose_rows(csv_path, "rest", _body(rest))
    folder = _openpose_folder(tmp_path / "openpose", {"forward": forward, "rest": rest})
    assert read_body_poses(folder).points.shape == (160, len(BODY25), 2)
    for data, out in ((csv_path, tmp_path / "from_csv.yaml"), (folder, tmp_path / "from_json.yaml")):
        assert train(data, out=out, none="rest", json_summary=True) == 0
        summary = json.loads(capsys.readouterr().out)
        assert summary["gesture_accuracy"] == 1.0 and summary["none_accuracy"] == 1.0
        gestures = load_gestures(out)
        assert gestures.classes_ == ["forward"]
        assert gestures.predict(np.array([FORWARD, ARMS_DOWN])).tolist() == ["forward", NOTHING]
    assert (tmp_path / "from_csv.yaml").read_text() == (tmp_path / "from_json.yaml").read_text().replace(
        "openpose", "poses.csv"
    )

    def error() -> str:
        return " ".join(capsys.readouterr().err.split())  # the console wraps long lines

    assert train(csv_path, out=tmp_path / "model.txt") == 2
    assert "(--out set.yaml) or an arm classifier (--out model.npz), not model.txt" in error()
    assert train(tmp_path / "from_csv.yaml", out=tmp_path / "x.npz", gestures="forward") == 2
    assert "not a body-pose file" in error()
    assert train(csv_path, out=tmp_path / "y.yaml", gestures="Traffic_*") == 2
    assert "names no class" in error()
    assert not (tmp_path / "y.yaml").exists()


@pytest.mark.realdata
def test_templates_learnt_from_bodypose_name_held_out_signals_and_ignore_other_poses(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    if not BODY_POSES.exists():
        pytest.skip(f"real data not found at {BODY_POSES}")
    out = tmp_path / "traffic.yaml"
    assert train(BODY_POSES, out=out, gestures="Traffic_*", json_summary=True) == 0
    summary = json.loads(capsys.readouterr().out)
    # Blocked split, each class's last quarter: measured 0.941 and 0.972.
    assert summary["gesture_accuracy"] >= 0.90
    assert summary["none_accuracy"] >= 0.95
    assert len(summary["gestures"]) == 6 and len(summary["none_classes"]) == 14
    # No traffic signal is mapped to stop in the default profile: run would refuse the set.
    assert summary["run_needs"] and check([out]) == 1
    assert "no gesture of the recognizer stops the robot" in " ".join(capsys.readouterr().err.split())
    assert eval_(BODY_POSES, model=out, json_output=True) == 0  # the same test rows, scored by eval
    scores = json.loads(capsys.readouterr().out)
    assert scores["false_accept_rate"] == pytest.approx(1 - summary["none_accuracy"], abs=0.01)


@pytest.mark.realdata
def test_record_arm_appends_real_body_poses_that_train_reads(tmp_path: Path) -> None:
    video = VIDEOS / "street_multi_person.avi"
    if not video.exists():
        pytest.skip(f"real data not found at {video}")
    out = tmp_path / "mine.csv"
    assert record(label="walking", source=str(video), out=out, kind="arm", max_samples=4, every=10) == 0
    data = read_body_pose_csv(out)
    assert data.labels.tolist() == ["walking"] * 4
    angles = arm_angles_from_joints(joints(data.layout, data.points, ARM_JOINT_NAMES))
    assert np.isfinite(angles).any(axis=1).all()
    assert record(label="walking", source=str(video), out=out, kind="arm", mirrored=True) == 2
    assert read_body_pose_csv(out).labels.tolist() == ["walking"] * 4


@pytest.mark.realdata
def test_check_of_a_learnt_set_reports_the_refusal_run_makes_and_train_says_what_it_needs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Issue 23: record --kind arm, train --none standing, check said ✓ and run refused."""
    if not BODY_POSES.exists():
        pytest.skip(f"real data not found at {BODY_POSES}")
    from typer.testing import CliRunner

    from wigwag.cli import app

    # What record --kind arm appends: real people's BODY_25 poses under the user's labels.
    poses = read_body_pose_csv(BODY_POSES)
    recorded = tmp_path / "mine.csv"
    for label, shown in (("arms_up", "Traffic_AllStop"), ("standing", "Stand")):
        append_body_pose_rows(recorded, label, poses.points[poses.labels == shown][:150] * 100.0)
    my_set = tmp_path / "my_set.yaml"

    assert train(recorded, out=my_set, none="standing") == 0
    said = " ".join(capsys.readouterr().out.split())
    assert f"to run it, wigwag run --gestures {my_set} still needs:" in said
    assert "a teleop mapping for arms_up: the teleop profile default maps it to nothing" in said
    assert "a gesture mapped to stop (run refuses it as it is: no gesture of the recognizer stops" in said

    assert check([my_set]) == 1
    checked = " ".join(capsys.readouterr().err.split())
    frames = tmp_path / "frames"
    frames.mkdir()
    person = poses.points[poses.labels == "Stand"][0] * np.array([100.0, 100.0]) + 400.0
    frame = {"people": [{"pose_keypoints_2d": [v for x, y in np.nan_to_num(person) for v in (x, y, 0.9)]}]}
    (frames / "000000000000_keypoints.json").write_text(json.dumps(frame))
    ran = CliRunner().invoke(app, ["run", "--gestures", str(my_set), "--source", str(frames)])
    assert ran.exit_code == 2, ran.output
    refusal = " ".join(ran.stderr.split()).removeprefix("error: ")
    assert refusal.startswith("no gesture of the recognizer stops the robot")
    # check says what run says, naming the file and the command.
    assert f"✗ {my_set}: wigwag run --gestures {my_set} would refuse it: {refusal}" in checked

    # Given a profile that maps its gesture to stop, as a pipeline spec, it checks and runs.
    profile = tmp_path / "mine_teleop.yaml"
    profile.write_text("mappings:\n  arms_up: stop\n", encoding="utf-8")
    spec = tmp_path / "mine.json"
    fields = {"source": {"source": str(frames)}, "recognizer": {"gestures": str(my_set)}}
    spec.write_text(json.dumps({**fields, "controller": {"teleop": str(profile)}}), encoding="utf-8")
    assert check([spec]) == 0
    ran = CliRunner().invoke(app, ["run", "--config", str(spec)])
    assert ran.exit_code == 0, ran.output
