"""Seed 001's warehouse run, end to end: macros and real hand recordings drive the automaton,
the simulator delivers the parcel."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from tests.logcheck import replayable_log
from wigwag.app import build_pipeline
from wigwag.cli.configs import check
from wigwag.cli.evaluate import eval_
from wigwag.cli.macro import macro_run
from wigwag.cli.run import replay, run
from wigwag.errors import ConfigError
from wigwag.learn.datasets import read_takahashi_csv
from wigwag.learn.training import train_model
from wigwag.macro_run import run_macro
from wigwag.robots.options import build_robot
from wigwag.robots.sim import SimRobot
from wigwag.sources.openpose import OpenPoseSource

SEED_RUN = ["go_to", "b", "pick_up", "d", "go_to", "c", "drop_down"]  # seed 001 4.3.4


def _macro(tmp_path: Path, symbols: list[str]) -> Path:
    path = tmp_path / "run.txt"
    path.write_text("\n".join(symbols) + "\n", encoding="utf-8")
    return path


def _sim() -> SimRobot:
    robot = build_robot("sim", world="warehouse")
    assert isinstance(robot, SimRobot)
    return robot


def test_the_seed_warehouse_run_delivers_parcel_d_at_c(tmp_path: Path) -> None:
    robot = _sim()
    result = run_macro(_macro(tmp_path, SEED_RUN), automaton="warehouse", robot=robot)
    assert result["completed"] and result["state"] == "q0"
    commands = [entry["command"] for entry in result["log"] if "command" in entry]
    assert [c["type"] for c in commands] == ["navigate", "publish", "navigate", "publish"]
    assert commands[0]["waypoint"] == "B" and commands[2]["waypoint"] == "C"
    assert commands[1]["data"] == {"data": "pick_up D"} and commands[3]["data"] == {"data": "drop_down"}
    assert robot.world is not None and robot.world.parcel_at("D") == "C"
    assert robot.carrying is None
    assert robot.state.linear == 0.0 and robot.state.angular == 0.0


def test_an_invalid_macro_is_refused_before_anything_moves(tmp_path: Path) -> None:
    robot = _sim()
    with pytest.raises(ConfigError, match=r"run\.txt:3"):
        run_macro(_macro(tmp_path, ["go_to", "b", "drop_down"]), automaton="warehouse", robot=robot)
    assert robot.distance_travelled() == 0.0
    assert robot.world is not None and robot.world.parcel_at("D") == "B"


def test_macro_run_exits_1_when_an_action_fails_and_says_why(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Parcel K waits at E, far from the dock: picking it up from where the robot stands fails.
    assert macro_run(_macro(tmp_path, ["pick_up", "k"]), json_output=True) == 1
    result = json.loads(capsys.readouterr().out)
    assert not result["completed"] and result["state"] == "q1"  # back to waiting for a letter
    assert "K" in result["failed"][0]["reason"] and "away" in result["failed"][0]["reason"]


def test_macro_run_writes_the_map_with_the_path(tmp_path: Path) -> None:
    picture = tmp_path / "map.png"
    assert macro_run(_macro(tmp_path, SEED_RUN), trajectory=picture) == 0
    assert picture.stat().st_size > 10_000


# --------------------------------------------------------------------- real hand recording

LETTERS = SHARED_DATA / "hand_landmarks" / "asl_jjocram" / "static" / "keypoint.csv"
FPS = 10.0
# Y = go to, L = pick up, W = drop down (configs/automata/warehouse_asl.yaml); each letter
# held 1.5 s, then the hand lowered long enough for the cool-down and the drive.
SCRIPT = [("Y", 3), ("B", 40), ("L", 3), ("D", 5), ("Y", 3), ("C", 48), ("W", 4)]


@pytest.fixture(scope="module")
def asl_recording(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """An OpenPose JSON folder of real ASL hands (the letters' held-out rows) and a model
    trained on the other rows (blocked split)."""
    if not LETTERS.exists():
        pytest.skip(f"real data not found at {LETTERS}")
    folder = tmp_path_factory.mktemp("asl")
    data = read_takahashi_csv(LETTERS)
    result = train_model(data, split="blocked")
    model = result.model.save(folder / "asl.npz")
    frames = folder / "frames"
    frames.mkdir()
    test_rows = set(result.test_rows.tolist())
    index = 0

    def write(hand: np.ndarray | None) -> None:
        nonlocal index
        person = {"pose_keypoints_2d": [], "hand_left_keypoints_2d": [], "hand_right_keypoints_2d": []}
        if hand is not None:
            # Takahashi rows are wrist-relative and scaled to 1; place the hand in a 640x480 frame.
            pixels = np.column_stack([320 + 120 * hand[:, 0], 300 + 120 * hand[:, 1], np.ones(21)])
            person["hand_right_keypoints_2d"] = pixels.ravel().tolist()
        path = frames / f"{index:06d}_keypoints.json"
        path.write_text(json.dumps({"version": 1.3, "people": [person]}), encoding="utf-8")
        index += 1

    for letter, pause_s in SCRIPT:
        rows = [i for i in np.flatnonzero(data.labels == letter) if i in test_rows]
        for i in range(int(1.5 * FPS)):
            write(data.points[rows[i % len(rows)]])
        for _ in range(int(pause_s * FPS)):
            write(None)
    return frames, model


@pytest.mark.realdata
def test_a_recording_of_real_asl_hands_runs_the_warehouse_and_replays_identically(
    asl_recording: tuple[Path, Path], tmp_path: Path
) -> None:
    frames, model = asl_recording
    first, second = tmp_path / "first.jsonl", tmp_path / "second.jsonl"
    for log in (first, second):
        code = run(source=str(frames), hands=str(model), automaton="warehouse_asl", world="warehouse",
                   fps=FPS, log=log, json_summary=True)  # fmt: skip
        assert code == 0
    lines = [json.loads(line) for line in first.read_text().splitlines()]
    sent = [c for line in lines for c in line["commands"]]
    moves = [c for c in sent if c["type"] in ("navigate", "publish")]
    assert moves == [
        {"type": "navigate", "waypoint": "B"},
        {"type": "publish", "topic": "/control_arm", "msg_type": "std_msgs.msg.String",
         "data": {"data": "pick_up D"}},
        {"type": "navigate", "waypoint": "C"},
        {"type": "publish", "topic": "/control_arm", "msg_type": "std_msgs.msg.String",
         "data": {"data": "drop_down"}},
    ]  # fmt: skip
    results = [r for line in lines for r in line.get("automaton", {}).get("results", [])]
    assert [r["status"] for r in results] == ["succeeded"] * 4
    assert lines[-1]["reason"] == "exit" and lines[-1]["automaton"]["state"] == "q0"
    # Every refusal is logged with its reason, and nothing is sent for it.
    refused = [line for line in lines if "rejected" in line.get("automaton", {})]
    assert all(not line["commands"] for line in refused)
    # The same recording replays to the same log, line for line (but the wall time measured).
    assert replayable_log(first) == replayable_log(second)


@pytest.mark.realdata
def test_the_asl_recording_leaves_parcel_d_at_c(asl_recording: tuple[Path, Path]) -> None:
    frames, model = asl_recording
    pipeline = build_pipeline(
        OpenPoseSource(frames, fps=FPS), hands=model, automaton="warehouse_asl", world="warehouse"
    )
    pipeline.run()
    robot = pipeline.actuation.robot
    assert isinstance(robot, SimRobot) and robot.world is not None
    assert robot.world.parcel_at("D") == "C"


@pytest.mark.realdata
def test_check_knows_which_symbols_the_asl_model_can_give(
    asl_recording: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    _, model = asl_recording
    shipped = Path(__file__).resolve().parents[1] / "src" / "wigwag" / "configs" / "automata"
    # The ASL form aliases Y, L, W to the commands: every symbol is a gesture of the model.
    assert check([shipped / "warehouse_asl.yaml"], gestures=str(model)) == 0
    # The seed's form wants dynamic gestures (go_to, ...) that the letter model cannot give.
    assert check([shipped / "warehouse.yaml"], gestures=str(model)) == 1
    assert "'go_to' is not a gesture of the vocabulary" in capsys.readouterr().err


@pytest.mark.realdata
def test_record_then_replay_gives_the_same_commands_and_eval_reads_the_bag(
    asl_recording: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    frames, trained = asl_recording
    bag = tmp_path / "session.mcap"
    # The model lies beside the bag: replay reads what a bag names from its folder only.
    model = Path(shutil.copy(trained, tmp_path / "asl.npz"))
    setup = {"hands": str(model), "automaton": "warehouse_asl", "world": "warehouse"}
    assert run(source=str(frames), fps=FPS, record=bag, json_summary=True, **setup) == 0
    capsys.readouterr()
    # Recognition and control re-run on the recorded keypoints with the recorded spec (the
    # model, the automaton, the simulator in its world): the same commands, times too.
    assert replay(bag, check=True, json_summary=True) == 0
    replayed = json.loads(capsys.readouterr().out)
    assert replayed["differences"] == [] and replayed["replayed_commands"] == replayed["recorded_commands"]
    # The model agrees with the recording frame by frame (it is the model that recorded it).
    assert eval_(bag, model=model, json_output=True) == 0
    assert json.loads(capsys.readouterr().out)["accuracy"] == 1.0
    # A different automaton replays to different commands, and --check says so. The seed's
    # warehouse has no letter for stop, so it runs only when told to go without one.
    assert replay(bag, automaton="warehouse", check=True, json_summary=True) == 2
    assert "--no-stop-gesture" in capsys.readouterr().err
    assert replay(bag, automaton="warehouse", stop_gesture=False, check=True, json_summary=True) == 1
