"""A pairs file (``--two-hands``): per-hand and two-hand gestures over a trained model's
classes, the load refusals, ``--dynamic`` looking for two hands, and the street video."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tests.logcheck import read_log
from tests.test_two_hands import PHOTO, VIDEOS, _needs, _openpose_hands, hand
from wigwag.app import recognizer_stage, recognizer_vocabulary, runnable_stages
from wigwag.cli import app
from wigwag.config import resolve_config
from wigwag.control.teleop import Motion, TeleopProfile
from wigwag.errors import ConfigError
from wigwag.recognizers.hands import HandGestureRecognizer
from wigwag.skeletons import MP_HAND21
from wigwag.spec import PipelineSpec
from wigwag.tracking import OperatorTracker
from wigwag.types import NOTHING

#: canned's classes before pairs files existed (its none label answers nothing).
CANNED_CLASSES = [
    "closed_fist", "i_love_you", "open_palm", "pointing_up", "three", "thumb_up", "thumb_down", "victory",
]  # fmt: skip
NEW_ANSWERS = ["left:victory", "right:victory", "both_thumbs_up"]

PAIRS = """description: made up for a test
hands:
  - shape: closed_fist
    hand: left
    gesture: brake
two_hands:
  reach: 12
  gestures:
    - gesture: thumbs_wide
      left: thumb_up
      right: thumb_up
      apart: {min: 4}
