"""The guard node: a relay between whatever commands the robot and its ``cmd_vel``.

Like twist_mux's timeout, it subscribes an input topic (``cmd_vel_in``), relays each
Twist (or TwistStamped) to the output (``cmd_vel``), optionally clamped and at most
``max_rate`` per second, and when the input has been silent for ``watchdog`` seconds
(0.5 by default) it publishes exactly one zero Twist; the next zero comes only after input
has resumed and stopped again. A controller that crashes, hangs or is killed with
SIGKILL therefore cannot leave the robot driving on its last command.

- Decisions are made by :class:`TwistGuard`, a pure class whose every method takes the
  time: table-testable without DDS.
- :func:`run_guard` is the loop on DDS; it reads a monotonic clock (the process boundary
  is where time enters), measures silence by when messages arrive, not by their stamps
  (an upstream clock may differ), publishes a zero Twist as soon as it starts and
  whenever it ends.
- :func:`guard_main` is what ``wigwag node guard --guard-input cmd_vel_in --guard-output
  cmd_vel --guard-watchdog 0.5`` calls: SIGTERM, SIGHUP and SIGINT make it publish a zero
  Twist and return 0.

The guard's options are one model, the pipeline spec's ``guard`` section
(:class:`~wigwag.spec_sections.GuardSpec`), read with the spec's robot (namespace,
TwistStamped or not) and nodes (DDS domain and discovery) sections, as every node reads
the spec.

**A guard that starts says stop first.** It cannot know what the base is doing: it may
be replacing a guard that was killed mid-command, whose last Twist the base still obeys.
So its first message is a zero Twist, sent to every ``cmd_vel`` reader that matches
before the first input arrives (a new writer reaches only readers already matched, and
matching takes a moment). ``wigwag launch`` starts a guard that dies again (see
:func:`wigwag.nodes.launch.launch_main`), so a killed guard leaves the base on its last
command only while a new one starts (1 to 2 s measured on a loaded two-core machine),
unless the base's own timeout stops it sooner.

**When the guard dies for good** (SIGKILL outside a launch, the launch killed too, power
loss, a crashed machine), nothing publishes a zero: ``cmd_vel`` simply goes quiet, with
the last relayed command the base's latest. The base's own command timeout is then the
last line of defence and must be configured on every real base: ros2_control's
diff_drive_controller ``cmd_vel_timeout`` (0.5 s by default), twist_mux's per-input
``timeout``, a base driver's watchdog, or the simulator's ``command_timeout``. SIGTERM,
SIGHUP and SIGINT are handled (one zero, exit 0).

Importing this module needs the ``cyclonedds`` package.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable

from wigwag.errors import BackendError, ConfigError
from wigwag.ros.codec import time_from_seconds
from wigwag.ros.messages import Header, Twist, TwistStamped, Vector3
from wigwag.ros.names import resolve_topic
from wigwag.ros.network import discovery_scope
from wigwag.ros.qos import COMMANDS
from wigwag.ros.transport import DdsTransport, Publisher, Subscription
from wigwag.shutdown import stop_requested
from wigwag.spec import PipelineSpec
from wigwag.spec_sections import GuardSpec

__all__ = ["TwistGuard", "check_guard", "guard_main", "is_zero", "run_guard"]

logger = logging.getLogger(__name__)

#: Slack when comparing times, so a deadline computed from the same floats is not missed.
_EPS = 1e-9
#: Longest the loop blocks in DDS, so a stop request is seen promptly.
_MAX_WAIT_S = 0.05


def _components(twist: Twist) -> tuple[float, ...]:
    """The six numbers of ``twist``: linear x, y, z, then angular x, y, z."""
    return (
        twist.linear.x,
        twist.linear.y,
        twist.linear.z,
        twist.angular.x,
        twist.angular.y,
        twist.angular.z,
    )


def is_zero(twist: Twist) -> bool:
    """Whether every component of ``twist`` is zero."""
    return all(v == 0 for v in _components(twist))


def _clamp(vector: Vector3, bound: float | None) -> Vector3:
    if bound is None:
        return Vector3(x=vector.x, y=vector.y, z=vector.z)
    return Vector3(*(max(-bound, min(bound, v)) for v in (vector.x, vector.y, vector.z)))


class TwistGuard:
    """The guard's decisions, by the spec's guard section (``options``, validated there);
    each method gets the time in seconds and returns the Twist to publish now, or None.

    - ``on_input(twist, t)``: a message arrived. It comes back clamped (each component of
      ``linear`` to ±``max_linear``, of ``angular`` to ±``max_angular``); a non-finite one
      comes back as zero. A zero Twist is relayed at once; any other waits while the
      previous publication is less than ``1 / max_rate`` seconds old (the latest waiting
      one goes out at the first ``on_tick`` after that).
    - ``on_tick(t)``: time passed. Returns the zero Twist once ``watchdog`` seconds after
      the last input (once per silence), or a held Twist that is now due.
    - ``next_deadline()``: when ``on_tick`` next has something to decide (None: nothing
      until the next input), so a loop can sleep until then.

    Time that goes backwards is treated as the latest time seen.
    """

    def __init__(self, options: GuardSpec | None = None) -> None:
        options = options or GuardSpec()
        self.watchdog = options.watchdog
        self.max_rate = options.max_rate
        self.max_linear = options.max_linear
        self.max_angular = options.max_angular
        self._now = -math.inf
        self._last_input = -math.inf
        self._armed = False  # input came since the last watchdog zero
        self._last_published = -math.inf
        self._held: Twist | None = None

    @property
    def armed(self) -> bool:
        """Whether input has arrived since the last watchdog zero (so one is still due)."""
        return self._armed

    def _clock(self, t: float) -> float:
        if t > self._now:
            self._now = t
        return self._now

    def _rate_allows(self, t: float) -> bool:
        return self.max_rate is None or t - self._last_published >= 1.0 / self.max_rate - _EPS

    def _emit(self, twist: Twist, t: float) -> Twist:
        self._held = None
        self._last_published = t
        return twist

    def on_input(self, twist: Twist, t: float) -> Twist | None:
        t = self._clock(t)
        self._last_input = t
        if not self._armed:
            logger.info("guard: input at t=%.3f", t)
        self._armed = True
        if not all(math.isfinite(v) for v in _components(twist)):
            logger.warning("guard: non-finite Twist at t=%.3f; relaying zero instead", t)
            return self._emit(Twist(), t)
        safe = Twist(
            linear=_clamp(twist.linear, self.max_linear), angular=_clamp(twist.angular, self.max_angular)
        )
        if is_zero(safe) or self._rate_allows(t):
            return self._emit(safe, t)
        self._held = safe
        return None

    def on_tick(self, t: float) -> Twist | None:
        t = self._clock(t)
        if self._armed and t - self._last_input >= self.watchdog - _EPS:
            self._armed = False
            logger.warning("guard: no input for %.3f s (t=%.3f); sending zero", t - self._last_input, t)
            return self._emit(Twist(), t)
        if self._held is not None and self._rate_allows(t):
            return self._emit(self._held, t)
        return None

    def next_deadline(self) -> float | None:
        deadlines = []
        if self._armed:
            deadlines.append(self._last_input + self.watchdog)
        if self._held is not None and self.max_rate is not None:
            deadlines.append(self._last_published + 1.0 / self.max_rate)
        return min(deadlines) if deadlines else None


def check_guard(spec: PipelineSpec) -> None:
    """Raise ConfigError unless the guard of ``spec`` relays between two topics: its
    input and output, resolved in the robot's namespace, must differ."""
    namespace = spec.robot.namespace
    inp = resolve_topic(spec.guard.input, namespace=namespace)
    out = resolve_topic(spec.guard.output, namespace=namespace)
    if inp == out:
        raise ConfigError(f"guard: input and output are the same topic {inp}; the guard would hear itself")


