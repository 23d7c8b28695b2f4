"""``wigwag launch``: the split pipeline's nodes as child processes, each command built
from the pipeline spec."""

from __future__ import annotations

import contextlib
import ctypes
import json
import logging
import signal
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from wigwag.errors import ConfigError
from wigwag.latency import EventDelay, RunDelays
from wigwag.nodes.guard import check_guard
from wigwag.nodes.options import check_controller, check_estimator, check_recognizer
from wigwag.nodes.topics import (
    LINGER_S,
)
from wigwag.robots.kinds import robot_capabilities
from wigwag.ros.network import (
    discovery_scope,
)
from wigwag.shutdown import StopRequest, stop_requested
from wigwag.spec import PipelineSpec, command_spec, flags_of

__all__ = [
    "LaunchResult",
    "LogSummary",
    "launch_commands",
    "launch_main",
    "launch_nodes",
    "node_arguments",
    "node_specs",
]

logger = logging.getLogger(__name__)

#: prctl option: the signal a child gets when its parent dies (Linux).
_PR_SET_PDEATHSIG = 1
#: How long ``launch`` gives a child to exit after a signal before killing it.
_CHILD_EXIT_S = 10.0
#: A guard that dies is started again after this delay (ROS 2 launch's ``respawn_delay``),
#: short because the base gets no zero until a guard runs, at most this many times per
#: launch (its ``respawn_max_retries``), so a guard that cannot start ends the launch.
_GUARD_RESPAWN_DELAY_S = 0.2
_GUARD_RESPAWNS = 5

_OFF_LAUNCH = "launch: with discovery off no node can find another, so the launched nodes could not talk"


def node_specs(spec: PipelineSpec) -> dict[str, PipelineSpec]:
    """The spec of each node ``wigwag launch`` starts for ``spec``, in start order
    (downstream first): the same pipeline, each node told whom to wait for. A ros2 robot
    gets a guard between the controller (on ``cmd_vel_in``) and the robot's ``cmd_vel``;
    ``sim`` and ``log`` live in the controller. Each node's own checks (those its main
    function starts with) run here, so a mistake is reported before anything starts."""
    speaks_ros = robot_capabilities(spec.robot.robot).speaks_ros
    nodes: dict[str, PipelineSpec] = {}
    if speaks_ros:
        nodes["guard"] = spec.replace(guard_input="cmd_vel_in", guard_output="cmd_vel")
    nodes["controller"] = spec.replace(robot_cmd_vel_topic="cmd_vel_in", wait_robot=speaks_ros, wait_for=())
    nodes["recognizer"] = spec.replace(wait_for=("controller",), wait_robot=False)
    nodes["estimator"] = spec.replace(wait_for=("recognizer",), wait_robot=False)
    if speaks_ros:
        check_guard(nodes["guard"])
    check_controller(nodes["controller"])
    check_recognizer(nodes["recognizer"])
    check_estimator(nodes["estimator"])
    if spec.nodes.discovery == "off":
        raise ConfigError(_OFF_LAUNCH)
    return nodes


def node_arguments(command: str, spec: PipelineSpec) -> list[str]:
    """The flags that give ``command`` (``node controller``) the fields of ``spec`` that
    differ from the command's defaults; the source and the namespace are always given."""
    defaults = command_spec(command)
    args: list[str] = []
    for flag in flags_of(command):
        section, name = flag.path
        value, default = getattr(getattr(spec, section), name), getattr(getattr(defaults, section), name)
        if value == default and flag.name not in ("--source", "--namespace"):
            continue  # every node must agree on the namespace, so it is spelled out
        if name == "options" and value:
            raise ConfigError(f"{command}: robot options go in a --robot-options-file file for the nodes")
        if isinstance(value, bool):
            args.append(flag.name if value else "--no-" + flag.name.removeprefix("--"))
        elif name == "image_size" and value is not None:
            args += [flag.name, "{}x{}".format(*value)]
        elif isinstance(value, tuple):
            for item in value:
                args += [flag.name, str(item)]
        elif value is not None:
            args += [flag.name, str(value)]
    return args


def launch_commands(
    spec: PipelineSpec, *, program: Sequence[str] = (sys.executable, "-m", "wigwag.nodes")
) -> dict[str, list[str]]:
    """The command line of each node, in start order (guard, controller, recognizer,
    estimator): ``program`` then the stage and its flags. With ``program=("wigwag",
    "node")`` these are the commands to type by hand."""
    return {
        name: [*program, name, *node_arguments(f"node {name}", node)]
        for name, node in node_specs(spec).items()
    }


@dataclass
class LaunchResult:
    """How a launch went, for its summary: each node's command and exit code (in start
    order), how many times the guard was started again, why it ended, when it started
    (``time.time()``) and its wall time, and the exit code :func:`launch_main` returns."""

    commands: dict[str, list[str]]
    started: float = field(default_factory=time.time)
    exit_codes: dict[str, int | None] = field(default_factory=dict)
    guard_restarts: int = 0
    ended: str = ""
    seconds: float = 0.0
    code: int = 0


