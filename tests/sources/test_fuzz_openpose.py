"""Damaged OpenPose frames: every frame is read (unusable parts skipped, bad numbers made
missing joints) or refused with an error naming the file; a pipeline over them never dies
of anything else, and never moves the robot on NaN input.

The frame is a real OpenPose keypoints file when ``../shared/data`` is there (a BODY_25
"all stop" pose and an open hand from pose-classification-kit's recordings, written as
``--write_json`` writes them), else the synthetic operator's "forward" pose and a made-up
open hand. Both are gestures that make a command, so a run that makes none because the
input is broken shows it.
"""

from __future__ import annotations

import json
import logging
import random
import re
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from tests.fuzzing import FUZZ_CASES, Case, check_case, fuzz_special_files, yaml_mutations
from tests.recognizers.test_static_hand import _hands
from wigwag.app import build_pipeline
from wigwag.errors import SourceError
from wigwag.learn.datasets import read_pose_kit_hand_csv
from wigwag.robots import LogRobot
from wigwag.skeletons import BODY25, MP_HAND21, convert
from wigwag.sources.datasets import read_body_pose_csv
from wigwag.sources.openpose import MAX_FRAME_BYTES, MAX_PIXELS, MAX_WARNINGS, OpenPoseSource, read_frame_file
from wigwag.sources.synthetic import ScriptStep, SyntheticOperator
from wigwag.types import Command, Velocity

SIZE = (1280, 720)
FPS = 15.0
FRAMES = 12  # a held pose: enough for the filter to accept it and teleop to move


def _real_pose_and_hand() -> tuple[np.ndarray, np.ndarray] | None:
    body = SHARED_DATA / "body_poses" / "body25_poses" / "BodyPose_Dataset.csv"
    hands = SHARED_DATA / "hand_landmarks" / "openpose_hand27" / "HandPose_Dataset.csv"
    if not (body.exists() and hands.exists()):
        return None
    poses = read_body_pose_csv(body)
    pose = poses.points[poses.labels == "Traffic_AllStop"][100] * 250.0 + (SIZE[0] / 2, SIZE[1] / 2)
    data = read_pose_kit_hand_csv(hands)
    hand = data.points[(data.labels == "Stop") & (data.handedness == "right")][0]
    return pose, hand * 150.0 + (900.0, 300.0)


def _synthetic_pose_and_hand() -> tuple[np.ndarray, np.ndarray]:
    operator = SyntheticOperator((ScriptStep("forward", 2.0),), width=SIZE[0], height=SIZE[1], dropout=0.0)
    last = list(operator)[-1]
    pose = convert((last.skeletons or ())[0], BODY25).points[:, :2] * SIZE
    points, labels = _hands(40, np.random.default_rng(0))
    return pose, points[labels == "open"][0] * 150.0 + (900.0, 300.0)


def _flat(points: np.ndarray) -> list[float]:
    """x, y, confidence per keypoint as OpenPose writes them: 0, 0, 0 for an undetected one."""
    out: list[float] = []
    for x, y in points:
        out += (
            [0.0, 0.0, 0.0] if np.isnan(x) or np.isnan(y) else [round(float(x), 3), round(float(y), 3), 0.8]
        )
    return out


@pytest.fixture(scope="module")
def frame() -> dict[str, Any]:
    """One OpenPose frame: a person signalling with the arms and holding up an open hand."""
    pose, hand = _real_pose_and_hand() or _synthetic_pose_and_hand()
    person = {
        "person_id": [-1],
        "pose_keypoints_2d": _flat(pose),
        "face_keypoints_2d": [],
        "hand_left_keypoints_2d": [],
        "hand_right_keypoints_2d": _flat(hand),
        "pose_keypoints_3d": [],
        "face_keypoints_3d": [],
        "hand_left_keypoints_3d": [],
        "hand_right_keypoints_3d": [],
    }
    return {"version": 1.3, "people": [person]}


def _encode(frame: dict[str, Any]) -> bytes:
    # NaN and Infinity as Python's json writes them; "1e999" (inf to a parser) raw.
    return json.dumps(frame).replace('"__1e999__"', "1e999").encode()


def _folder(tmp_path: Path, *frames: bytes) -> Path:
    folder = tmp_path / "json"
    folder.mkdir(parents=True, exist_ok=True)
    for i, data in enumerate(frames):
        (folder / f"clip_{i:012d}_keypoints.json").write_bytes(data)
    return folder