def run_guard(
    spec: PipelineSpec,
    *,
    should_stop: Callable[[], bool],
    clock: Callable[[], float] = time.monotonic,
) -> None:
    """Relay ``spec.guard.input`` to its ``output`` (in the robot's namespace, TwistStamped
    when the robot's are, on the nodes' DDS domain and discovery) through a
    :class:`TwistGuard` until ``should_stop()`` is true (checked at least every 50 ms),
    then publish a zero Twist. The zero goes out however the loop ends, an exception
    included. Raises ConfigError for topics :func:`check_guard` refuses, BackendError when
    DDS fails."""
    check_guard(spec)
    guard = TwistGuard(spec.guard)
    msg_type: type[Twist] | type[TwistStamped] = TwistStamped if spec.robot.stamped else Twist
    nodes = spec.nodes
    scope = discovery_scope(range=nodes.discovery, static_peers=nodes.static_peers)
    with DdsTransport(domain_id=nodes.domain_id, namespace=spec.robot.namespace, discovery=scope) as dds:
        _relay(guard, dds, spec.guard, msg_type, should_stop, clock)


class _Output:
    """The guard's cmd_vel: plain Twists, or TwistStamped with the last input's header."""

    def __init__(self, pub: Publisher[Twist | TwistStamped], *, stamped: bool) -> None:
        self.pub = pub
        self.stamped = stamped
        self.last_header = Header()

    def publish(self, twist: Twist) -> None:
        if not self.stamped:
            self.pub.publish(twist)
            return
        # A relayed command keeps its sender's header (a held one is the latest input, so
        # that header is its own); a zero, the watchdog's or the last one, is stamped now
        # in ROS time, which is the system clock.
        head = self.last_header
        if is_zero(twist):
            head = Header(stamp=time_from_seconds(time.time()), frame_id=self.last_header.frame_id)
        self.pub.publish(TwistStamped(header=head, twist=twist))


