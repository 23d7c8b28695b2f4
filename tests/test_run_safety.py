"""What a new user meets when a shipped set-up cannot work as asked (issue 14, items 1-4):
a clear error at start, never a crash or a run that silently does nothing."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from wigwag import viz
from wigwag.app import actuation_from_spec, build_pipeline
from wigwag.cli.configs import check
from wigwag.cli.macro import macro_run
from wigwag.cli.run import run
from wigwag.errors import ConfigError
from wigwag.estimators import PassThrough
from wigwag.macro_run import run_macro
from wigwag.robots import LogRobot, SimRobot
from wigwag.robots.options import build_robot
from wigwag.sources.synthetic import ScriptStep, SyntheticOperator
from wigwag.spec import PipelineSpec
from wigwag.types import Frame

VIDEO = SHARED_DATA / "media" / "videos" / "thumbs_up.mp4"
SEED_CONTROLLER = SHARED_DATA / "hand_landmarks" / "asl_jjocram" / "controller"
SRC = Path(__file__).resolve().parents[1] / "src"


def _headless_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    # The worktree's code, also in the child process.
    return env | {"PYTHONPATH": str(SRC), "QT_QPA_PLATFORM": "xcb", "MPLBACKEND": "Agg"}


def _wigwag(*args: str, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    command = [sys.executable, "-m", "wigwag", *args]
    return subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)


def _operator(seconds: float = 4.0) -> SyntheticOperator:
    return SyntheticOperator((ScriptStep("forward", seconds),))


def _lines(log: Path) -> list[dict[str, object]]:
    return [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]


# ------------------------------------------------------------------ 1: --show, headless


def test_no_display_is_found_without_display_or_wayland_on_linux(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(viz.sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    problem = viz.display_problem()
    assert problem is not None and "DISPLAY" in problem
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(viz, "_highgui_backend", lambda: "QT")
    monkeypatch.setattr(viz, "x_display_problem", lambda display: None)  # an X server answers
    assert viz.display_problem() is None


def test_an_opencv_without_highgui_has_no_window_either(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(viz, "_highgui_backend", lambda: None)
    problem = viz.display_problem()
    assert problem is not None and "OpenCV" in problem


@pytest.mark.subprocess
@pytest.mark.realdata
@pytest.mark.skipif(not VIDEO.exists(), reason=f"real video not found at {VIDEO}")
def test_run_show_without_a_display_exits_2_naming_save_before_any_frame(tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    done = _wigwag("run", "--source", str(VIDEO), "--show", "--max-frames", "20", "--log", str(log),
                   env=_headless_env())  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert "--save" in done.stderr and "display" in done.stderr
    assert not log.exists()  # refused before the run began


#: A display number no X server of this machine uses (the tests skip if one does).
UNSERVED = 987


def _unserved_display() -> str:
    if Path(f"/tmp/.X11-unix/X{UNSERVED}").exists():
        pytest.skip(f"an X server has display :{UNSERVED} here")
    return f":{UNSERVED}"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="X11 displays and abstract sockets: Linux")
def test_a_display_with_no_x_server_is_unreachable_and_one_that_listens_is_not() -> None:
    display = _unserved_display()
    problem = viz.x_display_problem(display)
    assert problem is not None and display in problem and f"/tmp/.X11-unix/X{UNSERVED}" in problem
    # An X server's own socket (Linux's abstract name, as Xorg and Xvfb listen on): reachable.
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as server:
        server.bind(f"\0/tmp/.X11-unix/X{UNSERVED}")
        server.listen(1)
        assert viz.x_display_problem(display) is None
        assert viz.x_display_problem(f"unix{display}.0") is None
    assert viz.x_display_problem(display) is not None  # gone with its server


def test_a_tcp_display_is_reachable_only_while_something_listens_on_its_port() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as server:
        server.bind(("127.0.0.1", 0))
        port = server.getsockname()[1]
        if port <= 6000:
            pytest.skip(f"the free port {port} is no X display's")
        display = f"127.0.0.1:{port - 6000}"
        server.listen(1)
        assert viz.x_display_problem(display) is None
    problem = viz.x_display_problem(display)
    assert problem is not None and f"127.0.0.1 port {port}" in problem


def test_a_display_name_of_a_form_the_probe_does_not_know_is_left_to_qt() -> None:
    assert viz.x_display_problem("decnet::0") is None
    assert viz.x_display_problem("wayland-0") is None


@pytest.mark.subprocess
@pytest.mark.realdata
@pytest.mark.skipif(not VIDEO.exists(), reason=f"real video not found at {VIDEO}")
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="X11 displays: Linux")
def test_run_show_on_a_display_with_no_x_server_exits_2_instead_of_aborting(tmp_path: Path) -> None:
    """Qt's xcb back end aborted the process (exit 134) at the first frame, the log cut
    short without its stop line."""
    log = tmp_path / "run.jsonl"
    env = _headless_env() | {"DISPLAY": _unserved_display()}
    done = _wigwag("run", "--source", str(VIDEO), "--show", "--max-frames", "20", "--log", str(log), env=env)
    assert done.returncode == 2, done.stderr
    assert f"no X server answers on display ':{UNSERVED}'" in done.stderr and "--save" in done.stderr
    assert not log.exists()  # refused before the run began


@pytest.fixture
def xvfb() -> Iterator[str]:
    """A virtual X server's display (``apt-get install xvfb``); skips without one."""
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (apt-get install xvfb)")
    command = ["Xvfb", "-displayfd", "1", "-nolisten", "tcp", "-screen", "0", "640x480x24"]
    server = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        assert server.stdout is not None
        number = server.stdout.readline().strip()  # written once it accepts connections
        if not number:
            pytest.skip("Xvfb did not start")
        yield f":{number}"
    finally:
        server.terminate()
        server.wait(timeout=30)


