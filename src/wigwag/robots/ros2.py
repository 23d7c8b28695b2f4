"""The ROS 2 robot back end: commands on the robot's own topics, state from its odometry.

``Ros2Robot`` (registered as ``"ros2"``) speaks to any ROS 2 base on the same
``ROS_DOMAIN_ID``:

- ``Velocity`` → ``geometry_msgs/Twist`` on ``cmd_vel`` (``TwistStamped`` with
  ``stamped=True``), clamped to ``max_linear`` / ``max_angular`` and at most ``rate_limit``
  per second; ``Stop``, ``Cancel``, a zero or non-finite ``Velocity`` and ``close`` send one
  zero Twist at once, never delayed by the rate limit.
- ``NavigateTo`` → ``geometry_msgs/PoseStamped`` on ``goal_pose`` in ``map_frame`` (the
  topic Nav2's bt_navigator follows) and a Task; ``waypoint=`` names resolve through the
  ``waypoints`` option.
- ``Publish`` → any message type of :mod:`wigwag.ros.messages` on any topic.
- ``state`` ← ``nav_msgs/Odometry`` on ``odom``: pose and twist of the latest message.

Two links carry this (:mod:`wigwag.ros.link`), chosen once at start (``backend``): plain
DDS through Cyclone DDS (no ROS install; ``wigwag.ros.transport``), or rclpy with Nav2's
``navigate_to_pose`` action when a sourced ROS 2 is importable
(:mod:`wigwag.ros.rclpy_backend`). The options are declared in
:mod:`wigwag.robots.ros2_options`, the Tasks in :mod:`wigwag.robots.ros2_tasks`.

Over the DDS link a navigation's outcome is an approximation: the ``goal_pose`` topic
gives no result, so the Task SUCCEEDS when odometry comes within ``goal_tolerance`` (and
``yaw_tolerance``) of the goal, FAILS after ``goal_timeout`` seconds if one is set, and is
CANCELLED by ``Cancel``, ``Stop``, a ``Velocity`` or a new goal. Cancelling sends a zero
Twist but cannot cancel Nav2's own goal (that needs the action): Nav2's controller keeps
publishing until it arrives or fails. Where the operator must be able to stop Nav2
without rclpy, put a twist_mux before the base and use one of its ``locks`` (a
``std_msgs/Bool`` topic) to shut Nav2's input out. Odometry is compared with the
goal as if ``odom`` and ``map_frame`` coincided; where a localiser separates them, a
warning says so once.

Every time is the caller's frame time in seconds: it stamps the headers and drives the
rate limit, timeouts and tasks; nothing here reads the wall clock (DDS itself delivers
asynchronously: ``state`` reflects what has arrived by the last ``update``). ROS 2 nodes
read stamps as ROS time (the system clock, seconds since 1970), so a live pipeline should
pass such times; with recorded or synthetic times, a node that looks a stamp up in TF may
reject the message as too old.
"""

from __future__ import annotations

import logging
import math
import time
from typing import Any, ClassVar

from cyclonedds.idl import IdlStruct

from wigwag.errors import BackendError, ConfigError
from wigwag.robots.base import Capabilities, RobotState, navigation_goal, options_with, register_robot
from wigwag.robots.ros2_options import (
    Ros2Options,
    check_backend,
    check_domain,
    check_frames,
    check_publishers,
    check_waypoints,
    optional_positive,
    positive,
    resolved_topics,
)
from wigwag.robots.ros2_tasks import PendingPublish, Ros2NavigationTask, Ros2Task, message_from_data
from wigwag.ros.codec import (
    pose_stamped_from_navigate,
    time_from_seconds,
    twist_from_command,
    twist_stamped_from_command,
    yaw_from_quaternion,
)
from wigwag.ros.link import LinkTopics, RobotLink, TopicWriter, open_link, uses_rclpy
from wigwag.ros.messages import Odometry, Time, Twist, TwistStamped
from wigwag.ros.names import resolve_topic
from wigwag.ros.network import DiscoveryScope, check_discovery, discovery_scope, domain_id_from_env
from wigwag.types import Cancel, Command, NavigateTo, Publish, Stop, Task, TaskStatus, Velocity