def _relay(
    guard: TwistGuard,
    dds: DdsTransport,
    options: GuardSpec,
    msg_type: type[Twist] | type[TwistStamped],
    should_stop: Callable[[], bool],
    clock: Callable[[], float],
) -> None:
    sub: Subscription[Twist | TwistStamped] = dds.subscription(options.input, msg_type, qos=COMMANDS)
    pub: Publisher[Twist | TwistStamped] = dds.publisher(options.output, msg_type, qos=COMMANDS)
    output = _Output(pub, stamped=msg_type is TwistStamped)
    publish = output.publish
    logger.info(
        "guard: %s -> %s, watchdog %.3f s, rate %s",
        sub.topic,
        pub.topic,
        guard.watchdog,
        guard.max_rate or "any",
    )
    # A starting guard may be the replacement of one killed mid-command, whose last Twist
    # the base still obeys; it knows nothing of the base, so it stops it. A writer reaches
    # only readers matched when it writes, and matching takes a moment, so the zero is
    # sent again to each cmd_vel reader that matches before the first input.
    publish(Twist())
    readers = pub.subscriber_count
    heard = False
    try:
        while not should_stop():
            if not heard and (matched := pub.subscriber_count) != readers:
                if matched > readers:
                    publish(Twist())
                    logger.info("guard: zero Twist on %s for %d new reader(s)", pub.topic, matched - readers)
                readers = matched
            deadline = guard.next_deadline()
            wait = _MAX_WAIT_S if deadline is None else min(_MAX_WAIT_S, max(0.0, deadline - clock()))
            if wait > 0:
                sub.wait(timeout=wait)
            for message in sub.take():
                heard = True
                if isinstance(message, TwistStamped):
                    output.last_header, twist = message.header, message.twist
                else:
                    twist = message
                out = guard.on_input(twist, clock())
                if out is not None:
                    publish(out)
            out = guard.on_tick(clock())
            if out is not None:
                publish(out)
    finally:
        publish(Twist())
        logger.info("guard: stopped; sent zero on %s", pub.topic)


def guard_main(spec: PipelineSpec) -> int:
    """Run the guard until SIGTERM, SIGHUP or SIGINT, then publish a zero Twist and return 0.

    Returns 1 when DDS fails (logged). Signal handlers are installed only when called from
    the main thread, and the previous ones are restored on return."""
    with stop_requested("guard") as stop:
        try:
            run_guard(spec, should_stop=lambda: stop.requested)
        except BackendError as err:
            logger.error("guard: %s", err)
            return 1
    return 0