def _commands(folder: Path, **options: Any) -> list[Command]:
    robot = LogRobot()
    with OpenPoseSource(folder, fps=FPS) as source:
        build_pipeline(source, robot=robot, **options).run()
    return [command for _, command in robot.commands]


def _moves(commands: list[Command]) -> bool:
    return any(isinstance(c, Velocity) and (c.linear or c.angular) for c in commands)


# -- structural damage: the JSON rebuilt with one thing changed ----------------------------

_NUMBERS: tuple[Any, ...] = (float("nan"), float("inf"), float("-inf"), "__1e999__", 10**400, -1e308, 1e9)
_NOT_NUMBERS: tuple[Any, ...] = ("x", None, True, [1, 2], {}, "")
_LISTS: tuple[Any, ...] = (
    "abc",
    5,
    {},
    [[1.0, 2.0, 0.9]] * 21,
    [1.0] * 62,
    [1.0] * 64,
    [1.0] * 76,
    [1.0] * 2,
    None,
    [],
)
_PEOPLE: tuple[Any, ...] = (5, "x", [], None, True, [{"pose_keypoints_2d": []}])
_KEYS = ("pose_keypoints_2d", "hand_right_keypoints_2d", "hand_left_keypoints_2d")


def openpose_mutations(frame: dict[str, Any], *, seed: int, count: int = FUZZ_CASES) -> Iterator[Case]:
    """``count`` copies of a valid frame, each with one structural change."""
    rng = random.Random(seed)
    for index in range(count):
        data = json.loads(json.dumps(frame))
        person = data["people"][0]
        key = rng.choice(_KEYS[:2])
        what = rng.randrange(8)
        if what <= 1:  # one value of a keypoint list
            values = person[key]
            at = rng.randrange(len(values))
            values[at] = rng.choice(_NUMBERS if what == 0 else _NOT_NUMBERS)
            name = f"{key}[{at}] → {values[at]!r}"
        elif what == 2:  # every coordinate of one list or of all, confidences kept
            value = rng.choice(_NUMBERS[:4])
            keys = rng.choice([[key], list(_KEYS[:2])])
            for k in keys:
                person[k] = _coordinates(person[k], value)
            name = f"every coordinate of {' and '.join(keys)} → {value!r}"
        elif what == 3:
            person[key] = rng.choice(_LISTS)
            name = f"{key} → {str(person[key])[:30]}"
        elif what == 4:
            data["people"].insert(rng.randrange(2), rng.choice(_PEOPLE))
            name = f"a person {str(data['people'])[:40]} added"
        elif what == 5:
            dropped = rng.choice([*_KEYS, "people", "version"])
            (data if dropped in ("people", "version") else person).pop(dropped, None)
            name = f"{dropped} dropped"
        elif what == 6:
            data["people"] = rng.choice(({}, None, "x", 5, [[]]))
            name = f"people → {data['people']!r}"
        else:
            data = rng.choice(([data], 42, "x", None, []))
            name = f"the whole frame → {str(data)[:30]}"
        yield Case(f"#{index}: {name}", _encode(data))


# -- the fuzz tests ----------------------------------------------------------------------


def _read_all(folder: Path) -> None:
    """Every frame through the source (the size guessed from the first): missing joints are
    NaN with score 0, never infinite; every other point is a finite, plausible position."""
    with OpenPoseSource(folder, fps=FPS) as source:
        frames = list(source)
        size = source.image_size
    assert size is None or (min(size) > 0 and max(size) <= MAX_PIXELS), size
    for f in frames:
        for skeleton in f.skeletons or ():
            missing = ~np.isfinite(skeleton.points[:, :2]).all(axis=1)
            assert np.isnan(skeleton.points[missing]).all() and (skeleton.scores[missing] == 0).all()
            assert np.isfinite(skeleton.scores).all()
            assert (np.abs(skeleton.points[~missing, :2]) <= MAX_PIXELS).all()


def _cases(kind: str, frame: dict[str, Any]) -> Iterator[Case]:
    if kind == "bytes":
        return yaml_mutations(json.dumps(frame, indent=1).encode(), seed=7, json=True)
    return openpose_mutations(frame, seed=7)