@pytest.mark.subprocess
@pytest.mark.realdata
@pytest.mark.skipif(not VIDEO.exists(), reason=f"real video not found at {VIDEO}")
def test_run_show_on_a_display_with_an_x_server_shows_the_run_to_its_end(xvfb: str, tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    env = _headless_env() | {"DISPLAY": xvfb}
    done = _wigwag("run", "--source", str(VIDEO), "--show", "--max-frames", "10", "--log", str(log),
                   "--robot", "log", env=env)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert _lines(log)[-1]["reason"] == "exit"


@pytest.mark.subprocess
@pytest.mark.realdata
@pytest.mark.skipif(not VIDEO.exists(), reason=f"real video not found at {VIDEO}")
def test_record_show_without_a_display_exits_2_before_any_frame(tmp_path: Path) -> None:
    out = tmp_path / "samples.csv"
    done = _wigwag("record", "--label", "up", "--source", str(VIDEO), "--out", str(out), "--show",
                   "--kind", "arm", env=_headless_env())  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert "display" in done.stderr and "without --show" in done.stderr
    assert not out.exists()


class _EstimatorThatFailsToClose(PassThrough):
    def close(self) -> None:
        raise RuntimeError("estimator would not close")


def test_the_log_ends_with_the_stop_line_when_the_estimator_fails_to_close(tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    pipeline = build_pipeline(_operator(), gestures="marshalling", robot="log", log=log)
    pipeline.perception.estimator = _EstimatorThatFailsToClose()
    with pytest.raises(RuntimeError, match="would not close"):
        pipeline.run(max_frames=30)
    last = _lines(log)[-1]
    assert last["reason"] == "exit" and last["commands"] == [{"type": "stop"}]


class _RobotThatFailsToClose(LogRobot):
    def close(self, t: float) -> None:
        super().close(t)
        raise RuntimeError("robot would not close")


def test_the_log_ends_with_the_stop_line_when_the_robot_fails_to_close(tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    pipeline = build_pipeline(_operator(), gestures="marshalling", robot=_RobotThatFailsToClose(), log=log)
    with pytest.raises(RuntimeError, match="would not close"):
        pipeline.run(max_frames=30)
    last = _lines(log)[-1]
    assert last["reason"] == "exit" and last["commands"] == [{"type": "stop"}]


class _SinkThatDies:
    def __init__(self) -> None:
        self.frames = 0

    def write(self, image: np.ndarray) -> bool:
        self.frames += 1
        if self.frames == 10:
            raise RuntimeError("window lost")
        return True

    def close(self) -> None:
        pass


def test_the_log_ends_with_the_stop_line_when_a_sink_fails_mid_run(tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    pipeline = build_pipeline(
        _operator(), gestures="marshalling", robot="log", log=log, sinks=[_SinkThatDies()]
    )
    with pytest.raises(RuntimeError, match="window lost"):
        pipeline.run()
    lines = _lines(log)
    assert len(lines) == 10 + 1
    assert lines[-1]["reason"] == "exit" and lines[-1]["commands"] == [{"type": "stop"}]


class _FrameThatFails(SyntheticOperator):
    def read(self) -> Frame | None:
        frame = super().read()
        if frame is not None and frame.index == 12:
            raise OSError("camera unplugged")
        return frame


def test_the_log_ends_with_the_stop_line_when_the_source_fails_mid_run(tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    source = _FrameThatFails((ScriptStep("forward", 4.0),))
    pipeline = build_pipeline(source, gestures="marshalling", robot="log", log=log)
    with pytest.raises(OSError, match="unplugged"):
        pipeline.run()
    lines = _lines(log)
    assert len(lines) == 12 + 1 and lines[-1]["reason"] == "exit"


@pytest.mark.subprocess
@pytest.mark.realdata
@pytest.mark.skipif(not VIDEO.exists(), reason=f"real video not found at {VIDEO}")
def test_a_run_killed_mid_way_leaves_the_stop_line_last_in_its_log(tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    command = [sys.executable, "-m", "wigwag", "run", "--source", str(VIDEO), "--realtime", "--robot", "log",
               "--log", str(log)]  # fmt: skip
    child = subprocess.Popen(command, env=_headless_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not log.exists() or len(log.read_text().splitlines()) < 5):
        time.sleep(0.1)
    child.send_signal(signal.SIGTERM)
    child.wait(timeout=60)
    lines = _lines(log)
    assert len(lines) >= 6 and lines[-1]["reason"] == "exit"
    assert lines[-1]["commands"] == [{"type": "stop"}]


# ------------------------------------------------- 2: an automaton needs a robot that acts


def test_an_automaton_in_the_simulator_without_a_world_is_refused_naming_world() -> None:
    with pytest.raises(ConfigError, match=r"--world warehouse") as err:
        build_pipeline(_operator(), automaton="warehouse", robot="sim")
    assert "NavigateTo" in str(err.value) and "warehouse" in str(err.value)


def test_an_automaton_on_the_log_robot_is_refused_as_replay_would_run_it() -> None:
    # replay's robot is the log robot unless told otherwise.
    with pytest.raises(ConfigError, match=r"log.*--robot sim --world warehouse"):
        build_pipeline(_operator(), automaton="warehouse", robot="log")


def test_the_controller_node_refuses_an_automaton_its_robot_cannot_carry_out() -> None:
    spec = PipelineSpec.of(automaton="warehouse", robot="sim")
    with pytest.raises(ConfigError, match="--world"):
        actuation_from_spec(spec, SimRobot())


@pytest.mark.slow
def test_an_automaton_in_the_warehouse_world_builds() -> None:
    pipeline = build_pipeline(_operator(), automaton="warehouse", world="warehouse")
    assert isinstance(pipeline.actuation.robot, SimRobot) and pipeline.actuation.robot.world is not None


def test_an_automaton_of_velocities_only_runs_on_any_robot(tmp_path: Path) -> None:
    path = tmp_path / "drive.yaml"
    path.write_text(
        "initial_state: q0\ntransitions:\n"
        "  - {from: q0, to: q0, with: forward, action: {type: velocity, linear: 0.2}}\n",
        encoding="utf-8",
    )
    assert build_pipeline(_operator(), automaton=str(path), robot="log").actuation.robot.name == "log"


def test_macro_run_refuses_a_robot_that_cannot_navigate(tmp_path: Path) -> None:
    macro = tmp_path / "run.txt"
    macro.write_text("go_to\nb\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="--world"):
        run_macro(macro, automaton="warehouse", robot=SimRobot())
    assert macro_run(macro, robot="log") == 2


def test_run_with_an_automaton_and_no_world_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    frames = _openpose_folder(tmp_path)
    assert run(source=str(frames), fps=10.0, automaton="warehouse") == 2
    assert "--world warehouse" in capsys.readouterr().err


def _openpose_folder(tmp_path: Path) -> Path:
    folder = tmp_path / "frames"
    folder.mkdir()
    for index in range(5):
        (folder / f"{index:06d}_keypoints.json").write_text('{"people": []}', encoding="utf-8")
    return folder


# ---------------------------------------------- 3: the seed's macro on the shipped warehouse


@pytest.mark.realdata
@pytest.mark.skipif(not SEED_CONTROLLER.exists(), reason=f"seed 001 files not found at {SEED_CONTROLLER}")
def test_the_seeds_own_macro_runs_on_the_default_world(capsys: pytest.CaptureFixture[str]) -> None:
    macro, automaton = SEED_CONTROLLER / "macro_test.txt", SEED_CONTROLLER / "automata_descriptor.json"
    assert macro_run(macro, automaton=str(automaton), json_output=True) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["completed"] and result["state"] == "q0" and result["failed"] == []
    robot = build_robot("sim", world="warehouse")
    assert isinstance(robot, SimRobot)
    done = run_macro(macro, automaton=automaton, robot=robot)
    assert done["completed"]
    assert robot.world is not None and robot.world.parcel_at("A") == "B"


# ---------------------------------------------------------------- 4: a way to stop


def _profile(tmp_path: Path, stop_name: str) -> Path:
    path = tmp_path / "profile.yaml"
    path.write_text(f"mappings:\n  forward: {{linear: 0.3}}\n  {stop_name}: stop\n", encoding="utf-8")
    return path


def test_teleop_whose_gestures_cannot_stop_is_refused_naming_the_option(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="--no-stop-gesture") as err:
        build_pipeline(_operator(), gestures="marshalling", teleop=str(_profile(tmp_path, "halt")))
    assert "halt" in str(err.value) and "stop" in str(err.value)


def test_teleop_without_a_stop_gesture_runs_when_the_user_says_so(tmp_path: Path) -> None:
    profile = str(_profile(tmp_path, "halt"))
    pipeline = build_pipeline(_operator(), gestures="marshalling", teleop=profile, stop_gesture=False)
    assert pipeline.run().frames > 0


def _codes_without_stop(tmp_path: Path) -> Path:
    path = tmp_path / "codes.yaml"
    path.write_text(
        "rule: seed002\ncodes:\n  - {code: '10000', gesture: go_to}\n  - {code: '01000', gesture: B}\n",
        encoding="utf-8",
    )
    return path


def test_check_of_a_code_table_that_cannot_stop_the_robot_says_run_would_refuse_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    codes = _codes_without_stop(tmp_path)
    with pytest.raises(ConfigError, match="no gesture of the recognizer stops the robot") as refused:
        build_pipeline(_operator(), hands=str(codes))
    assert check([codes]) == 1
    said = " ".join(capsys.readouterr().err.split())
    assert f"{codes}: wigwag run --hands {codes} would refuse it: {refused.value}" in said
    assert f"the gestures of {codes} are go_to, B" in said


def test_an_automaton_whose_stop_symbols_no_gesture_gives_is_refused(tmp_path: Path) -> None:
    hands = str(_codes_without_stop(tmp_path))
    with pytest.raises(ConfigError, match=r"stop, cancel.*--no-stop-gesture"):
        build_pipeline(_operator(), hands=hands, automaton="warehouse", world="warehouse")
    pipeline = build_pipeline(
        _operator(), hands=hands, automaton="warehouse", world="warehouse", stop_gesture=False
    )
    assert pipeline.actuation.controller.report is not None


def test_an_alias_to_stop_is_a_way_to_stop(tmp_path: Path) -> None:
    automaton = tmp_path / "auto.yaml"
    automaton.write_text(
        "initial_state: q0\naliases: {B: stop}\n"
        "transitions:\n  - {from: q0, to: q0, with: go_to, action: none}\n",
        encoding="utf-8",
    )
    build_pipeline(
        _operator(), hands=str(_codes_without_stop(tmp_path)), automaton=str(automaton), robot="log"
    )


def test_no_stop_gesture_is_a_spec_field_and_a_flag() -> None:
    assert PipelineSpec().controller.stop_gesture is True
    assert PipelineSpec.of(stop_gesture=False).controller.stop_gesture is False


@pytest.mark.parametrize(
    "setup",
    [
        {"gestures": "marshalling"},
        {"gestures": "custom"},
        {"gestures": "cycling"},
        {"hands": "seed002"},
        {"hands": "seed002", "automaton": "warehouse", "world": "warehouse"},
    ],
)
def test_every_shipped_pairing_can_stop(setup: dict[str, str]) -> None:
    build_pipeline(_operator(), **setup)


def test_check_refuses_a_pipeline_spec_that_run_would_refuse(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    codes = tmp_path / "codes_with_stop.yaml"
    codes.write_text(
        "rule: seed002\ncodes:\n  - {code: '10000', gesture: go_to}\n  - {code: '01000', gesture: B}\n"
        "  - {code: '11111', gesture: stop}\n  - {code: '00000', gesture: cancel}\n",
        encoding="utf-8",
    )
    automaton = tmp_path / "go.yaml"
    automaton.write_text(
        "initial_state: q0\ntransitions:\n  - {from: q0, to: q1, with: go_to, action: none}\n"
        "  - {from: q1, to: q0, with: B, action: {type: set_navigation_goal, coordinate: $with}}\n",
        encoding="utf-8",
    )
    no_world = tmp_path / "no_world.yaml"
    no_world.write_text(
        f"recognizer: {{hands: {codes}}}\ncontroller: {{automaton: {automaton}}}\n", encoding="utf-8"
    )
    no_stop = tmp_path / "no_stop.yaml"
    no_stop.write_text(f"controller: {{teleop: {_profile(tmp_path, 'halt')}}}\n", encoding="utf-8")
    assert check([no_world, no_stop]) == 1
    err = " ".join(capsys.readouterr().err.split())
    assert "--world warehouse" in err and "--no-stop-gesture" in err
