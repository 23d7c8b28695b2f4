"""Live spotting of fingertip-path gestures on a hand that moves between them (issue 11).

A real Kazuhito hand pose (Pointer) whose index fingertip follows real held-out
point-history gestures, with real non-gesture fingertip motion between them: SFINGE3D
recordings held apart from the spotter's training (19-24), the frames no ground-truth
gesture covers, projected onto the image and scaled as in training.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from tests.logcheck import assert_commands_follow_events, read_log
from tests.recognizers.test_dynamic_hands import FPS, SIZE, _moves, _replay, write_hand_on_path
from wigwag.cli.run import run
from wigwag.cli.train import train
from wigwag.control.teleop import TeleopController, TeleopProfile
from wigwag.estimators import create_estimator
from wigwag.filter import FilterConfig, StabilityFilter
from wigwag.learn.datasets import LandmarkDataset, read_takahashi_csv
from wigwag.learn.sequences import SequenceDataset, read_point_history_csv, read_sfinge3d_recordings
from wigwag.learn.spotting.frames import held_apart_recordings
from wigwag.learn.spotting.paths import non_gesture_motion
from wigwag.learn.training import TrainResult, split_labels
from wigwag.pipeline import Pipeline, RunOutputs
from wigwag.recognizers.dynamic_hands import DynamicHandRecognizer
from wigwag.recognizers.spotting.frames import FrameSpotter
from wigwag.robots import create_robot
from wigwag.sources.openpose import OpenPoseSource
from wigwag.stages import Actuation, Perception
from wigwag.tracking import OperatorTracker
from wigwag.types import Gesture

KAZUHITO = SHARED_DATA / "hand_landmarks" / "kazuhito"
SEQUENCES = SHARED_DATA / "sequences" / "sfinge3d" / "Sequences_dev"
ORDER = ("Clockwise", "Counter Clockwise", "Move", "Clockwise", "Counter Clockwise", "Move")
BETWEEN = 90  # at least this many frames of non-gesture motion around each gesture (3 s)
MARGIN = 8  # frames next to a gesture where a detection's bounds may spill over
#: Gestures the spotter may miss: on this recording it misses the second Move (its held-out
#: detection rate is 0.85); what must never happen is a detection in the motion between.
MISSES = 1
PROFILE = """\
description: the dynamic gestures turn and drive; the pose moves nothing.
deadman_timeout: 0.5
limits: {max_linear: 0.5, max_angular: 1.2, max_linear_accel: 0.8, max_angular_accel: 2.5}
mappings:
  Clockwise: {angular: -0.5}
  Counter Clockwise: {angular: 0.5}
  Move: {linear: 0.2}
"""


@dataclass(frozen=True)
class _Trained:
    static: Path
    spotter: Path
    profile: Path
    history: SequenceDataset
    history_test: np.ndarray
    poses: LandmarkDataset
    pose_row: int
    motion: list[np.ndarray]  # the held-apart recordings' non-gesture fingertip motion


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory, kazuhito_blocked: TrainResult) -> _Trained:
    """A static model of keypoint.csv's blocked train rows, and a path spotter trained by
    ``wigwag train point_history.csv --recordings Sequences_dev --still-label Stop``: the
    blocked split's train rows between the motion of recordings 1-18."""
    for path in (KAZUHITO / "point_history.csv", SEQUENCES / "sequencesGT.csv"):
        if not path.exists():
            pytest.skip(f"real data not found at {path}")
    folder = tmp_path_factory.mktemp("live_spotting")
    poses = read_takahashi_csv(KAZUHITO / "keypoint.csv")
    static_model = kazuhito_blocked  # train_model(poses, split="blocked"), trained once: tests/conftest.py
    static = static_model.model.save(folder / "static.npz")
    options = folder / "spotter.yaml"
    options.write_text("every: 4\n", encoding="utf-8")  # every 4th frame: half the fit time
    spotter = folder / "spotter.npz"
    code = train(KAZUHITO / "point_history.csv", out=spotter, recordings=SEQUENCES, still_label="Stop",
                 options=options, json_summary=True)  # fmt: skip
    assert code == 0
    meta = FrameSpotter.load(spotter).meta_["trained_on"]
    assert meta["test_recordings"] == [f"{n}.txt" for n in range(19, 25)]
    history = read_point_history_csv(KAZUHITO / "point_history.csv")
    _, test = split_labels(history.labels, "blocked")
    _, held_apart = held_apart_recordings(read_sfinge3d_recordings(SEQUENCES), "blocked")
    motion = non_gesture_motion(held_apart, scale=meta["leap_to_image_scale"])
    pose_row = int(next(i for i in static_model.test_rows if poses.labels[i] == "Pointer"))
    profile = folder / "turns.yaml"
    profile.write_text(PROFILE, encoding="utf-8")
    return _Trained(static, spotter, profile, history, test, poses, pose_row, motion)