__all__ = ["Ros2Robot"]

logger = logging.getLogger(__name__)

#: Slack when comparing caller times, so 1/rate steps of a frame clock are not missed.
_EPS = 1e-9


def _limit(value: float, bound: float) -> float:
    return max(-bound, min(bound, value))


@register_robot("ros2")
class Ros2Robot:
    """A ROS 2 robot on the network: see the module docstring for what goes where.

    Options (a :class:`~wigwag.robots.ros2_options.Ros2Options`, or its fields as keywords;
    a bad one raises BackendError naming it):

    - ``namespace``: ROS namespace of the robot's topics (``"/robot1"``); relative topic
      names below, and in Publish commands, resolve in it; absolute ones (``"/led"``) do not.
    - ``cmd_vel_topic``, ``goal_topic``, ``odom_topic``: the topics (``cmd_vel``,
      ``goal_pose``, ``odom``); ``stamped``: TwistStamped (header: caller time,
      ``base_frame``) instead of Twist on ``cmd_vel``.
    - ``map_frame`` (goals' frame, ``"map"``), ``base_frame`` (``"base_link"``).
    - ``max_linear`` (m/s), ``max_angular`` (rad/s): clamps on every Twist sent.
    - ``rate_limit``: at most this many Twists per second (None: every Velocity). A
      Velocity arriving sooner is held and the latest held one goes out when the interval
      has passed (at a later ``execute`` or ``update``), so the last command is never lost.
    - ``waypoints``: names → ``(x, y)`` or ``(x, y, yaw)`` in ``map_frame`` for
      ``NavigateTo(waypoint=...)``.
    - ``goal_tolerance`` (m), ``yaw_tolerance`` (rad): when odometry counts as arrived;
      ``goal_timeout`` (s, None: never): when a navigation not yet arrived FAILS.
    - ``publishers``: topics → type names to open at start, so that subscribers have
      discovered them before the first Publish (the warehouse automaton's ``/control_arm``).
    - ``publish_wait``: seconds a Publish on a topic nobody subscribes to yet waits (PENDING)
      for a subscriber; then it is written anyway and FAILS, saying nobody listened.
    - ``domain_id``: DDS domain (default ``ROS_DOMAIN_ID``, else 0).
    - ``discovery``: how far DDS discovery reaches, named as ROS 2's
      ``ROS_AUTOMATIC_DISCOVERY_RANGE``: ``"localhost"`` (this machine only), ``"subnet"``
      (multicast on the LAN), ``"off"`` or ``"system_default"`` (Cyclone's own
      configuration); ``static_peers``: addresses also to discover nodes on. Unset, they
      come from ``ROS_AUTOMATIC_DISCOVERY_RANGE`` and ``ROS_STATIC_PEERS``;
      ``ROS_LOCALHOST_ONLY=1`` overrides both either way, as in ROS 2 (see
      :mod:`wigwag.ros.network`). A bad value raises ConfigError. DDS link only: rclpy
      reads ROS 2's variables itself.
    - ``backend``: ``"dds"``, ``"rclpy"`` or ``"auto"`` (rclpy when importable).

    ``close(t)`` sends a zero Twist, cancels the navigation, fails Publishes still waiting,
    and releases the link; ``state`` then stays at the last odometry received (the base
    may still be braking: nothing is listening any more).
    """

    #: A real robot over ROS 2: it moves in wall-clock time, and a guard can stand before it.
    capabilities: ClassVar[Capabilities] = Capabilities(realtime=True, speaks_ros=True)
    #: Its options, with their meanings (read by :mod:`wigwag.robots.kinds`).
    options_type: ClassVar[type[Ros2Options]] = Ros2Options

    def __init__(self, options: Ros2Options | None = None, /, **overrides: Any) -> None:
        """Options as a :class:`Ros2Options`, or as its keywords (``Ros2Robot(stamped=True)``),
        which replace the given ones."""
        options = options_with(Ros2Options, options, overrides)
        self.name = "ros2"
        self.domain_id = domain_id_from_env() if options.domain_id is None else options.domain_id
        #: A real robot keeps moving between frames, so a stalled pipeline must stop it.
        self.realtime = True
        check_discovery("ros2 robot", options.discovery, options.static_peers)
        check_backend(options)
        domain_id = check_domain(options.domain_id)
        self.topics = resolved_topics(options)
        check_frames(options)
        self._store(options)
        opened = check_publishers(options.publishers, options.namespace, self.topics["cmd_vel_topic"])
        topics = LinkTopics(options.namespace, domain_id, options.goal_topic, options.odom_topic)
        self._link = self._open_link(options.backend, topics, self._discovery_scope(options))
        self.backend = self._link.kind
        try:
            self._cmd_vel = self._link.writer(options.cmd_vel_topic, TwistStamped if self.stamped else Twist)
            self._writers: dict[str, tuple[type[IdlStruct], TopicWriter]] = {}
            for topic, example in opened.items():
                self._writer(topic, type(example))
        except (BackendError, ConfigError) as err:
            self._link.close()
            raise BackendError(f"ros2 robot: {err}") from err
        self._start_state()
        logger.info(
            "ros2: %s link, cmd_vel %s (%s), goals %s, odometry %s",
            self.backend,
            self.topics["cmd_vel_topic"],
            "TwistStamped" if self.stamped else "Twist",
            self.topics["goal_topic"],
            self.topics["odom_topic"],
        )

    def _store(self, options: Ros2Options) -> None:
        """Keep the options the robot reads as it runs, checked."""
        self.max_linear = positive("max_linear", options.max_linear)
        self.max_angular = positive("max_angular", options.max_angular)
        self.rate_limit = optional_positive("rate_limit", options.rate_limit)
        self.goal_tolerance = positive("goal_tolerance", options.goal_tolerance)
        self.yaw_tolerance = positive("yaw_tolerance", options.yaw_tolerance)
        self.goal_timeout = optional_positive("goal_timeout", options.goal_timeout)
        self.publish_wait = positive("publish_wait", options.publish_wait)
        self.waypoints = check_waypoints(options.waypoints)
        self.namespace = options.namespace
        self.stamped = options.stamped
        self.map_frame = options.map_frame
        self.base_frame = options.base_frame

    @staticmethod
    def _discovery_scope(options: Ros2Options) -> DiscoveryScope | None:
        """How far the DDS link discovers; None leaves it to the environment."""
        if options.discovery is None and not options.static_peers:
            return None
        if uses_rclpy(options.backend):
            raise ConfigError(
                "ros2 robot: discovery and static_peers are for the dds backend; rclpy reads "
                "ROS_AUTOMATIC_DISCOVERY_RANGE and ROS_STATIC_PEERS itself"
            )
        return discovery_scope(range=options.discovery, static_peers=options.static_peers)

    def _start_state(self) -> None:
        self._t: float | None = None
        self._closed = False
        self._odometry: Odometry | None = None
        self._warned_frame = False
        self._nav: Ros2NavigationTask | None = None
        self._publishes: list[PendingPublish] = []
        self._pending: tuple[float, float] | None = None  # a Velocity held by the rate limit
        self._last_sent_t = -math.inf
        self._last_cmd_vel: Twist | TwistStamped | None = None
        self._moving = False  # whether the last Twist sent was not zero

    def describe(self) -> str:
        """For a run's summary: where the Twists go, on which DDS domain."""
        return f"ROS 2 robot: Twists on {self.topics['cmd_vel_topic']}, DDS domain {self.domain_id}"

    @staticmethod
    def _open_link(backend: str, topics: LinkTopics, discovery: DiscoveryScope | None) -> RobotLink:
        return open_link(backend, topics, discovery)  # a method, so tests can put a fake link in

    # --- What the pipeline sees ----------------------------------------------------------

    def cannot_execute(self, command: Command) -> str | None:
        """A NavigateTo by waypoint name needs the ``waypoints`` option; a Publish opens its
        topic when sent, so every other command is carried out."""
        if isinstance(command, NavigateTo) and command.waypoint is not None and not self.waypoints:
            return "it knows no waypoints to go to by name; set its waypoints option (--robot-options FILE)"
        return None

    @property
    def state(self) -> RobotState:
        """Pose and velocity of the latest odometry (the origin at rest before any); ``t``
        is the robot's clock, the latest time it was given (0.0 before any)."""
        t = 0.0 if self._t is None else self._t
        odom = self._odometry
        if odom is None:
            return RobotState(t=t, x=0.0, y=0.0, yaw=0.0, linear=0.0, angular=0.0)
        pose, twist = odom.pose.pose, odom.twist.twist
        return RobotState(
            t=t,
            x=pose.position.x,
            y=pose.position.y,
            yaw=yaw_from_quaternion(pose.orientation),
            linear=twist.linear.x,
            angular=twist.angular.z,
        )

    @property
    def odometry(self) -> Odometry | None:
        """The latest ``nav_msgs/Odometry`` received, or None."""
        return self._odometry

    @property
    def last_cmd_vel(self) -> Twist | TwistStamped | None:
        """The last message sent on ``cmd_vel``, or None."""
        return self._last_cmd_vel

    @property
    def navigation(self) -> Ros2NavigationTask | None:
        """The active navigation, or None."""
        return self._nav

    @property
    def closed(self) -> bool:
        return self._closed

    def wait_for_connection(self, *, timeout: float, odometry: bool = True) -> bool:
        """Block until something subscribes to ``cmd_vel`` (and, with ``odometry``, publishes
        ``odom``), or ``timeout`` wall-clock seconds pass; True when connected. For start-up
        and tests, not for the frame loop."""
        deadline = time.monotonic() + timeout
        while not self._closed:
            self._link.poll()
            if self._cmd_vel.subscriber_count > 0 and (
                not odometry or self._link.odometry_publisher_count > 0
            ):
                return True
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.005)
        return False

    # --- Robot protocol ------------------------------------------------------------------

    def execute(self, command: Command, t: float) -> Task | None:
        """Advance to ``t`` and act on ``command``. Returns a Task for NavigateTo and
        Publish, None otherwise; None, and nothing sent, once the robot is closed."""
        if not math.isfinite(t):
            logger.warning("ros2: %r arrived with non-finite time %r; stopping instead", command, t)
            if not self._closed:
                self._end_navigation(TaskStatus.CANCELLED, "stopped: a command came with a non-finite time")
                self._send_zero(self._now())
            return None
        # A held Velocity goes out first only when this command leaves motion alone.
        self._advance(t, flush=isinstance(command, Publish))
        if self._closed:
            logger.warning("ros2: robot is closed; ignoring %r at t=%.3f", command, t)
            return None
        now = self._now()
        if isinstance(command, Velocity):
            self._end_navigation(TaskStatus.CANCELLED, "pre-empted by a Velocity command")
            self._velocity(command, now)
        elif isinstance(command, Stop):
            self._end_navigation(TaskStatus.CANCELLED, "stopped")
            self._send_zero(now)
        elif isinstance(command, Cancel):
            if self._nav is None:
                logger.info("ros2: no navigation to cancel at t=%.3f", now)
            self._end_navigation(TaskStatus.CANCELLED, "cancelled")
            self._send_zero(now)
        elif isinstance(command, NavigateTo):
            return self._navigate(command, now)
        elif isinstance(command, Publish):
            return self._publish(command, now)
        return None

    def update(self, t: float) -> None:
        """Move the clock to ``t`` (earlier or non-finite times are ignored), take the
        odometry that has arrived, send a Velocity the rate limit held if it is due, and
        settle navigations and Publishes."""
        self._advance(t, flush=True)

    def _advance(self, t: float, *, flush: bool) -> None:
        if not math.isfinite(t):
            logger.warning("ros2: ignoring update to non-finite time %r", t)
            return
        if self._t is None or t > self._t:
            self._t = t
        if self._closed:
            return
        now = self._now()
        self._link.poll()
        messages = self._link.take_odometry()
        if messages:
            self._odometry = messages[-1]
        if flush and self._pending is not None and self._due(now):
            linear, angular = self._pending
            self._send(linear, angular, now)
        self._judge_navigation(now)
        self._settle_publishes(now)

    def close(self, t: float) -> None:
        """Send a zero Twist, cancel the navigation, fail waiting Publishes and release
        the link; later commands are ignored. Idempotent."""
        if self._closed:
            return
        self.update(t)
        now = self._now()
        self._end_navigation(TaskStatus.CANCELLED, "the robot was closed")
        for pending in self._publishes:
            pending.task._finish(
                TaskStatus.FAILED, f"the robot was closed before anyone subscribed to {pending.topic}"
            )
        self._publishes.clear()
        try:
            self._send_zero(now)
        finally:
            self._closed = True
            self._link.close()

    # --- Velocity ------------------------------------------------------------------------

    def _now(self) -> float:
        return 0.0 if self._t is None else self._t

    def _due(self, now: float) -> bool:
        return self.rate_limit is None or now - self._last_sent_t >= 1.0 / self.rate_limit - _EPS

    def _velocity(self, command: Velocity, now: float) -> None:
        if not (math.isfinite(command.linear) and math.isfinite(command.angular)):
            logger.warning("ros2: non-finite %r at t=%.3f; sending zero instead", command, now)
            self._send_zero(now)
            return
        linear, angular = _limit(command.linear, self.max_linear), _limit(command.angular, self.max_angular)
        if linear == 0 and angular == 0:
            self._send_zero(now)
        elif self._due(now):
            self._send(linear, angular, now)
        else:
            self._pending = (linear, angular)

    def _send_zero(self, now: float) -> None:
        self._send(0.0, 0.0, now)

    def _send(self, linear: float, angular: float, now: float) -> None:
        command = Velocity(linear=float(linear), angular=float(angular))
        message: Twist | TwistStamped = (
            twist_stamped_from_command(command, _stamp(now), frame_id=self.base_frame)
            if self.stamped
            else twist_from_command(command)
        )
        self._pending = None
        self._cmd_vel.publish(message)
        self._last_sent_t = now
        self._last_cmd_vel = message
        self._moving = linear != 0 or angular != 0

    # --- Navigation ----------------------------------------------------------------------

    def _navigate(self, command: NavigateTo, now: float) -> Ros2NavigationTask:
        self._end_navigation(TaskStatus.CANCELLED, "replaced by a new goal")
        self._pending = None
        if self._moving:
            self._send_zero(now)  # the operator's last Velocity must not outlive the goal
        (x, y, yaw), problem = navigation_goal(
            command, self.waypoints, no_waypoints="none (set the waypoints option)"
        )
        if problem:
            task = Ros2NavigationTask((x, y, yaw), command.waypoint, now)
            task._finish(TaskStatus.FAILED, problem)
            return task
        goal = pose_stamped_from_navigate(NavigateTo(x=x, y=y, yaw=yaw), 0.0, frame_id=self.map_frame)
        goal.header.stamp = _stamp(now)
        handle = self._link.navigate(goal)
        task = Ros2NavigationTask((x, y, yaw), command.waypoint, now, handle, self._navigation_cancelled)
        self._nav = task
        logger.info("ros2: goal %s sent on %s at t=%.3f", task.target, self.topics["goal_topic"], now)
        self._judge_navigation(now)
        return task

    def _navigation_cancelled(self, task: Ros2NavigationTask) -> None:
        """A caller cancelled the task itself (``task.cancel()``): stop the base."""
        if task is self._nav:
            self._nav = None
            if not self._closed:
                self._send_zero(self._now())

    def _end_navigation(self, status: TaskStatus, reason: str) -> None:
        task, self._nav = self._nav, None
        if task is not None and not task.done:
            task._finish(status, reason)
            if task.handle is not None:
                task.handle.cancel()

    def _judge_navigation(self, now: float) -> None:
        task = self._nav
        if task is None:
            return
        if task.done:  # cancelled through the handle between updates
            self._nav = None
            return
        task._feedback["navigation_time"] = now - task.started
        result = task.handle.result if task.handle is not None else None
        if result is not None:
            task._feedback["judged_by"] = "action"
            self._nav = None
            task._finish(*result)
            return
        odom = self._odometry
        if odom is not None:
            if odom.header.frame_id and odom.header.frame_id != self.map_frame and not self._warned_frame:
                self._warned_frame = True
                logger.warning(
                    "ros2: judging arrival at goals in %r by odometry in %r, as if the frames coincided",
                    self.map_frame,
                    odom.header.frame_id,
                )
            pose = odom.pose.pose
            x, y, yaw = task.goal
            distance = math.hypot(pose.position.x - x, pose.position.y - y)
            task._feedback["distance_remaining"] = distance
            heading_ok = yaw is None or (
                abs(math.remainder(yaw_from_quaternion(pose.orientation) - yaw, math.tau))
                <= self.yaw_tolerance
            )
            if distance <= self.goal_tolerance and heading_ok:
                self._nav = None
                task._finish(TaskStatus.SUCCEEDED)
                logger.info("ros2: arrived at %s (odometry %.2f m from the goal)", task.target, distance)
                return
        if self.goal_timeout is not None and now - task.started >= self.goal_timeout - _EPS:
            self._end_navigation(
                TaskStatus.FAILED, f"not at the goal {self.goal_timeout:g} s after it was sent"
            )

    # --- Publish -------------------------------------------------------------------------

    def _writer(self, topic: str, msg_type: type[IdlStruct]) -> TopicWriter:
        name = resolve_topic(topic, namespace=self.namespace)
        known = self._writers.get(name)
        if known is not None:
            if known[0] is not msg_type:
                raise BackendError(f"{name} already carries {known[0].__idl_typename__}")
            return known[1]
        writer = self._link.writer(topic, msg_type)
        self._writers[name] = (msg_type, writer)
        return writer

    def _publish(self, command: Publish, now: float) -> Ros2Task:
        task = Ros2Task(f"publish on {command.topic}")
        try:
            name = resolve_topic(command.topic, namespace=self.namespace)
            if name == self.topics["cmd_vel_topic"]:
                raise ValueError(
                    f"{name} is the robot's cmd_vel: send Velocity, which is clamped and rate limited"
                )
            message = message_from_data(command.type, command.data)
            writer = self._writer(command.topic, type(message))
        except (ConfigError, BackendError, ValueError) as err:
            task._finish(TaskStatus.FAILED, str(err))
            return task
        pending = PendingPublish(task, writer, name, message, now)
        if writer.subscriber_count > 0:
            self._write(pending)
        else:
            self._publishes.append(pending)
        return task

    def _write(self, pending: PendingPublish) -> None:
        try:
            pending.writer.publish(pending.message)
        except BackendError as err:
            pending.task._finish(TaskStatus.FAILED, str(err))
            return
        if pending.writer.subscriber_count > 0:
            pending.task._finish(TaskStatus.SUCCEEDED)
        else:
            pending.task._finish(
                TaskStatus.FAILED,
                f"nobody subscribed to {pending.topic} within {self.publish_wait:g} s; written anyway",
            )

    def _settle_publishes(self, now: float) -> None:
        waiting: list[PendingPublish] = []
        for pending in self._publishes:
            if pending.task.done:
                continue  # cancelled by the caller
            if pending.writer.subscriber_count > 0 or now - pending.since >= self.publish_wait - _EPS:
                self._write(pending)
            else:
                waiting.append(pending)
        self._publishes = waiting


def _stamp(t: float) -> Time:
    try:
        return time_from_seconds(t)
    except ValueError:
        logger.warning("ros2: time %r does not fit a ROS stamp; sending 0", t)
        return Time()
