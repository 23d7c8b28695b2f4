"""The stage loop's two steps (wigwag.stages): Perception gives what the pipeline sees,
Actuation always leaves the robot stopped, and the robots' optional capabilities are the
protocols each back end satisfies."""

from __future__ import annotations

import random
import uuid
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from wigwag.app import actuation_from_spec, automaton_controller, build_pipeline, perception_from_spec
from wigwag.config import resolve_config
from wigwag.control.teleop import TeleopController, TeleopProfile
from wigwag.filter import FilterConfig, StabilityFilter
from wigwag.pipeline import StageRecord
from wigwag.robots import LogRobot, Robot, SimRobot
from wigwag.robots.base import (
    HasMinimap,
    Realtime,
    RendersTrajectory,
    RobotState,
    TravelsDistance,
    WaitsForConnection,
)
from wigwag.ros import loopback_config
from wigwag.sources.synthetic import SyntheticOperator
from wigwag.spec import PipelineSpec
from wigwag.stages import Actuation, Perception
from wigwag.types import Cancel, Command, Event, Gesture, NavigateTo, Stop, Task, Velocity


class _Taps:
    """A stage tap that keeps every record."""

    def __init__(self) -> None:
        self.records: list[StageRecord] = []

    def write(self, record: StageRecord) -> None:
        self.records.append(record)

    def close(self) -> None:
        pass


class _Watched:
    """A robot (dry run by default) whose every execute and close is remembered, in order."""

    def __init__(self, robot: Robot | None = None) -> None:
        self.robot = robot if robot is not None else LogRobot()
        self.name = self.robot.name
        self.calls: list[tuple[str, Any]] = []

    def execute(self, command: Command, t: float) -> Task | None:
        self.calls.append(("execute", command))
        return self.robot.execute(command, t)

    def update(self, t: float) -> None:
        self.robot.update(t)

    def close(self, t: float) -> None:
        self.calls.append(("close", t))
        self.robot.close(t)

    @property
    def state(self) -> RobotState:
        return self.robot.state


def _teleop() -> TeleopController:
    return TeleopController(TeleopProfile.load(resolve_config("teleop", "marshalling")))


def _names(gestures: Any) -> list[tuple[str, float]]:
    return [(g.name, round(g.score, 9)) for g in gestures]


@pytest.mark.slow
def test_perception_on_synthetic_frames_sees_what_the_pipeline_run_saw(tmp_path: Path) -> None:
    taps = _Taps()
    build_pipeline(SyntheticOperator(), taps=[taps], robot="log", log=tmp_path / "run.jsonl").run()
    frames = [r for r in taps.records if r.frame is not None]

    source = SyntheticOperator()
    perception = perception_from_spec(PipelineSpec(), source)
    seen = [perception.step(frame) for frame in source]
    perception.close()

    assert len(seen) == len(frames) > 100
    assert [_names(s.gestures) for s in seen] == [_names(r.gestures) for r in frames]
    assert [None if s.event is None else (s.event.name, s.event.t) for s in seen] == [
        None if r.event is None else (r.event.name, r.event.t) for r in frames
    ]
    assert [s.operator is None for s in seen] == [r.operator is None for r in frames]
    assert any(s.event is not None and s.event.is_onset for s in seen)


@pytest.mark.slow
def test_perception_recognizes_skeletons_estimated_elsewhere_as_from_frames() -> None:
    source = SyntheticOperator()
    frames = list(source)
    from_frames = perception_from_spec(PipelineSpec(), SyntheticOperator())
    from_skeletons = perception_from_spec(PipelineSpec())

    for frame in frames:
        a = from_frames.step(frame)
        b = from_skeletons.recognize(frame.skeletons or (), frame.t)
        assert (_names(a.gestures), a.event) == (_names(b.gestures), b.event)


@pytest.mark.slow
def test_perception_without_recognizer_gives_the_operator_and_no_gestures() -> None:
    source = SyntheticOperator()
    spec = PipelineSpec()
    full = perception_from_spec(spec, source)
    only_operator = Perception(estimator=full.estimator, tracker=full.tracker)

    seen = [only_operator.step(frame) for frame in source]

    assert any(s.operator is not None for s in seen)
    assert all(s.gestures == () and s.event is None for s in seen)


def test_actuation_close_ends_with_a_stop_on_the_robot_after_motion() -> None:
    robot = _Watched()
    actuation = Actuation(controller=_teleop(), robot=robot)
    for k in range(5):
        actuation.step(Event("forward", 0.1 * k, since=0.0), 0.1 * k)
    assert any(isinstance(c, Velocity) and c.linear > 0 for _, c in robot.calls)

    done = actuation.close(0.5)

    assert done.commands == (Stop(),) and done.report is None
    assert robot.calls[-2:] == [("execute", Stop()), ("close", 0.5)]
    assert robot.state.linear == 0.0


def test_actuation_close_closes_the_robot_even_when_the_controller_fails() -> None:
    class Failing(TeleopController):
        def close(self) -> list[Command]:
            raise RuntimeError("controller broke")

    robot = _Watched()
    actuation = Actuation(controller=Failing(_teleop().profile), robot=robot)

    with pytest.raises(RuntimeError, match="controller broke"):
        actuation.close(1.0)

    assert robot.calls[-1] == ("close", 1.0)


