"""The guard node: its decisions as tables, and the evidence across three processes.

The table tests drive ``TwistGuard`` with times and Twists only, no DDS. The process tests
run on loopback (``CYCLONEDDS_URI = loopback_config()``, a random ``ROS_DOMAIN_ID``): an
upstream controller process publishing at 20 Hz into the guard's input, the guard process
(``guard_main``, as ``wigwag node guard`` will call it), and this process as the robot,
subscribing ``cmd_vel``. Every child is killed in teardown, whatever happened.

Killing the guard itself (SIGKILL) under ``wigwag launch`` gets a new guard started, whose
first word is a zero Twist: the last test runs a launch whose guard is the real one and
whose other nodes are stand-ins, and kills that guard while commands flow. A guard that
dies for good leaves ``cmd_vel`` silent; the robot's own command timeout is then the last
line of defence (see ``wigwag.nodes.guard``).
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import random
import re
import signal
import subprocess
import sys
import textwrap
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("cyclonedds", reason="cyclonedds (Cyclone DDS for Python) is not installed")

from wigwag.errors import ConfigError
from wigwag.nodes.guard import TwistGuard, check_guard, is_zero, run_guard
from wigwag.nodes.launch import launch_main
from wigwag.ros import QosProfile, loopback_config
from wigwag.ros.codec import time_from_seconds
from wigwag.ros.messages import Header, Twist, TwistStamped, Vector3
from wigwag.ros.transport import DdsTransport
from wigwag.spec import PipelineSpec, apply_flags, command_spec
from wigwag.spec_sections import GuardSpec

#: What ``wigwag launch`` starts from: its own defaults (a ros2 robot behind a guard).
LAUNCH = command_spec("launch")

DOMAIN_ID = random.SystemRandom().randint(1, 200)
TIMEOUT = 10.0
WATCHDOG = 0.5
#: Scheduling slack allowed on top of the watchdog: two busy cores run three Pythons.
MARGIN = 0.3


@pytest.fixture(scope="module", autouse=True)
def loopback_dds() -> Iterator[None]:
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CYCLONEDDS_URI", loopback_config())
        for variable in ("ROS_LOCALHOST_ONLY", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS"):
            mp.delenv(variable, raising=False)  # the scope every child shares: loopback_config's
        mp.setenv("ROS_DOMAIN_ID", str(DOMAIN_ID))
        yield


def tw(linear: float = 0.0, angular: float = 0.0, *, y: float = 0.0) -> Twist:
    return Twist(linear=Vector3(x=linear, y=y), angular=Vector3(z=angular))


ZERO = tw()

# --- The pure core, as tables ------------------------------------------------------------------

# Each step: ("in", t, Twist) or ("tick", t); then what the guard publishes (None: nothing).
Step = tuple[str, float, Twist | None, Twist | None]

TABLES: dict[str, tuple[dict[str, Any], list[Step]]] = {
    "relays each input as it comes": (
        {},
        [
            ("in", 0.00, tw(0.3, 0.1), tw(0.3, 0.1)),
            ("tick", 0.01, None, None),
            ("in", 0.05, tw(0.2, -0.4), tw(0.2, -0.4)),
            ("in", 0.10, tw(0.2, -0.4), tw(0.2, -0.4)),
        ],
    ),
    "one zero when input stops for the watchdog time": (
        {},
        [
            ("in", 0.0, tw(0.3), tw(0.3)),
            ("tick", 0.49, None, None),
            ("tick", 0.5, None, ZERO),
            ("tick", 0.6, None, None),
            ("tick", 60.0, None, None),
        ],
    ),
    "another zero only after input resumes and stops again": (
        {},
        [
            ("in", 0.0, tw(0.3), tw(0.3)),
            ("tick", 0.5, None, ZERO),
            ("tick", 2.0, None, None),
            ("in", 3.0, tw(-0.1), tw(-0.1)),
            ("in", 3.4, tw(-0.1), tw(-0.1)),
            ("tick", 3.8, None, None),
            ("tick", 3.9, None, ZERO),
            ("tick", 9.0, None, None),
        ],
    ),
    "an upstream zero resets nothing: the watchdog still fires once": (
        {},
        [
            ("in", 0.0, ZERO, ZERO),
            ("tick", 0.5, None, ZERO),
            ("tick", 1.0, None, None),
        ],
    ),
    "nothing at all before the first input": (
        {},
        [("tick", 0.0, None, None), ("tick", 0.5, None, None), ("tick", 100.0, None, None)],
    ),
    "rate limit holds the latest and sends it when due": (
        {"max_rate": 10.0},
        [
            ("in", 0.00, tw(0.1), tw(0.1)),
            ("in", 0.03, tw(0.2), None),
            ("in", 0.06, tw(0.3), None),
            ("tick", 0.09, None, None),
            ("tick", 0.10, None, tw(0.3)),
            ("tick", 0.15, None, None),
            ("in", 0.20, tw(0.4), tw(0.4)),
        ],
    ),
    "a zero is never held by the rate limit": (
        {"max_rate": 2.0},
        [
            ("in", 0.0, tw(0.3), tw(0.3)),
            ("in", 0.1, tw(0.4), None),
            ("in", 0.2, ZERO, ZERO),
            ("tick", 0.6, None, None),  # the held 0.4 died with the zero
        ],
    ),
    "the watchdog drops a held twist": (
        {"max_rate": 1.0},
        [
            ("in", 0.0, tw(0.3), tw(0.3)),
            ("in", 0.2, tw(0.4), None),
            ("tick", 0.7, None, ZERO),
            ("tick", 1.0, None, None),
            ("tick", 5.0, None, None),
        ],
    ),
    "clamps each component": (
        {"max_linear": 0.5, "max_angular": 1.0},
        [
            ("in", 0.0, tw(2.0, -3.0, y=-0.7), tw(0.5, -1.0, y=-0.5)),
            ("in", 0.1, tw(-0.2, 0.9), tw(-0.2, 0.9)),
        ],
    ),
    "non-finite input becomes zero": (
        {},
        [
            ("in", 0.0, tw(0.3), tw(0.3)),
            ("in", 0.1, tw(math.nan, 0.2), ZERO),
            ("in", 0.2, tw(0.1, math.inf), ZERO),
            ("tick", 0.7, None, ZERO),
        ],
    ),
    "time going backwards counts as the latest time": (
        {},
        [
            ("in", 1.0, tw(0.3), tw(0.3)),
            ("tick", 0.2, None, None),
            ("in", 0.5, tw(0.2), tw(0.2)),  # taken as arriving at 1.0
            ("tick", 1.49, None, None),
            ("tick", 1.5, None, ZERO),
        ],
    ),
}


@pytest.mark.parametrize(("options", "steps"), list(TABLES.values()), ids=list(TABLES))
def test_guard_decisions(options: dict[str, Any], steps: list[Step]) -> None:
    guard = TwistGuard(GuardSpec(**options))
    for kind, t, given, expected in steps:
        out = guard.on_input(given, t) if kind == "in" and given is not None else guard.on_tick(t)
        assert out == expected, f"{kind} at t={t}"


def test_next_deadline_is_the_watchdog_or_the_held_twist() -> None:
    guard = TwistGuard(GuardSpec(watchdog=0.5, max_rate=4.0))
    assert guard.next_deadline() is None
    guard.on_input(tw(0.1), 1.0)
    assert guard.next_deadline() == 1.5
    guard.on_input(tw(0.2), 1.1)  # held until 1.25
    assert guard.next_deadline() == 1.25
    guard.on_tick(1.25)
    assert guard.next_deadline() == 1.6
    guard.on_tick(1.6)
    assert guard.next_deadline() is None


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"guard_watchdog": 0.0}, "--guard-watchdog: Input should be greater than 0"),
        ({"guard_watchdog": math.nan}, "--guard-watchdog: Input should be a finite number"),
        ({"guard_max_rate": -5.0}, "--guard-max-rate: Input should be greater than 0"),
        ({"guard_max_linear": math.inf}, "--guard-max-linear: Input should be a finite number"),
        ({"guard_output": "cmd-vel"}, "invalid ROS topic name"),
        ({"domain_id": 300}, "--domain-id: must be an integer 0..232, got 300"),
        ({"domain_id": True}, "--domain-id: must be an integer 0..232, got True"),
    ],
)
def test_bad_guard_options_are_refused_naming_the_flag(options: dict[str, Any], message: str) -> None:
    with pytest.raises(ConfigError, match=re.escape(message)):
        apply_flags(PipelineSpec(), "node guard", options)


@pytest.mark.parametrize(
    "fields",
    [
        {"guard_input": "cmd_vel"},
        {"guard_input": "/robot/cmd_vel", "guard_output": "cmd_vel", "robot_namespace": "/robot"},
    ],
)
def test_a_guard_that_would_hear_itself_is_a_config_error(fields: dict[str, Any]) -> None:
    with pytest.raises(ConfigError, match="same topic"):
        check_guard(PipelineSpec.of(**fields))


def test_guard_defaults_are_those_of_the_cli() -> None:
    assert GuardSpec() == GuardSpec(input="cmd_vel_in", output="cmd_vel", watchdog=0.5)


# --- The loop on DDS, in this process ------------------------------------------------------------


@pytest.mark.dds
def test_run_guard_relays_twist_stamped_with_its_header_and_ends_with_a_zero() -> None:
    namespace = f"/wigwag_test_{uuid.uuid4().hex[:8]}"
    spec = PipelineSpec.of(
        guard_input=f"{namespace}/in",
        guard_output=f"{namespace}/out",
        robot_stamped=True,
        guard_max_linear=0.5,
    )
    options = spec.guard
    stop = threading.Event()
    errors: list[BaseException] = []

    def run() -> None:
        try:
            run_guard(spec, should_stop=stop.is_set)
        except BaseException as err:  # reported below, not lost in the thread
            errors.append(err)

    with DdsTransport() as dds:
        out = dds.subscription(options.output, TwistStamped, qos=QosProfile(depth=100))
        into = dds.publisher(options.input, TwistStamped)
        guard = threading.Thread(target=run, daemon=True)
        guard.start()
        try:
            assert into.wait_for_subscribers(timeout=TIMEOUT) and out.wait_for_publishers(timeout=TIMEOUT)
            head = Header(stamp=time_from_seconds(12.5), frame_id="base_footprint")
            into.publish(TwistStamped(header=head, twist=tw(0.9, 0.1)))
            got: list[TwistStamped] = []
            deadline = time.monotonic() + TIMEOUT
            while not got or is_zero(got[-1].twist):  # the guard's first word is a zero
                assert time.monotonic() < deadline, f"nothing relayed: {got}"
                got += out.receive(timeout=0.1)
            *first, relayed = got
        finally:
            stop.set()
            guard.join(timeout=TIMEOUT)
        rest = out.receive(timeout=TIMEOUT)  # the final zero (and the watchdog's, if slow here)

    assert not errors and not guard.is_alive()
    assert first and all(is_zero(m.twist) for m in first)
    assert relayed == TwistStamped(header=head, twist=tw(0.5, 0.1))
    assert rest and all(is_zero(m.twist) for m in rest)
    last = rest[-1]
    assert last.header.frame_id == "base_footprint"
    assert abs(last.header.stamp.sec - time.time()) < 60  # ROS time: the system clock


@pytest.mark.dds
def test_a_starting_guard_sends_the_robot_a_zero_before_any_input() -> None:
    namespace = f"/wigwag_test_{uuid.uuid4().hex[:8]}"
    spec = PipelineSpec.of(guard_input=f"{namespace}/in", guard_output=f"{namespace}/out")
    options = spec.guard
    stop = threading.Event()
    with DdsTransport() as dds:
        out = dds.subscription(options.output, Twist, qos=QosProfile(depth=100))
        guard = threading.Thread(target=run_guard, args=(spec,), kwargs={"should_stop": stop.is_set})
        guard.start()
        try:
            first = out.take_one(timeout=TIMEOUT)  # no input was ever sent
            more = out.receive(timeout=0.3)
        finally:
            stop.set()
            guard.join(timeout=TIMEOUT)

    assert first == ZERO
    assert all(is_zero(m) for m in more)


# --- Three processes on loopback ---------------------------------------------------------------

# The upstream controller: Twists at 20 Hz into the guard's input until killed (or 30 s).
CONTROLLER = textwrap.dedent(
    """
    import sys, time

    from wigwag.ros.messages import Twist, Vector3
    from wigwag.ros.transport import DdsTransport

    topic = sys.argv[1]
    deadline = time.monotonic() + 30.0
    with DdsTransport() as dds:
        pub = dds.publisher(topic, Twist)
        if not pub.wait_for_subscribers(timeout=10.0):
            sys.exit(f"nobody subscribed to {topic} within 10 s")
        next_t = time.monotonic()
        while time.monotonic() < deadline:
            pub.publish(Twist(linear=Vector3(x=0.3), angular=Vector3(z=0.2)))
            next_t += 0.05
            time.sleep(max(0.0, next_t - time.monotonic()))
    """
)

# The guard as the CLI will run it; it gives up by itself after 30 s in case the test dies.
GUARD = textwrap.dedent(
    """
    import json, logging, os, sys, threading

    from wigwag.nodes.guard import guard_main
    from wigwag.spec import PipelineSpec

    logging.basicConfig(level=logging.INFO, stream=sys.stderr)
    timer = threading.Timer(30.0, lambda: os._exit(3))
    timer.daemon = True
    timer.start()
    sys.exit(guard_main(PipelineSpec.of(**json.loads(sys.argv[1]))))
    """
)


@pytest.fixture
def spawn() -> Iterator[Callable[..., subprocess.Popen[str]]]:
    """Start Python children; every one still running is killed at teardown."""
    children: list[subprocess.Popen[str]] = []

    def start(script: str, *args: str) -> subprocess.Popen[str]:
        proc = subprocess.Popen(
            [sys.executable, "-c", script, *args],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            env=dict(os.environ),
        )
        children.append(proc)
        return proc

    yield start
    for proc in children:
        if proc.poll() is None:
            proc.kill()
        proc.communicate(timeout=TIMEOUT)


def guard_chain(
    spawn: Callable[..., subprocess.Popen[str]], dds: DdsTransport
) -> tuple[subprocess.Popen[str], subprocess.Popen[str], Any]:
    """Start the guard and the controller; return them and the robot's cmd_vel once
    relayed Twists arrive."""
    namespace = f"/wigwag_test_{uuid.uuid4().hex[:8]}"
    options = {
        "guard_input": f"{namespace}/cmd_vel_in",
        "guard_output": f"{namespace}/cmd_vel",
        "guard_watchdog": WATCHDOG,
    }
    cmd_vel = dds.subscription(options["guard_output"], Twist, qos=QosProfile(depth=1000))
    guard = spawn(GUARD, json.dumps(options))
    assert cmd_vel.wait_for_publishers(timeout=TIMEOUT), "the guard never came up"
    controller = spawn(CONTROLLER, options["guard_input"])
    deadline = time.monotonic() + TIMEOUT
    relayed: list[Twist] = []
    while len(relayed) < 5:  # a quarter of a second of relayed commands
        assert time.monotonic() < deadline, "no relayed Twists"
        relayed += [m for m in cmd_vel.receive(timeout=0.1) if not is_zero(m)]
    assert relayed[-1] == tw(0.3, 0.2)
    return guard, controller, cmd_vel


def arrivals(cmd_vel: Any, duration: float) -> list[tuple[float, Twist]]:
    """Every Twist arriving within ``duration`` seconds, with its arrival time."""
    got: list[tuple[float, Twist]] = []
    end = time.monotonic() + duration
    while (left := end - time.monotonic()) > 0:
        messages = cmd_vel.receive(timeout=left)
        now = time.monotonic()
        got += [(now, m) for m in messages]
    return got


@pytest.mark.dds
@pytest.mark.subprocess
def test_killing_the_controller_makes_the_guard_send_one_zero_within_the_watchdog(
    spawn: Callable[..., subprocess.Popen[str]],
) -> None:
    with DdsTransport() as dds:
        guard, controller, cmd_vel = guard_chain(spawn, dds)
        cmd_vel.take()  # what came before the kill does not count

        controller.send_signal(signal.SIGKILL)
        killed = time.monotonic()
        got = arrivals(cmd_vel, WATCHDOG + 1.5)

        assert guard.poll() is None, "the guard died with the controller"
    zeros = [i for i, (_, m) in enumerate(got) if is_zero(m)]
    assert len(zeros) == 1, f"expected exactly one zero, got {[m for _, m in got]}"
    reaction = got[zeros[0]][0] - killed
    print(f"guard reaction after SIGKILL: {reaction * 1000:.0f} ms (watchdog {WATCHDOG * 1000:.0f} ms)")
    assert reaction < WATCHDOG + MARGIN
    assert reaction > WATCHDOG - 0.1  # the last command was sent at most 50 ms before the kill
    assert all(not is_zero(m) for _, m in got[: zeros[0]])
    assert got[zeros[0] + 1 :] == [], "a Twist came after the zero"
    assert controller.wait(timeout=TIMEOUT) == -signal.SIGKILL


@pytest.mark.dds
@pytest.mark.subprocess
@pytest.mark.parametrize(
    "sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT], ids=["SIGTERM", "SIGHUP", "SIGINT"]
)
def test_stopping_the_guard_sends_zero_and_exits_0(
    sig: signal.Signals, spawn: Callable[..., subprocess.Popen[str]]
) -> None:
    with DdsTransport() as dds:
        guard, _controller, cmd_vel = guard_chain(spawn, dds)
        cmd_vel.take()

        guard.send_signal(sig)
        stopped = time.monotonic()
        # Read while the guard exits: the zero's arrival is timed, not the process's exit
        # (Cyclone's teardown takes about 0.35 s of it).
        got = arrivals(cmd_vel, 1.0)
        assert guard.wait(timeout=TIMEOUT) == 0, guard.stderr.read() if guard.stderr else ""
        got += arrivals(cmd_vel, 0.2)

    assert got, "nothing came after the signal"
    assert is_zero(got[-1][1]), "the last Twist the guard sent was not a zero"
    first_zero = next(t for t, m in got if is_zero(m))
    assert first_zero - stopped < 0.5


# --- A launch whose guard is killed ---------------------------------------------------------

# ``launch``'s program for this test: the real guard (the CLI command), a controller that
# publishes Twists at 20 Hz on the robot's cmd_vel_in until SIGINT, and an estimator and a
# recognizer that have nothing to do. Each start leaves ``<stage>.<pid>`` in WIGWAG_TEST_PIDS.
STAND_INS = textwrap.dedent(
    """
    import os, pathlib, signal, sys, threading, time

    stage, flags = sys.argv[1], sys.argv[2:]
    pathlib.Path(os.environ["WIGWAG_TEST_PIDS"], f"{stage}.{os.getpid()}").touch()
    timer = threading.Timer(60.0, lambda: os._exit(3))  # in case the test dies
    timer.daemon = True
    timer.start()
    if stage == "guard":
        from wigwag.cli.nodes import standalone_app

        standalone_app(["guard", *flags])
    elif stage == "controller":
        from wigwag.ros.messages import Twist, Vector3
        from wigwag.ros.names import resolve_topic
        from wigwag.ros.transport import DdsTransport

        stop = threading.Event()
        signal.signal(signal.SIGINT, lambda *_: stop.set())
        signal.signal(signal.SIGTERM, lambda *_: stop.set())
        namespace = flags[flags.index("--robot-namespace") + 1]
        with DdsTransport() as dds:
            pub = dds.publisher(resolve_topic("cmd_vel_in", namespace=namespace), Twist)
            while not stop.wait(0.05):
                pub.publish(Twist(linear=Vector3(x=0.3), angular=Vector3(z=0.2)))
    """
)


def pid_of(directory: Path, stage: str, *, not_in: frozenset[int] = frozenset()) -> int:
    """The pid of the latest ``stage`` started (other than ``not_in``), waiting for it."""
    deadline = time.monotonic() + TIMEOUT
    while time.monotonic() < deadline:
        pids = {int(p.suffix[1:]) for p in directory.glob(f"{stage}.*")} - not_in
        if pids:
            return max(pids)
        time.sleep(0.02)
    raise AssertionError(f"no {stage} started")


@pytest.mark.dds
@pytest.mark.subprocess
def test_a_guard_killed_under_launch_is_replaced_and_its_replacement_stops_the_robot_first(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    monkeypatch.setenv("WIGWAG_TEST_PIDS", str(tmp_path))
    namespace = f"/wigwag_test_{uuid.uuid4().hex[:8]}"
    options = LAUNCH.replace(source="unused.mp4", robot_namespace=namespace, guard_watchdog=WATCHDOG)
    codes: list[int] = []
    with DdsTransport() as dds, caplog.at_level(logging.INFO, logger="wigwag.nodes.launch"):
        cmd_vel = dds.subscription(f"{namespace}/cmd_vel", Twist, qos=QosProfile(depth=1000))
        # Not the main thread: launch_main leaves signals alone and is stopped through its
        # controller, as when a stream ends.
        launch = threading.Thread(
            target=lambda: codes.append(launch_main(options, program=(sys.executable, "-c", STAND_INS)))
        )
        launch.start()
        try:
            before = arrivals_until(cmd_vel, lambda got: sum(not is_zero(m) for _, m in got) >= 5)
            first_guard = pid_of(tmp_path, "guard")
            old_writers = {writer(m) for _, m in before}

            os.kill(first_guard, signal.SIGKILL)
            killed = time.monotonic()
            # What the killed guard relayed may still be arriving; only a new writer counts.
            after = arrivals_until(cmd_vel, lambda got: any(writer(m) not in old_writers for _, m in got))
            new = [(t, m) for t, m in after if writer(m) not in old_writers]
            resumed = arrivals_until(cmd_vel, lambda got: sum(not is_zero(m) for _, m in got) >= 5)
        finally:
            with contextlib.suppress(ProcessLookupError):  # a launch that gave up has ended it
                os.kill(pid_of(tmp_path, "controller"), signal.SIGINT)
            launch.join(timeout=3 * TIMEOUT)

    assert not launch.is_alive() and codes == [0]
    second_guard = pid_of(tmp_path, "guard", not_in=frozenset({first_guard}))
    zero_at, first = new[0]
    relayed_at = next(t for t, m in [*new, *resumed] if not is_zero(m))
    assert is_zero(first), f"the new guard's first word was {first}, not a zero"
    print(
        f"SIGKILL to the respawned guard's zero: {(zero_at - killed) * 1000:.0f} ms; "
        f"to commands relayed again: {(relayed_at - killed) * 1000:.0f} ms"
    )
    assert zero_at - killed < RESPAWN_BOUND
    assert resumed[-1][1] == tw(0.3, 0.2)
    assert "the guard exited with code -9; starting it again in 0.2 s (1 of 5)" in caplog.text
    assert second_guard != first_guard


#: From SIGKILL to the new guard's zero: poll (0.1 s) + delay (0.2 s) + a Python start
#: and DDS discovery, on two cores shared with other work.
RESPAWN_BOUND = 8.0


def writer(message: Twist) -> int:
    """Which writer (which guard) sent ``message``."""
    return int(message.sample_info.publication_handle)  # type: ignore[attr-defined]


def arrivals_until(
    cmd_vel: Any, done: Callable[[list[tuple[float, Twist]]], bool]
) -> list[tuple[float, Twist]]:
    """Twists with their arrival times until ``done`` says enough (or TIMEOUT fails)."""
    got: list[tuple[float, Twist]] = []
    deadline = time.monotonic() + TIMEOUT
    while not done(got):
        assert time.monotonic() < deadline, f"not enough Twists: {got}"
        messages = cmd_vel.receive(timeout=0.05)
        now = time.monotonic()
        got += [(now, m) for m in messages]
    return got