@dataclass(frozen=True)
class _Recording:
    frames: Path
    tips: np.ndarray
    truth: list[tuple[str, int, int]]
    between: list[tuple[int, int]]  # (first, last) frame of each non-gesture stretch


def _gesture_rows(trained: _Trained, order: Sequence[str]) -> list[int]:
    """Held-out moving rows for ``order``, spread over each class's held-out rows."""
    rows = trained.history.sequences()
    chosen = []
    for k, name in enumerate(order):
        held_out = [i for i in trained.history_test if trained.history.labels[i] == name]
        start = (order[:k].count(name) + 1) * len(held_out) // (order.count(name) + 1)
        chosen.append(int(next(i for i in held_out[start:] if _moves(rows[i]))))
    return chosen


def _motion_pieces(motion: Sequence[np.ndarray], count: int, frames: int) -> list[np.ndarray]:
    """``count`` pieces of at least ``frames`` frames: the held-apart stretches in order, one
    continuing another, so each piece is real motion from one or a few stretches."""
    pieces, queue = [], list(motion)
    for _ in range(count):
        parts = [queue.pop(0)]
        while sum(len(p) for p in parts) < frames:
            parts.append(parts[-1][-1] + queue.pop(0))
        pieces.append(np.concatenate(parts))
    return pieces


def _write(trained: _Trained, folder: Path, parts: Sequence[tuple[str | None, np.ndarray]]) -> _Recording:
    """An OpenPose JSON folder of the real Pointer pose whose index fingertip follows the
    parts one after the other (a gesture's name, or None for non-gesture motion)."""
    tips, truth, between, at = [np.zeros(2)], [], [], 0
    chunks = []
    for name, path in parts:
        chunk = tips[-1] + path - path[0]
        chunks.append(chunk)
        tips.append(chunk[-1])
        if name is None:
            between.append((at, at + len(chunk) - 1))
        else:
            truth.append((name, at, at + len(chunk) - 1))
        at += len(chunk)
    path = np.concatenate(chunks)
    # Centred in the image, fingertip above the hand: the motion must stay in view.
    path += np.array([0.5, 0.4]) - (path.max(axis=0) + path.min(axis=0)) / 2
    assert path.min() > 0.05 and path[:, 0].max() < 0.95 and path[:, 1].max() < 0.7, "motion leaves the image"
    write_hand_on_path(folder, trained.poses.points[trained.pose_row], path)
    return _Recording(folder, path, truth, between)


@pytest.fixture(scope="module")
def recording(trained: _Trained, tmp_path_factory: pytest.TempPathFactory) -> _Recording:
    """Held-out Clockwise, Counter Clockwise and Move rows (twice), each between at least
    3 s of the held-apart recordings' non-gesture motion."""
    rows = trained.history.sequences()
    pieces = _motion_pieces(trained.motion, len(ORDER) + 1, BETWEEN)
    parts: list[tuple[str | None, np.ndarray]] = [(None, pieces[0])]
    for row, piece in zip(_gesture_rows(trained, ORDER), pieces[1:], strict=True):
        parts += [(str(trained.history.labels[row]), rows[row]), (None, piece)]
    return _write(trained, tmp_path_factory.mktemp("recording") / "frames", parts)


def _recognizer(trained: _Trained) -> DynamicHandRecognizer:
    return DynamicHandRecognizer.from_specs(
        trained.static, trained.spotter, static_labels=("Stop",), describe=False
    )


def _onsets(answers: Sequence[Sequence[Gesture]]) -> list[tuple[int, Gesture]]:
    """(frame, gesture) where each dynamic answer starts."""
    dynamic = [(i, g) for i, frame in enumerate(answers) for g in frame if g.payload.get("dynamic")]
    return [(i, g) for k, (i, g) in enumerate(dynamic) if k == 0 or dynamic[k - 1][0] != i - 1]


def _matched(recording: _Recording, found: Sequence[Gesture]) -> list[tuple[str, int, int]]:
    """The true gesture each detection is, in order (by name and overlapping frames); a
    detection that is no true gesture ends the list."""
    matched, truth = [], list(recording.truth)
    for gesture in found:
        while truth and truth[0][2] + MARGIN < gesture.payload["start"]:
            truth.pop(0)  # missed
        if not truth or truth[0][0] != gesture.name or gesture.payload["end"] < truth[0][1] - MARGIN:
            break
        matched.append(truth.pop(0))
    return matched


def _in_order(names: Sequence[str]) -> bool:
    """Whether ``names`` are ORDER with at most MISSES left out."""
    it = iter(ORDER)
    return all(name in it for name in names) and len(names) >= len(ORDER) - MISSES


def _away_from_gestures(recording: _Recording) -> list[range]:
    """The frames of each non-gesture stretch more than MARGIN frames from a gesture."""
    return [range(first + MARGIN, last - MARGIN + 1) for first, last in recording.between]