def test_actuation_close_cancels_the_running_navigation_then_stops() -> None:
    robot = _Watched(SimRobot(world="warehouse"))
    sequencer = automaton_controller("warehouse")
    actuation = Actuation(controller=sequencer, robot=robot)
    step = sequencer.automaton.run_macro(["go_to", "B"], 0.0, name="test")
    actuation.send(step.commands, 0.0)
    actuation.step(None, 0.1)
    assert any(isinstance(c, NavigateTo) for _, c in robot.calls)

    done = actuation.close(0.2)

    assert done.commands == (Cancel(), Stop())
    assert robot.calls[-3:] == [("execute", Cancel()), ("execute", Stop()), ("close", 0.2)]
    assert robot.state.linear == 0.0


def test_a_stall_stop_goes_to_the_robot_and_teleop_restarts_from_rest() -> None:
    robot = _Watched()
    controller = _teleop()
    actuation = Actuation(controller=controller, robot=robot)
    for k in range(5):
        actuation.step(Event("forward", 0.1 * k, since=0.0), 0.1 * k)
    assert not controller.stopped

    assert actuation.stop(0.4) == Stop()
    actuation.restart()

    assert robot.calls[-1] == ("execute", Stop())
    assert controller.stopped and controller.linear == 0.0


def test_actuation_from_spec_drives_the_robot_it_is_given_with_the_spec_controller() -> None:
    robot = LogRobot()
    teleop = actuation_from_spec(PipelineSpec(), robot)
    # An automaton needs a robot that carries out its navigation: the simulator in a world.
    warehouse = SimRobot(world="warehouse")
    sequencer = actuation_from_spec(PipelineSpec().replace(automaton="warehouse"), warehouse)

    assert teleop.robot is robot and teleop.controller.report is None
    assert sequencer.robot is warehouse
    assert sequencer.controller.report is not None and sequencer.controller.report.state


def test_the_simulator_has_the_capabilities_the_overlay_and_the_summary_use() -> None:
    robot = SimRobot()
    assert isinstance(robot, HasMinimap)
    assert isinstance(robot, RendersTrajectory)
    assert isinstance(robot, TravelsDistance)
    assert not isinstance(robot, WaitsForConnection)
    assert not isinstance(robot, Realtime)


def test_the_dry_run_robot_has_no_optional_capability() -> None:
    robot = LogRobot()
    for capability in (HasMinimap, RendersTrajectory, TravelsDistance, WaitsForConnection, Realtime):
        assert not isinstance(robot, capability)


@pytest.fixture
def loopback_dds() -> Iterator[None]:
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CYCLONEDDS_URI", loopback_config())
        for variable in ("ROS_LOCALHOST_ONLY", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS"):
            mp.delenv(variable, raising=False)
        mp.setenv("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 200)))
        yield


@pytest.mark.dds
def test_the_ros2_robot_moves_in_real_time_and_can_wait_for_its_base(loopback_dds: None) -> None:
    from wigwag.robots.ros2 import Ros2Robot

    robot = Ros2Robot(namespace=f"/wigwag_test_{uuid.uuid4().hex[:8]}", backend="dds")
    try:
        assert isinstance(robot, WaitsForConnection)
        assert isinstance(robot, Realtime) and robot.realtime
        assert not isinstance(robot, HasMinimap)
        assert not isinstance(robot, TravelsDistance)
    finally:
        robot.close(0.0)


class _SureForward:
    """A recognizer sure of ``forward`` on every frame, whatever the operator does."""

    name = "sure_forward"

    def recognize(self, skeletons: Any, operator: Any, t: float) -> list[Gesture]:
        return [Gesture("forward", 1.0, t, self.name)]


def test_perception_gives_a_still_operator_s_speed_to_a_filter_that_asks_for_it() -> None:
    # The synthetic operator's first body, shown still or sliding sideways (several
    # shoulder widths per second): a filter whose fast path asks for a still operator fires
    # on the fourth frame for the still body (the first frame's speed is unknown), and on
    # the ninth (4 votes, then 0.3 s at 15 fps) for the sliding one; one that does not ask
    # fires on the third for both.
    (body,) = next(iter(SyntheticOperator())).skeletons or ()
    gated = FilterConfig(k=4, n=6, min_hold=0.3, sure_frames=3, sure_score=0.9, sure_max_speed=0.5)
    fired = {}
    for config in (gated, gated.model_copy(update={"sure_max_speed": None})):
        for step in (0.0, 0.05):
            perception = Perception(
                estimator=perception_from_spec(PipelineSpec()).estimator,
                tracker=perception_from_spec(PipelineSpec()).tracker,
                recognizer=_SureForward(),
                stability=StabilityFilter(config),
            )
            events = []
            for i in range(10):
                moved = replace(body, points=body.points + np.array([step * i, 0.0, 0.0]))
                events.append(perception.recognize([moved], i / 15.0).event is not None)
            fired[(config.sure_max_speed, step)] = events.index(True)
    assert fired == {(0.5, 0.0): 3, (0.5, 0.05): 8, (None, 0.0): 2, (None, 0.05): 2}