@pytest.mark.realdata
@pytest.mark.parametrize("kind", ["bytes", "structure"])
def test_damaged_frames_are_read_with_bad_parts_missing_or_refused_naming_the_file(
    kind: str, frame: dict[str, Any], tmp_path: Path
) -> None:
    good = _encode(frame)
    outcomes: Counter[str] = Counter()
    for case in _cases(kind, frame):
        # The damaged frame first: the image size is guessed from it.
        folder = _folder(tmp_path, case.data, good, good)
        first = folder / "clip_000000000000_keypoints.json"
        outcomes[check_case(lambda folder=folder: _read_all(folder), path=first, case=case)] += 1
    assert sum(outcomes.values()) == FUZZ_CASES, outcomes
    # Both outcomes occur, so the damage reaches the reader (a few cases may all be refused).
    assert FUZZ_CASES < 100 or (outcomes["accepted"] and outcomes["refused"]), outcomes


def _detected(data: bytes, path: Path) -> bool:
    """Whether a frame file holds any keypoint a recognizer could use."""
    path.write_bytes(data)
    try:
        found = read_frame_file(path)
    except SourceError:
        return False
    return any((p[:, 2] > 0).any() for p in [*found.poses, *(hand for _, hand in found.hands)])


@pytest.mark.realdata
@pytest.mark.parametrize("kind", ["bytes", "structure"])
def test_a_pipeline_over_damaged_frames_ends_cleanly_and_never_moves_on_missing_input(
    kind: str, frame: dict[str, Any], tmp_path: Path
) -> None:
    assert _moves(_commands(_folder(tmp_path / "good", *[_encode(frame)] * FRAMES), gestures="marshalling"))
    outcomes: Counter[str] = Counter()
    probe = tmp_path / "probe_keypoints.json"
    for case in _cases(kind, frame):
        folder = _folder(tmp_path, *[case.data] * FRAMES)  # the damage held for the whole run
        usable = _detected(case.data, probe)

        def run(folder: Path = folder, usable: bool = usable) -> None:
            for options in ({"gestures": "marshalling"}, {"hands": "seed002"}):
                moved = _moves(_commands(folder, **options))
                assert usable or not moved, f"{options}: a motion command from frames with no usable keypoint"

        outcomes[check_case(run, path=folder / "clip_000000000000_keypoints.json", case=case)] += 1
    assert sum(outcomes.values()) == FUZZ_CASES, outcomes
    # Both outcomes occur, so the damage reaches the reader (a few cases may all be refused).
    assert FUZZ_CASES < 100 or (outcomes["accepted"] and outcomes["refused"]), outcomes


# -- one sentence per defect the fuzzing found --------------------------------------------


def _with(frame: dict[str, Any], key: str, value: Any, person: int = 0) -> bytes:
    data = json.loads(json.dumps(frame))
    data["people"][person][key] = value
    return _encode(data)


def _coordinates(values: list[float], value: Any) -> list[Any]:
    """Every x and y replaced by ``value``, confidences kept: "detected" at NaN."""
    return [value if i % 3 < 2 else c for i, c in enumerate(values)]


@pytest.mark.realdata
@pytest.mark.parametrize("value", [float("nan"), float("inf"), float("-inf"), "__1e999__", 10**400])
def test_non_finite_coordinates_in_the_first_frame_become_missing_joints(
    value: Any, frame: dict[str, Any], tmp_path: Path
) -> None:
    pose = frame["people"][0]["pose_keypoints_2d"]
    damaged = _with(frame, "pose_keypoints_2d", [value, *pose[1:]])
    with OpenPoseSource(_folder(tmp_path, damaged, _encode(frame)), fps=FPS) as source:
        assert source.image_size == SIZE  # guessed from the other joints
        first = (source.read().skeletons or ())[0]
    assert first.layout is BODY25
    assert np.isnan(first.points[0]).all() and first.scores[0] == 0.0
    assert np.isfinite(first.points[1, :2]).all()