@pytest.mark.realdata
def test_each_gesture_is_reported_once_in_order_and_nothing_fires_in_the_motion_between(
    trained: _Trained, recording: _Recording
) -> None:
    recognizer = _recognizer(trained)
    answers, seconds = _replay(recognizer, recording.frames)
    onsets = _onsets(answers)
    spotter = FrameSpotter.load(trained.spotter)
    # Online (train writes confirm): reported once the run is long enough, its end that frame.
    latency = spotter.confirm_latency if spotter.confirm else spotter.latency
    print(
        {
            "detections": [(g.name, g.payload["start"], g.payload["end"], i) for i, g in onsets],
            "truth": recording.truth,
            "between_frames": sum(last - first + 1 for first, last in recording.between),
            "nothing_frames_between": sum(
                1 for r in _away_from_gestures(recording) for i in r if answers[i][0].name == "nothing"
            ),
            "median_us_per_frame": round(1e6 * float(np.median(seconds)), 1),
            "frames": len(answers),
        }
    )
    matched = _matched(recording, [g for _, g in onsets])
    assert len(matched) >= len(ORDER) - MISSES and len(matched) == len(onsets)
    for (reported, gesture), (_, first, last) in zip(onsets, matched, strict=True):
        assert first - MARGIN <= gesture.payload["start"] <= last
        assert last - MARGIN <= gesture.payload["end"] <= last + MARGIN
        # Reported the spotter's latency after the performance's (online: the report's) last
        # frame, held 0.6 s.
        assert reported == gesture.payload["end"] + latency
        held = [i for i, frame in enumerate(answers) if frame and frame[0].payload is gesture.payload]
        assert len(held) == round(0.6 * FPS)
    for stretch in _away_from_gestures(recording):
        for _, gesture in onsets:
            assert gesture.payload["end"] < stretch.start or gesture.payload["start"] > stretch.stop - 1


@pytest.mark.realdata
def test_through_the_pipeline_only_the_gestures_move_the_robot(
    trained: _Trained, recording: _Recording, tmp_path: Path
) -> None:
    log = tmp_path / "run.jsonl"
    profile = TeleopProfile.load(trained.profile)
    perception = Perception(
        estimator=create_estimator("passthrough"),
        tracker=OperatorTracker(),
        recognizer=_recognizer(trained),
        stability=StabilityFilter(FilterConfig()),
    )
    summary = Pipeline(
        OpenPoseSource(recording.frames, fps=FPS, image_size=SIZE),
        perception,
        Actuation(controller=TeleopController(profile), robot=create_robot("log")),
        RunOutputs(log_path=log),
    ).run()
    assert _in_order([name for _, name in summary.events if name != "Pointer"])
    lines = read_log(log)
    assert_commands_follow_events(lines, profile)  # every motion follows a gesture's event
    # And each gesture's event comes after the gesture, not during the motion before it.
    onsets = [line for line in lines if line["event"] and line["event"]["since"] == line["t"]]
    events = [(line["t"], line["event"]["name"]) for line in onsets if line["event"]["name"] != "Pointer"]
    assert _in_order([name for _, name in events])
    # Each one after a true gesture of its name, within the spotter's latency and the hold
    # (the filter needs a few frames of the held answer).
    latest = MARGIN + FrameSpotter.load(trained.spotter).latency + round(0.6 * FPS)
    for t, name in events:
        assert any(name == n and last < t * FPS < last + latest for n, _, last in recording.truth), t
    moving = [line["t"] for line in lines if any(c["type"] == "velocity" for c in line["commands"])]
    assert moving, "the gestures drive the robot"
    for t in moving:
        assert any(0 <= t - since <= 0.6 + profile.deadman_timeout + 1e-9 for since, _ in events), t


@pytest.mark.realdata
def test_only_non_gesture_motion_fires_nothing(trained: _Trained, tmp_path: Path) -> None:
    """Every non-gesture frame of the held-apart recordings, one stretch after another."""
    (motion,) = _motion_pieces(trained.motion, 1, sum(len(m) for m in trained.motion))
    assert len(motion) >= 20 * FPS
    stretch = _write(trained, tmp_path / "frames", [(None, motion)])
    answers, _ = _replay(_recognizer(trained), stretch.frames)
    assert _onsets(answers) == []
    assert {g.name for frame in answers for g in frame} <= {"Pointer", "nothing"}


@pytest.mark.realdata
def test_wigwag_run_with_the_path_spotter_gives_the_gestures_in_order(
    trained: _Trained, recording: _Recording, tmp_path: Path
) -> None:
    log = tmp_path / "run.jsonl"
    # The profile only turns: it has no stop gesture.
    code = run(source=str(recording.frames), hands=str(trained.static), dynamic=str(trained.spotter),
               still_label="Stop", teleop=str(trained.profile), fps=FPS, image_size="640x480",
               log=log, robot="log", stop_gesture=False)  # fmt: skip
    assert code == 0
    onsets = [line["event"]["name"] for line in read_log(log)
              if line.get("event") and line["event"]["since"] == line["t"]]  # fmt: skip
    assert _in_order([n for n in onsets if n != "Pointer"])
