"""The trained arm-pose classifier: train on body poses → .npz → run --gestures model.npz."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from wigwag.app import arm_recognizer, build_pipeline
from wigwag.checks import gesture_vocabulary
from wigwag.cli.configs import check
from wigwag.cli.evaluate import eval_
from wigwag.cli.train import train
from wigwag.errors import ConfigError
from wigwag.features.arm_angles import ARM_JOINT_NAMES, arm_feature_vector, arm_joints_for_angles
from wigwag.learn.arms import train_arm_classifier
from wigwag.learn.splits import blocked_split
from wigwag.recognizers.arm_classifier import ArmPoseClassifier, is_arm_model
from wigwag.recognizers.arm_pose import ArmPoseRecognizer
from wigwag.recognizers.static_hand import StaticHandClassifier
from wigwag.robots import LogRobot
from wigwag.skeletons import BODY25, joints
from wigwag.sources import open_source
from wigwag.sources.datasets import append_body_pose_rows, read_body_pose_csv
from wigwag.sources.synthetic import ScriptStep, SyntheticOperator
from wigwag.types import NOTHING, Skeleton, Stop, Velocity

BODY_POSES = SHARED_DATA / "body_poses" / "body25_poses" / "BodyPose_Dataset.csv"
STREET = SHARED_DATA / "media" / "videos" / "street_multi_person.avi"

FORWARD = (90.0, 0.0, 90.0, 180.0)  # upper arms out, forearms up
ARMS_DOWN = (180.0, 90.0, 0.0, 90.0)
ARMS_UP = (0.0, 90.0, 180.0, 90.0)  # a pose neither class has


def _arms(centre: tuple[float, ...], n: int, rng: np.random.Generator, spread: float = 5.0) -> np.ndarray:
    """Arm joints (n, 7, 2) around four angles, with people of different sizes."""
    angles = np.asarray(centre) + rng.normal(0.0, spread, (n, 4))
    return np.stack([arm_joints_for_angles(a) * rng.uniform(50.0, 200.0) for a in angles])


def _fitted(rng: np.random.Generator) -> ArmPoseClassifier:
    points = np.concatenate([_arms(FORWARD, 150, rng), _arms(ARMS_DOWN, 150, rng)])
    model = ArmPoseClassifier(novelty=0.9)
    model.fit(points, ["forward"] * 150 + ["none"] * 150)
    return model


def test_arm_features_are_scale_free_and_nan_where_a_joint_is_missing() -> None:
    joints7 = arm_joints_for_angles(np.array(FORWARD))
    small, large = (
        arm_feature_vector(joints7, ["angles", "arm_shape"]),
        arm_feature_vector(joints7 * 7.0 + 3.0, ["angles", "arm_shape"]),
    )
    assert small.shape == (8 + 12,) and np.allclose(small, large)
    missing = joints7.copy()
    missing[ARM_JOINT_NAMES.index("left_wrist")] = np.nan
    assert np.isnan(arm_feature_vector(missing, ["angles"])).any()
    with pytest.raises(KeyError, match="unknown arm feature sets"):
        arm_feature_vector(joints7, ["shape"])


def test_the_classifier_names_its_gesture_and_says_nothing_for_rest_and_unseen_poses(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    model = _fitted(rng)
    probe = np.concatenate([_arms(FORWARD, 20, rng), _arms(ARMS_DOWN, 20, rng), _arms(ARMS_UP, 20, rng)])
    said = model.predict(probe)
    assert (said[:20] == "forward").mean() >= 0.95
    assert (said[20:] == NOTHING).all()  # rest is the none class; arms up is far from forward
    path = model.save(tmp_path / "arms.npz")
    assert is_arm_model(path)
    loaded = ArmPoseClassifier.load(path)
    assert (loaded.predict(probe) == said).all()
    with pytest.raises(ConfigError, match="not a wigwag static hand model"):
        StaticHandClassifier.load(path)  # a hand model it is not, and the error says what it is


def test_the_arm_stage_takes_a_model_and_a_skeleton_with_missing_arms_gives_nothing(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    path = _fitted(rng).save(tmp_path / "arms.npz")
    stage = arm_recognizer(path)
    assert isinstance(stage, ArmPoseRecognizer) and stage.classes_ == ["forward"]
    assert gesture_vocabulary(str(path)) == ["forward"]
    points = np.full((len(BODY25), 3), np.nan)
    rows = [BODY25.index(name) for name in ARM_JOINT_NAMES]
    points[rows, :2] = arm_joints_for_angles(np.array(FORWARD)) * 0.1 + 0.5
    operator = Skeleton(layout=BODY25, points=points, scores=np.ones(len(BODY25)))
    (gesture,) = stage.recognize([operator], operator, 0.0)
    assert gesture.name == "forward" and gesture.score > 0.5
    points[BODY25.index("right_wrist")] = np.nan
    blind = Skeleton(layout=BODY25, points=points, scores=np.ones(len(BODY25)))
    assert stage.recognize([blind], blind, 0.0)[0].name == NOTHING
    hand_model = tmp_path / "hand.npz"
    StaticHandClassifier(n_models=1, max_iter=20).fit(
        rng.normal(size=(40, 21, 2)), ["a"] * 20 + ["b"] * 20
    ).save(hand_model)
    with pytest.raises(ConfigError, match="not an arm pose model"):
        arm_recognizer(hand_model)


def test_train_writes_an_arm_model_that_run_drives_the_robot_with(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rng = np.random.default_rng(2)
    poses = tmp_path / "poses.csv"
    for label, centre in (("forward", FORWARD), ("rest", ARMS_DOWN)):
        arms = _arms(centre, 120, rng)
        body = np.full((len(arms), len(BODY25), 2), np.nan)
        body[:, [BODY25.index(n) for n in ARM_JOINT_NAMES]] = arms
        append_body_pose_rows(poses, label, body)
    model = tmp_path / "arms.npz"
    assert train(poses, out=model, none="rest", json_summary=True) == 0
    summary = json.loads(capsys.readouterr().out)
    # The novelty check turns away the 5-10% of a class's own rows farthest from the rest.
    assert summary["gesture_accuracy"] >= 0.85 and summary["none_accuracy"] == 1.0
    assert eval_(poses, model=model, json_output=True) == 0
    scores = json.loads(capsys.readouterr().out)
    assert scores["false_accept_rate"] == 0.0 and scores["per_class"]["forward"]["recall"] >= 0.85
    (tmp_path / "junk.npz").write_bytes(b"not a model")
    assert check([model, tmp_path / "junk.npz"]) == 1
    said = " ".join(capsys.readouterr().err.split())
    # A model of one gesture has no stop gesture: check says run would refuse it, as run does.
    assert "arms.npz would refuse it: no gesture of the recognizer stops the robot" in said
    assert "junk.npz" in said
    # A smoke test through the whole pipeline: a stick figure showing the pose.
    script = [ScriptStep("rest", 1.0), ScriptStep("forward", 2.0), ScriptStep("rest", 1.0)]
    robot = LogRobot()
    # A model of one gesture has no stop gesture: it runs only when told to go without one.
    with pytest.raises(ConfigError, match="--no-stop-gesture"):
        build_pipeline(SyntheticOperator(script), gestures=model, robot=robot)
    build_pipeline(SyntheticOperator(script), gestures=model, robot=robot, stop_gesture=False).run()
    assert any(isinstance(c, Velocity) and c.linear > 0 for _, c in robot.commands)
    assert isinstance(robot.commands[-1][1], Stop)


@pytest.fixture(scope="module")
def bodypose() -> tuple[np.ndarray, np.ndarray]:
    if not BODY_POSES.exists():
        pytest.skip(f"real data not found at {BODY_POSES}")
    data = read_body_pose_csv(BODY_POSES)
    return joints(data.layout, data.points, ARM_JOINT_NAMES), data.labels


@pytest.mark.realdata
def test_on_bodypose_held_out_signals_are_named_and_other_poses_say_nothing(
    bodypose: tuple[np.ndarray, np.ndarray],
) -> None:
    points, labels = bodypose
    train_rows, test_rows = blocked_split(labels)
    result = train_arm_classifier(points, labels, train_rows, test_rows, gestures=["Traffic_*"], novelty=0.9)
    # In distribution (each class's last quarter of one file): measured 0.944 and 0.995.
    assert result.gesture_accuracy is not None and result.gesture_accuracy >= 0.92
    assert result.none_accuracy is not None and result.none_accuracy >= 0.98


@pytest.mark.realdata
def test_poses_of_classes_never_trained_on_say_nothing(bodypose: tuple[np.ndarray, np.ndarray]) -> None:
    """Unseen: only Stand and Seated are taught as none; the 12 other non-signal classes
    (yoga, push-ups, a salute, one arm raised) are left out of training entirely."""
    points, labels = bodypose
    taught = np.array([label.startswith("Traffic_") or label in ("Stand", "Seated") for label in labels])
    train_rows, _ = blocked_split(labels)
    rows = train_rows[taught[train_rows]]
    result = train_arm_classifier(
        points,
        labels,
        rows,
        np.zeros(0, dtype=int),
        gestures=["Traffic_*"],
        none=["Stand", "Seated"],
        novelty=0.9,
    )
    assert result.model is not None
    unseen = ~taught
    accepted = result.model.predict(points[unseen]) != NOTHING
    # Measured 0.010 (Stand_RightArmRaised 0.129, every other class 0.000); 0.706 without
    # the novelty check.
    assert accepted.mean() <= 0.05


@pytest.mark.realdata
def test_a_street_where_nobody_signals_gets_no_signal_from_a_bodypose_model(
    tmp_path: Path, bodypose: tuple[np.ndarray, np.ndarray]
) -> None:
    if not STREET.exists():
        pytest.skip(f"real video not found at {STREET}")
    points, labels = bodypose
    every = np.arange(len(labels))
    result = train_arm_classifier(
        points, labels, every, np.zeros(0, dtype=int), gestures=["Traffic_*"], novelty=0.9
    )
    assert result.model is not None
    model = result.model.save(tmp_path / "traffic.npz")
    # A profile that drives on every signal: any signal in the street would move the robot.
    profile = tmp_path / "drive.yaml"
    names = "\n".join(f"  {name}: {{linear: 0.2}}" for name in result.gestures)
    profile.write_text(f"deadman_timeout: 0.5\nmappings:\n{names}\n")
    robot = LogRobot()
    with open_source(str(STREET)) as frames:
        # The profile has no stop either, so the run is told to go without one.
        summary = build_pipeline(
            frames, gestures=model, teleop=profile, robot=robot, stop_gesture=False
        ).run()
    assert summary.operator_frames > 150
    assert not any(isinstance(c, Velocity) for _, c in robot.commands)
    assert isinstance(robot.commands[-1][1], Stop)