@pytest.mark.realdata
def test_a_people_entry_that_is_not_an_object_is_skipped_with_a_warning_naming_the_file(
    frame: dict[str, Any], tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    data = json.loads(json.dumps(frame))
    data["people"] = [5, *data["people"], "someone"]
    with (
        caplog.at_level(logging.WARNING),
        OpenPoseSource(_folder(tmp_path, _encode(data)), fps=FPS) as source,
    ):
        layouts = [s.layout for s in source.read().skeletons or ()]
    assert layouts == [BODY25, MP_HAND21]
    assert re.search(r"clip_000000000000_keypoints\.json: person 0 is a JSON int", caplog.text)
    assert "person 2 is a JSON str" in caplog.text


@pytest.mark.realdata
@pytest.mark.parametrize(
    ("value", "why"),
    [
        ("abc", "is a JSON str"),
        ([[1.0, 2.0, 0.9]] * 21, "holds something other than numbers"),
        ([1.0] * 60, "has 60 values; expected 63"),
        ([1.0] * 62, "not a whole number"),
        ({"x": 1}, "is a JSON dict"),
        ([True] * 63, "holds something other than numbers"),
    ],
)
def test_hand_keypoints_of_the_wrong_type_or_length_are_skipped_with_a_warning(
    value: Any, why: str, frame: dict[str, Any], tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    damaged = _with(frame, "hand_right_keypoints_2d", value)
    with caplog.at_level(logging.WARNING), OpenPoseSource(_folder(tmp_path, damaged), fps=FPS) as source:
        layouts = [s.layout for s in source.read().skeletons or ()]
    assert layouts == [BODY25]  # the pose of the same person is kept
    assert "clip_000000000000_keypoints.json: person 0: hand_right_keypoints_2d" in caplog.text
    assert why in caplog.text


@pytest.mark.parametrize(
    "data",
    [
        b"[" * 100_000 + b"]" * 100_000,
        b'{"version": 1.3, "people": [',
        b'{"people": "\xff\xfe"}',
        b"[1, 2]",
        b"{}",
    ],
    ids=["deep nesting", "truncated", "not UTF-8", "a list", "no people"],
)
def test_a_frame_file_that_is_not_openpose_json_is_a_source_error_naming_it(
    data: bytes, tmp_path: Path
) -> None:
    with pytest.raises(SourceError, match=r"clip_000000000000_keypoints\.json"):
        OpenPoseSource(_folder(tmp_path, data), fps=FPS)


def test_a_fifo_a_device_or_an_oversized_frame_file_is_refused_unread(tmp_path: Path) -> None:
    # A 112 MB frame took over 20 s to read, and a 3.8 GB one ran out of memory.
    folder = tmp_path / "json"
    folder.mkdir()
    outcomes = fuzz_special_files(
        lambda path: list(OpenPoseSource(path.parent, fps=FPS)),
        folder=folder,
        name="clip_000000000000_keypoints.json",
        limit=MAX_FRAME_BYTES,
    )
    assert outcomes["refused"] == 3


@pytest.mark.realdata
def test_confident_keypoints_at_nan_never_move_the_robot(frame: dict[str, Any], tmp_path: Path) -> None:
    assert _moves(_commands(_folder(tmp_path / "good", *[_encode(frame)] * FRAMES), gestures="marshalling"))
    for value in (float("nan"), float("inf"), "__1e999__"):
        person = frame["people"][0]
        nan_pose = _with(frame, "pose_keypoints_2d", _coordinates(person["pose_keypoints_2d"], value))
        folder = _folder(tmp_path / str(value), *[nan_pose] * FRAMES)
        assert not _moves(_commands(folder, gestures="marshalling")), value


@pytest.mark.realdata
def test_a_hand_at_nan_is_no_hand_gesture(frame: dict[str, Any], tmp_path: Path) -> None:
    person = frame["people"][0]
    good = _folder(tmp_path / "good", *[_encode(frame)] * FRAMES)
    damaged = _with(
        frame, "hand_right_keypoints_2d", _coordinates(person["hand_right_keypoints_2d"], float("nan"))
    )
    folder = _folder(tmp_path / "nan", *[damaged] * FRAMES)
    for path, hands in ((good, 1), (folder, 0)):
        with OpenPoseSource(path, fps=FPS) as source:
            frames = list(source)
        assert sum(s.layout is MP_HAND21 for f in frames for s in f.skeletons or ()) == hands * FRAMES
    assert not _moves(_commands(folder, hands="seed002"))


@pytest.mark.realdata
def test_a_folder_of_damaged_frames_warns_a_bounded_number_of_times(
    frame: dict[str, Any], tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    damaged = _with(frame, "hand_right_keypoints_2d", "abc")
    with (
        caplog.at_level(logging.WARNING),
        OpenPoseSource(_folder(tmp_path, *[damaged] * 40), fps=FPS) as source,
    ):
        assert len(list(source)) == 40
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == MAX_WARNINGS + 2  # the first ten, a note that more go to DEBUG, a count
    assert "40 unusable keypoint lists were skipped" in warnings[-1].getMessage()