@dataclass(frozen=True)
class LogSummary:
    """What a controller's ``--log`` says of a run: frames, event onsets, commands by type,
    whether it ends with the exit line (the robot's final stop), and the events' delays."""

    lines: int
    frames: int
    events: list[tuple[float, str]]
    commands: Counter[str]
    exit_line: bool
    delays: RunDelays = field(default_factory=RunDelays)

    @classmethod
    def read(cls, path: Path) -> LogSummary:
        """The summary of the log at ``path``; lines that are not JSON are counted only."""
        lines = frames = 0
        events: list[tuple[float, str]] = []
        commands: Counter[str] = Counter()
        delays = RunDelays()
        last: dict[str, object] = {}
        with path.open(encoding="utf-8") as log:
            for text in log:
                lines += 1
                try:
                    last = json.loads(text)
                except json.JSONDecodeError:
                    last = {}
                    continue
                frames += last.get("frame") is not None
                event, t = last.get("event"), last.get("t")
                if isinstance(event, dict) and isinstance(t, int | float) and event.get("since") == t:
                    events.append((float(t), str(event.get("name"))))
                commands.update(str(c.get("type")) for c in last.get("commands") or [] if isinstance(c, dict))
                with contextlib.suppress(ValueError):  # a latency that is not one is not counted
                    if (delay := EventDelay.from_log(last)) is not None:
                        delays.add(delay)
        return cls(lines, frames, events, commands, last.get("reason") == "exit", delays)


def launch_main(spec: PipelineSpec, *, program: Sequence[str] | None = None) -> int:
    """Start the split pipeline's nodes as child processes and wait until the controller
    has finished the stream; then stop the guard (its zero Twist is the last word).

    A guard that exits while the controller runs (killed, crashed) is started again after
    0.2 s, as ROS 2 launch's ``respawn=True``, at most 5 times; each start is logged, and
    the new guard's first word is a zero Twist. SIGTERM, SIGHUP or SIGINT stops every child (each
    stops cleanly; any still running after 10 s is killed) and returns 130. Returns the
    first failing child's exit code (the guard's, once it may not start again), else 0.
    Raises ConfigError when discovery is off, which would leave every node alone."""
    return launch_nodes(spec, program=program).code


def launch_nodes(spec: PipelineSpec, *, program: Sequence[str] | None = None) -> LaunchResult:
    """:func:`launch_main`, returning what a summary says (its ``code`` is the exit code)."""
    nodes = spec.nodes
    if discovery_scope(range=nodes.discovery, static_peers=nodes.static_peers).range == "off":
        raise ConfigError(_OFF_LAUNCH + " (ROS_AUTOMATIC_DISCOVERY_RANGE=OFF)")
    commands = launch_commands(spec) if program is None else launch_commands(spec, program=program)
    result = LaunchResult(commands)
    children: dict[str, subprocess.Popen[bytes]] = {}
    started = time.monotonic()
    with stop_requested("launch") as stop:
        try:
            for name, argv in commands.items():
                children[name] = _start(name, argv)
            result.code = _supervise(children, commands, stop, result)
        finally:
            _stop_children(children)
            result.exit_codes = {name: child.returncode for name, child in children.items()}
            result.seconds = time.monotonic() - started
    if stop.requested:
        result.code = 130
        result.ended = "a signal stopped it"
    return result


def _terminate_with_parent() -> None:
    """In the child before it runs (Linux): SIGTERM when launch dies, so that even a killed
    launch leaves no node running and the controller still stops its robot."""
    if sys.platform == "linux":
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _start(name: str, argv: Sequence[str]) -> subprocess.Popen[bytes]:
    logger.info("launch: %s", " ".join(argv))
    return subprocess.Popen(argv, stdin=subprocess.DEVNULL, preexec_fn=_terminate_with_parent)


def _supervise(
    children: dict[str, subprocess.Popen[bytes]],
    commands: dict[str, list[str]],
    stop: StopRequest,
    result: LaunchResult,
) -> int:
    controller = children["controller"]
    respawns = 0
    while not stop.requested:
        result.guard_restarts = respawns
        for name, child in list(children.items()):
            code = child.poll()
            if code is None:
                continue
            if name == "guard" and controller.poll() is None and respawns < _GUARD_RESPAWNS:
                respawns += 1
                logger.error(
                    "launch: the guard exited with code %s; starting it again in %g s (%d of %d)",
                    code,
                    _GUARD_RESPAWN_DELAY_S,
                    respawns,
                    _GUARD_RESPAWNS,
                )
                if stop.sleep(_GUARD_RESPAWN_DELAY_S):
                    return 130
                children[name] = _start(name, commands[name])
            elif code != 0 or name == "guard":
                again = f" after {respawns} restarts" if name == "guard" and respawns else ""
                logger.error("launch: %s exited with code %s%s; stopping the others", name, code, again)
                result.guard_restarts = respawns
                result.ended = f"the {name} exited with code {code}{again}"
                return code or 1
        if controller.poll() is not None:
            # The stream is over; the estimator and recognizer end by themselves.
            for name in ("estimator", "recognizer"):
                child = children[name]
                try:
                    child.wait(timeout=LINGER_S)
                except subprocess.TimeoutExpired:
                    logger.warning("launch: %s still running after the controller ended", name)
            result.guard_restarts = respawns
            result.ended = "the controller finished the stream"
            return next((c.returncode for c in children.values() if c.returncode not in (None, 0)), 0)
        stop.sleep(0.1)
    return 130


def _stop_children(children: dict[str, subprocess.Popen[bytes]]) -> None:
    # Upstream first and the guard last, so that the guard's zero Twist comes after the
    # controller's.
    for group in (("estimator", "recognizer", "controller"), ("guard",)):
        running = [children[n] for n in group if n in children and children[n].poll() is None]
        for child in running:
            child.send_signal(signal.SIGINT)
        for child in running:
            try:
                child.wait(timeout=_CHILD_EXIT_S)
            except subprocess.TimeoutExpired:
                logger.error("launch: pid %d did not stop within %g s; killing it", child.pid, _CHILD_EXIT_S)
                child.kill()
                child.wait()