"""


def _pairs(tmp_path: Path, text: str = PAIRS) -> Path:
    path = tmp_path / "pairs.yaml"
    path.write_text(text)
    return path


def canned(pairs: str | Path | None = "canned", max_hands: int = 2) -> HandGestureRecognizer:
    return HandGestureRecognizer.from_spec("canned", describe=False, max_hands=max_hands, pairs=pairs)


# --- defaults and the shipped file --------------------------------------------------------


def test_without_a_pairs_file_canneds_answers_and_classes_are_todays() -> None:
    for max_hands in (1, 2):
        recognizer = canned(None, max_hands)
        assert recognizer.classes_ == CANNED_CLASSES
        fist = hand("00000", "left", at=(0.6, 0.5))
        thumbs = [hand("10000", "right", at=(0.3, 0.5)), hand("10000", "left", at=(0.6, 0.5))]
        operator = OperatorTracker().update(thumbs[:1], 0.0)
        assert [g.name for g in recognizer.recognize([fist], None, 0.0)] == ["closed_fist"]
        assert [g.name for g in recognizer.recognize(thumbs, operator, 0.0)] == ["thumb_up", "thumb_up"]
    assert recognizer_vocabulary(PipelineSpec.of(hands="canned", max_hands=2)) == CANNED_CLASSES


def test_the_shipped_pairs_add_their_answers_and_the_canned_profile_maps_them() -> None:
    assert canned().classes_ == CANNED_CLASSES + NEW_ANSWERS
    spec = PipelineSpec.of(hands="canned", two_hands="canned", max_hands=2)
    assert recognizer_vocabulary(spec) == CANNED_CLASSES + NEW_ANSWERS
    profile = TeleopProfile.load(resolve_config("teleop", "canned"))
    assert {name: profile.mappings[name] for name in NEW_ANSWERS} == {
        "left:victory": Motion(angular=0.5),
        "right:victory": Motion(angular=-0.5),
        "both_thumbs_up": Motion(linear=0.4),
    }


def test_a_victory_sign_names_its_hand_and_two_thumbs_make_the_pair_of_the_operator_only() -> None:
    recognizer = canned()
    right = hand("10000", "right", at=(0.3, 0.5))
    left = hand("10000", "left", at=(0.6, 0.5))
    operator = OperatorTracker().update([right], 0.0)
    (pair,) = recognizer.recognize([left, right], operator, 0.0)
    assert (pair.name, pair.recognizer) == ("both_thumbs_up", "two_hands")
    assert pair.payload["left"] == pair.payload["right"] == "thumb_up"
    assert pair.payload["apart"] == pytest.approx(6.0, abs=0.1)
    signs = [hand("01100", "left", at=(0.6, 0.5)), hand("01100", "right", at=(0.3, 0.5))]
    assert [g.name for g in recognizer.recognize(signs, operator, 0.0)] == ["left:victory", "right:victory"]
    fists = [hand("00000", "left", at=(0.6, 0.5)), hand("00000", "right", at=(0.3, 0.5))]
    assert [g.name for g in recognizer.recognize(fists, operator, 0.0)] == ["closed_fist", "closed_fist"]
    # Without an operator there is no pair; a hand of the same side is never the other hand.
    assert [g.name for g in recognizer.recognize([left, right], None, 0.0)] == ["thumb_up", "thumb_up"]
    twin = hand("10000", "right", at=(0.6, 0.5))
    assert "both_thumbs_up" not in [g.name for g in recognizer.recognize([twin, right], operator, 0.0)]


def test_nan_landmarks_in_one_hand_give_nothing_for_it_and_no_pair() -> None:
    recognizer = canned()
    right = hand("10000", "right", at=(0.3, 0.5))
    broken = hand("10000", "left", at=(0.6, 0.5))
    broken.points[MP_HAND21.index("thumb_tip")] = np.nan
    operator = OperatorTracker().update([right], 0.0)
    assert [g.name for g in recognizer.recognize([broken, right], operator, 0.0)] == [NOTHING, "thumb_up"]


def test_a_users_file_renames_a_hand_and_bounds_the_pair_by_its_placement(tmp_path: Path) -> None:
    recognizer = canned(_pairs(tmp_path))
    assert recognizer.classes_ == [*CANNED_CLASSES, "left:brake", "thumbs_wide"]
    right = hand("10000", "right", at=(0.3, 0.5))
    operator = OperatorTracker().update([right], 0.0)
    near = hand("10000", "left", at=(0.45, 0.5))  # 3 hand sizes: under apart's min
    assert [g.name for g in recognizer.recognize([near, right], operator, 0.0)] == ["thumb_up", "thumb_up"]
    wide = hand("10000", "left", at=(0.6, 0.5))
    assert [g.name for g in recognizer.recognize([wide, right], operator, 0.0)] == ["thumbs_wide"]
    far = hand("10000", "left", at=(0.95, 0.5))  # 13 hand sizes: beyond this file's reach
    assert [g.name for g in recognizer.recognize([far, right], operator, 0.0)] == ["thumb_up"]
    fist = hand("00000", "left", at=(0.6, 0.5))
    assert [g.name for g in recognizer.recognize([fist, right], operator, 0.0)] == ["left:brake", "thumb_up"]


def test_an_open_palm_beside_a_surer_thumb_up_gets_the_frames_vote_and_stops() -> None:
    # With two hands answered in a frame, the filter votes for one: a stop must not lose
    # that vote to a surer answer of the other hand (tests/test_two_hands_clip.py on real pixels).
    from wigwag.app import filter_stage
    from wigwag.types import Gesture

    stability = filter_stage(PipelineSpec.of(hands="canned", two_hands="canned", max_hands=2))
    frame = [Gesture("thumb_up", 1.0, 0.0, "static_hand"), Gesture("open_palm", 0.9, 0.0, "static_hand")]
    events = [stability.update(frame, i / 25) for i in range(12)]
    assert {event.name for event in events if event} == {"open_palm"}


# --- what a load refuses ------------------------------------------------------------------


@pytest.mark.parametrize(
    ("change", "said"),
    [
        (
            ("shape: closed_fist", "shape: fist"),
            ":3: hands[0].shape: unknown shape 'fist'; known: closed_fist",
        ),
        (
            ("right: thumb_up", "right: thumbs_up"),
            ":11: two_hands.gestures[0].right: unknown shape 'thumbs_up'",
        ),
        (
            ("gesture: thumbs_wide", "gesture: victory"),
            ":9: two_hands.gestures[0].gesture: 'victory' is answered",
        ),
        (
            ("gesture: thumbs_wide", "gesture: left:brake"),
            ":9: two_hands.gestures[0].gesture: 'left:brake' is answered",
        ),
        (("hand: left", "hand: lefty"), ":4: hands[0].hand: unknown side 'lefty'"),
        (
            ("{min: 4}", "{min: 4, max: 2}"),
            ":12: two_hands.gestures[0].apart: min (4.0) must be less",
        ),
        (("left: thumb_up", "left: none"), ":10: two_hands.gestures[0].left: unknown shape 'none'"),
    ],
)
def test_a_bad_pairs_file_is_refused_at_its_line(tmp_path: Path, change: tuple[str, str], said: str) -> None:
    path = _pairs(tmp_path, PAIRS.replace(*change))
    with pytest.raises(ConfigError) as refused:
        canned(path)
    assert f"{path}{said}" in str(refused.value)


def test_a_pair_or_a_rename_that_would_hide_the_profiles_stop_is_refused_by_the_run(tmp_path: Path) -> None:
    # canned's profile maps open_palm to stop: a pair of open palms, or a left open palm
    # answering left:open_palm, would take that stop away.
    for change, said in [
        (
            ("left: thumb_up", "left: open_palm"),
            ":10: two_hands.gestures[0].left: a two-hand gesture cannot use",
        ),
        (("shape: closed_fist", "shape: open_palm"), ":3: hands[0].shape: 'open_palm' stops the robot"),
    ]:
        path = _pairs(tmp_path, PAIRS.replace(*change))
        canned(path)  # the recognizer alone cannot tell: the profile says what stops
        with pytest.raises(ConfigError, match=r"would hide the stop|does not: map it to stop") as refused:
            runnable_stages(PipelineSpec.of(hands="canned", two_hands=str(path), max_hands=2, robot="log"))
        assert f"{path}{said}" in str(refused.value)


def test_a_pairs_file_needs_two_hands_looked_for_and_a_hand_recognizer(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"look for two hands \(--max-hands 2\)"):
        recognizer_stage(PipelineSpec.of(hands="canned", two_hands="canned"))
    with pytest.raises(ConfigError, match="give hands too"):
        PipelineSpec.of(two_hands="canned")


def test_check_lists_the_unknown_shapes_with_file_and_line(tmp_path: Path) -> None:
    runner = CliRunner()
    assert runner.invoke(app, ["check", "hand_pairs/canned"]).exit_code == 0
    assert runner.invoke(app, ["check", str(_pairs(tmp_path)), "--hands", "canned"]).exit_code == 0
    path = _pairs(
        tmp_path, PAIRS.replace("shape: closed_fist", "shape: fist").replace("right: thumb_up", "right: up")
    )
    said = runner.invoke(app, ["check", str(path), "--hands", "canned"])
    text = "".join(said.stderr.split())
    assert said.exit_code == 1
    assert f"{path}:3:hands[0].shape:unknownshape'fist'" in text
    assert f"{path}:11:two_hands.gestures[0].right:unknownshape'up'" in text
    alone = runner.invoke(app, ["check", str(path)])
    assert alone.exit_code == 1 and "--hands" in alone.stderr


# --- wigwag run ---------------------------------------------------------------------------


def test_wigwag_run_with_canned_and_its_pairs_sends_the_pair_and_each_hands_turn(tmp_path: Path) -> None:
    from wigwag.cli.run import run

    script = (
        [{"right": "10000", "left": "10000"}] * 30
        + [{"left": "01100"}] * 30
        + [{"right": "01100"}] * 30
        + [{"right": "10000"}] * 30
    )
    folder = _openpose_hands(tmp_path / "hands", script)
    log = tmp_path / "run.jsonl"
    common = {"source": str(folder), "hands": "canned", "robot": "log", "image_size": "640x480", "fps": 25.0}
    assert run(**common, two_hands="canned", max_hands=2, log=log) == 0
    lines = read_log(log)[:-1]
    events = [line["event"]["name"] for line in lines if line["event"]]
    assert list(dict.fromkeys(events)) == [
        "both_thumbs_up",
        "left:victory",
        "right:victory",
        "thumb_up",
    ]
    shown = {(g["name"], g.get("hand")) for line in lines for g in line["gestures"]}
    sides = {"both_thumbs_up": "both", "left:victory": "left", "right:victory": "right", "thumb_up": "right"}
    assert shown == set(sides.items())
    velocities = [c for line in lines for c in line["commands"] if c["type"] == "velocity"]
    assert max(c["linear"] for c in velocities) == pytest.approx(0.4)
    assert max(c["angular"] for c in velocities) == pytest.approx(0.5)
    assert min(c["angular"] for c in velocities) == pytest.approx(-0.5)
    # Without the pairs file the same frames answer as before: thumb_up, and victory for either hand.
    assert run(**common, max_hands=2, log=tmp_path / "plain.jsonl") == 0
    plain = [line["event"]["name"] for line in read_log(tmp_path / "plain.jsonl")[:-1] if line["event"]]
    assert set(plain) == {"thumb_up", "victory"}


def test_dynamic_gestures_looking_for_two_hands_keep_the_static_sides_pairs() -> None:
    spec = PipelineSpec.of(hands="canned", two_hands="canned", dynamic="fingertip_paths", max_hands=2)
    recognizer = recognizer_stage(spec)
    assert recognizer_vocabulary(spec) == recognizer.classes_
    assert set(NEW_ANSWERS) <= set(recognizer.classes_)
    # The finger-code table's own per-hand entries are on there too, as without --dynamic.
    table = recognizer_stage(PipelineSpec.of(hands="finger_bits", dynamic="fingertip_paths", max_hands=2))
    assert {"left:fist", "both_thumbs_up"} <= set(table.classes_)
    one = recognizer_stage(PipelineSpec.of(hands="finger_bits", dynamic="fingertip_paths"))
    assert "left:fist" not in one.classes_
    right = hand("10000", "right", at=(0.3, 0.5))
    left = hand("10000", "left", at=(0.6, 0.5))
    operator = OperatorTracker().update([right], 0.0)
    answers = [recognizer.recognize([left, right], operator, i / 25) for i in range(10)]
    assert [[g.name for g in frame] for frame in answers] == [["both_thumbs_up"]] * 10


# --- real footage -------------------------------------------------------------------------


@pytest.mark.realdata
@pytest.mark.slow
def test_the_street_sends_no_motion_with_canned_and_its_pairs(tmp_path: Path) -> None:
    from wigwag.app import build_pipeline
    from wigwag.robots import LogRobot
    from wigwag.sources import open_source

    video = VIDEOS / "street_multi_person.avi"
    _needs(video)
    log = tmp_path / "street.jsonl"
    with open_source(str(video)) as frames:
        build_pipeline(
            frames, hands="canned", two_hands="canned", max_hands=2, robot=LogRobot(), log=log
        ).run()
    lines = read_log(log)
    assert len(lines) == 205 + 1
    assert not [c for line in lines for c in line["commands"] if c["type"] == "velocity"]
    assert not [g for line in lines for g in line["gestures"] if g["recognizer"] == "two_hands"]


# --- a user's model, nearest templates --------------------------------------------------


def test_a_users_template_model_gets_a_per_hand_answer_and_a_pair(tmp_path: Path) -> None:
    from wigwag.recognizers.hands import canonical_hand_points
    from wigwag.recognizers.static_hand import StaticHandClassifier

    rng = np.random.default_rng(0)
    shapes = {"fist": "00000", "peace": "01100", "stop": "11111", "none": "01001"}
    rows, labels = [], []
    for label, code in shapes.items():
        for side in ("left", "right"):
            for _ in range(20):
                made = hand(code, side, at=tuple(rng.uniform(0.3, 0.7, 2)), size=rng.uniform(0.04, 0.08))
                made.points[:, :2] += rng.normal(0.0, 0.001, (len(MP_HAND21), 2))
                rows.append(canonical_hand_points(made))
                labels.append(label)
    model = StaticHandClassifier(recognizer="knn").fit(np.stack(rows), labels)
    path = model.save(tmp_path / "mine.npz")
    pairs = _pairs(
        tmp_path,
        "hands:\n  - {shape: fist, hand: right, gesture: grab}\n"
        "two_hands:\n  gestures:\n    - {gesture: wider, left: peace, right: peace, apart: {min: 4}}\n",
    )
    recognizer = HandGestureRecognizer.from_spec(path, describe=False, max_hands=2, pairs=pairs)
    assert recognizer.classes_ == ["fist", "peace", "stop", "right:grab", "wider"]
    right = hand("01100", "right", at=(0.3, 0.5))
    operator = OperatorTracker().update([right], 0.0)
    wide = hand("01100", "left", at=(0.6, 0.5))
    assert [g.name for g in recognizer.recognize([wide, right], operator, 0.0)] == ["wider"]
    fists = [hand("00000", "left", at=(0.6, 0.5)), hand("00000", "right", at=(0.3, 0.5))]
    assert [g.name for g in recognizer.recognize(fists, operator, 0.0)] == ["fist", "right:grab"]
    said = CliRunner().invoke(app, ["check", str(pairs), "--hands", str(path)])
    assert said.exit_code == 0, said.output
    hiding = _pairs(tmp_path, "two_hands:\n  gestures:\n    - {gesture: halt, left: stop, right: stop}\n")
    with pytest.raises(
        ConfigError, match=r"pairs.yaml:3: two_hands.gestures\[0\].left: a two-hand gesture cannot use 'stop'"
    ):
        HandGestureRecognizer.from_spec(path, describe=False, max_hands=2, pairs=hiding)


def test_over_a_finger_code_table_the_files_pairs_come_first_and_the_tables_still_answer(
    tmp_path: Path,
) -> None:
    pairs = _pairs(
        tmp_path,
        "hands:\n  - {shape: peace, hand: right, gesture: two}\n"
        "two_hands:\n  gestures:\n    - {gesture: thumb_and_rock, left: ok_go, right: rock}\n",
    )
    table = HandGestureRecognizer.from_spec("finger_bits", describe=False, max_hands=2, pairs=pairs)
    assert {"left:fist", "both_thumbs_up", "wider", "right:two", "thumb_and_rock"} <= set(table.classes_)
    right = hand("10000", "right", at=(0.3, 0.5))
    operator = OperatorTracker().update([right], 0.0)
    both = [hand("10000", "left", at=(0.6, 0.5)), right]
    assert [g.name for g in table.recognize(both, operator, 0.0)] == ["both_thumbs_up"]  # the table's
    rock = hand("01001", "right", at=(0.3, 0.5))
    mixed = [hand("10000", "left", at=(0.6, 0.5)), rock]
    rock_operator = OperatorTracker().update([rock], 0.0)
    assert [g.name for g in table.recognize(mixed, rock_operator, 0.0)] == ["thumb_and_rock"]  # the file's
    peace = hand("01100", "right", at=(0.3, 0.5))
    assert [g.name for g in table.recognize([peace], None, 0.0)] == ["right:two"]


@pytest.mark.realdata
def test_the_shared_photos_with_two_hands_in_view_give_no_pair_with_canneds_pairs() -> None:
    import cv2

    from wigwag.estimators.mediapipe_solutions import MediaPipeHands
    from wigwag.recognizers.two_hands import operator_hands
    from wigwag.types import Frame

    folder = PHOTO.parent / "hagrid_photos"
    _needs(folder)
    recognizer = canned()
    photos = pairs_looked_at = 0
    estimator = MediaPipeHands(max_num_hands=2, static_image_mode=True)
    try:
        for path in sorted(folder.glob("*/*.jp*g")):
            image = cv2.imread(str(path))
            hands = estimator.estimate(Frame(t=0.0, index=photos, image=image))
            photos += 1
            operator = OperatorTracker().update(hands, 0.0)
            pairs_looked_at += operator_hands(hands, operator) is not None
            answers = recognizer.recognize(hands, operator, 0.0)
            assert not [g for g in answers if g.recognizer == "two_hands"], path.name
    finally:
        estimator.close()
    # HaGRID's call, four, none and rock photos (SOURCES.md); in 5 of them MediaPipe finds a
    # left and a right hand within reach, so the pair rule reads them, and finds no pair.
    assert (photos, pairs_looked_at) == (40, 5)


@pytest.mark.realdata
def test_one_real_persons_two_open_palms_are_the_operators_pair_and_each_stops() -> None:
    # MediaPipe Holistic's expected output on a real full-height photo of one man (its
    # testdata): both his hands, sides from the pose's wrists. The photo's size is not in the
    # file; the pair and the answers hold for a portrait, a landscape and a square frame.
    import dataclasses

    from wigwag.app import filter_stage
    from wigwag.recognizers.two_hands import operator_hands
    from wigwag.sources.mediapipe_text import read_landmarks_text

    path = (
        PHOTO.parent.parent
        / "hand_landmarks"
        / "mediapipe_expected"
        / "male_full_height_hands_result_cpu.pbtxt"
    )
    _needs(path)
    hands = [s for s in read_landmarks_text(path) if s.layout == MP_HAND21]
    assert [h.handedness for h in hands] == ["left", "right"]
    recognizer = canned()
    for size in ((1080, 1920), (1920, 1080), (1000, 1000)):
        sized = [dataclasses.replace(h, image_size=size) for h in hands]
        operator = OperatorTracker().update(sized, 0.0)
        pair = operator_hands(sized, operator)
        assert pair is not None  # the other hand is within reach: 5.2-5.5 hand sizes away
        answers = recognizer.recognize(sized, operator, 0.0)
        # No pair may use the stop shape, so each open palm keeps its own answer, and stops.
        assert [(g.name, g.payload["side"]) for g in answers] == [
            ("open_palm", "left"),
            ("open_palm", "right"),
        ]
    stability = filter_stage(PipelineSpec.of(hands="canned", two_hands="canned", max_hands=2))
    events = [stability.update(answers, i / 25) for i in range(5)]
    assert {e.name for e in events if e} == {"open_palm"} and events[-1] is not None


@pytest.mark.realdata
def test_mediapipes_real_victory_landmarks_answer_the_shipped_per_hand_turns() -> None:
    # MediaPipe's expected landmarks on its real victory photo (unseen by canned and by the
    # pairs file): the hand it labels "Right" is the person's left in a plain camera image,
    # so the shipped pairs answer left:victory, and the photo's mirror image right:victory.
    import dataclasses

    from wigwag.sources.mediapipe_text import read_landmarks_text

    path = PHOTO.parent.parent / "hand_landmarks" / "mediapipe_expected" / "victory_landmarks.pbtxt"
    _needs(path)
    (victory,) = read_landmarks_text(path)
    points = victory.points.copy()
    points[:, 0] = 1.0 - points[:, 0]
    mirror = dataclasses.replace(victory, points=points, handedness="right")
    profile = TeleopProfile.load(resolve_config("teleop", "canned"))
    recognizer = canned()
    turns = []
    for hand_seen in (victory, mirror):
        (answer,) = recognizer.recognize([hand_seen], OperatorTracker().update([hand_seen], 0.0), 0.0)
        turns.append((answer.name, profile.mappings[answer.name]))
    assert victory.handedness == "left"
    assert turns == [("left:victory", Motion(angular=0.5)), ("right:victory", Motion(angular=-0.5))]
    # Without the pairs file the same hand is plain victory, which moves nothing.
    (plain,) = canned(None).recognize([victory], None, 0.0)
    assert plain.name == "victory" and "victory" not in profile.mappings
