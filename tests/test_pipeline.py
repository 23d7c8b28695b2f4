"""The whole pipeline: synthetic operator, OpenPose JSON of real poses, real video, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from tests.logcheck import assert_commands_follow_events, read_log
from wigwag.app import build_pipeline, load_teleop
from wigwag.cli.run import demo, run
from wigwag.robots import LogRobot, SimRobot
from wigwag.sources import open_source
from wigwag.sources.datasets import read_body_pose_csv
from wigwag.sources.synthetic import ABSENT, ScriptStep, SyntheticOperator
from wigwag.types import Frame, Stop, Velocity


@pytest.mark.slow
def test_demo_recognises_the_scripted_signals_and_drives_the_simulator(tmp_path: Path) -> None:
    assert demo(out=tmp_path, robot="sim") == 0
    for name in ("demo.mp4", "events.png", "trajectory.png", "commands.jsonl", "summary.json"):
        assert (tmp_path / name).stat().st_size > 1000, name
    summary = json.loads((tmp_path / "summary.json").read_text())
    names = [e["name"] for e in summary["events"]]
    assert {"forward", "left", "right", "stop", "slow_down"} <= set(names)
    assert summary["commands"]["velocity"] > 100
    assert summary["distance_m"] > 1.0
    lines = read_log(tmp_path / "commands.jsonl")
    assert_commands_follow_events(lines, load_teleop(None, gestures="marshalling"))
    video = cv2.VideoCapture(str(tmp_path / "demo.mp4"))
    assert int(video.get(cv2.CAP_PROP_FRAME_COUNT)) == summary["frames"]


@pytest.mark.slow
def test_per_frame_recognition_matches_the_synthetic_script() -> None:
    operator = SyntheticOperator()
    pipeline = build_pipeline(SyntheticOperator(), gestures="marshalling", robot="log")
    hits = total = 0
    for frame in operator:
        truth = operator.truth(frame.t)
        skeletons = pipeline.perception.estimator.estimate(frame)
        person = pipeline.perception.tracker.update(skeletons, frame.t)
        if truth in (None, ABSENT, "rest") or person is None:
            continue
        total += 1
        hits += pipeline.perception.recognizer.recognize(skeletons, person, frame.t)[0].name == truth
    assert total > 250
    assert hits / total >= 0.85


def test_an_operator_who_walks_off_gets_the_robot_stopped_at_once() -> None:
    script = (ScriptStep("forward", 2.0), ScriptStep(ABSENT, 1.0))
    robot = LogRobot()
    build_pipeline(SyntheticOperator(script, dropout=0.0), gestures="marshalling", robot=robot).run()
    kinds = [(round(t, 2), type(c).__name__) for t, c in robot.commands]
    first_absent = 0.6 + 2.0  # a 0.6 s transition, then the 2 s hold; the figure vanishes at once
    stops = [t for t, kind in kinds if kind == "Stop"]
    assert any(kind == "Velocity" for _, kind in kinds)
    assert stops[0] == pytest.approx(first_absent, abs=0.1)
    assert all(kind != "Velocity" for t, kind in kinds if t >= first_absent)


class _FailingSource(SyntheticOperator):
    def read(self) -> Frame | None:
        frame = super().read()
        if frame is not None and frame.t > 3.0:
            raise RuntimeError("camera unplugged")
        return frame


def test_the_robot_is_left_stopped_when_the_run_dies() -> None:
    robot = SimRobot()
    pipeline = build_pipeline(
        _FailingSource((ScriptStep("forward", 5.0),)), gestures="marshalling", robot=robot
    )
    with pytest.raises(RuntimeError, match="unplugged"):
        pipeline.run()
    assert robot.state.linear == 0.0 and robot.state.angular == 0.0


def _openpose_folder(tmp_path: Path, frames: list[np.ndarray], size: tuple[int, int] = (1280, 720)) -> Path:
    """OpenPose --write_json files from BODY_25 points (y down, isotropic units)."""
    folder = tmp_path / "openpose"
    folder.mkdir()
    for i, points in enumerate(frames):
        pixels = points * 250.0 + (size[0] / 2, size[1] / 2)
        flat: list[float] = []
        for x, y in pixels:
            flat += [0.0, 0.0, 0.0] if np.isnan(x) or np.isnan(y) else [float(x), float(y), 0.8]
        person = {"person_id": [-1], "pose_keypoints_2d": flat, "face_keypoints_2d": []}
        (folder / f"video_{i:012d}_keypoints.json").write_text(
            json.dumps({"version": 1.3, "people": [person]})
        )
    return folder


@pytest.mark.realdata
def test_openpose_json_of_real_poses_drives_the_robot_as_its_events_say(tmp_path: Path) -> None:
    path = SHARED_DATA / "body_poses" / "body25_poses" / "BodyPose_Dataset.csv"
    if not path.exists():
        pytest.skip(f"real data not found at {path}")
    data = read_body_pose_csv(path)
    # A performance made of real recorded poses: rest, forward, left, rest (30 frames each).
    script = ["Stand", "Traffic_AllStop", "Traffic_BackFrontStop", "Stand"]
    frames = [p for label in script for p in data.points[data.labels == label][100:130]]
    folder = _openpose_folder(tmp_path, frames)
    log = tmp_path / "run.jsonl"
    assert run(source=str(folder), gestures="marshalling", robot="sim", log=log, fps=10.0) == 0
    lines = read_log(log)
    assert len(lines) == len(frames) + 1
    assert_commands_follow_events(lines, load_teleop(None, gestures="marshalling"))
    onsets = [
        line["event"]["name"] for line in lines[:-1] if line["event"] and line["event"]["since"] == line["t"]
    ]
    assert onsets == ["forward", "left"]


@pytest.mark.realdata
def test_wigwag_run_on_a_real_video_logs_commands_that_follow_its_events(tmp_path: Path) -> None:
    video = SHARED_DATA / "media" / "videos" / "thumbs_up.mp4"
    if not video.exists():
        pytest.skip(f"real video not found at {video}")
    log, saved = tmp_path / "run.jsonl", tmp_path / "run.mp4"
    assert run(source=str(video), gestures="marshalling", robot="sim", log=log, save=saved) == 0
    lines = read_log(log)
    assert len(lines) == 195 + 1
    assert sum(line["operator"] for line in lines[:-1]) > 150  # MediaPipe finds the person
    assert_commands_follow_events(lines, load_teleop(None, gestures="marshalling"))
    assert int(cv2.VideoCapture(str(saved)).get(cv2.CAP_PROP_FRAME_COUNT)) == 195


@pytest.mark.realdata
def test_a_street_where_nobody_signals_produces_no_motion_command(tmp_path: Path) -> None:
    video = SHARED_DATA / "media" / "videos" / "street_multi_person.avi"
    if not video.exists():
        pytest.skip(f"real video not found at {video}")
    for gestures in ("marshalling", "cycling", "custom"):
        robot = LogRobot()
        with open_source(str(video)) as frames:
            summary = build_pipeline(frames, gestures=gestures, robot=robot).run()
        assert summary.frames == 205
        assert summary.operator_frames > 150
        assert not any(isinstance(c, Velocity) for _, c in robot.commands), gestures
        assert isinstance(robot.commands[-1][1], Stop)


def test_a_corrupt_video_is_a_clear_error_and_exit_code_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "broken.mp4"
    bad.write_bytes(b"\x00\x01not a video" * 100)
    assert run(source=str(bad)) == 2
    assert "broken.mp4" in capsys.readouterr().err


def test_nan_keypoints_never_produce_a_command(tmp_path: Path) -> None:
    frames = [np.full((25, 2), np.nan) for _ in range(20)]
    robot = LogRobot()
    with open_source(str(_openpose_folder(tmp_path, frames)), image_size=(1280, 720)) as source:
        build_pipeline(source, gestures="marshalling", robot=robot).run()
    assert [type(c) for _, c in robot.commands] == [Stop]  # only the exit's zero command
