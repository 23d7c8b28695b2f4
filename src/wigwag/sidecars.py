"""What a run starts beside its pipeline: the guard between a ros2 robot's driver and its
``cmd_vel`` (in a process of its own), and the Foxglove live view."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import TYPE_CHECKING

from wigwag.robots.kinds import robot_capabilities
from wigwag.robots.options import check_robot_options, load_robot_options
from wigwag.spec import PipelineSpec

if TYPE_CHECKING:
    from wigwag.foxglove import FoxgloveView
    from wigwag.nodes.guard_process import GuardProcess

__all__ = ["foxglove_view", "guard_beside", "guard_options"]


def foxglove_view(spec: PipelineSpec, *, name: str = "wigwag") -> FoxgloveView | None:
    """The live view ``sinks.foxglove`` asks for (a tap serving Foxglove on
    ``sinks.foxglove_host``:``foxglove_port``), started now, or None. A port in use is a
    WigwagError naming ``--foxglove-port``. The caller closes it (a pipeline closes its
    taps at its end; close it yourself on a way out before the run)."""
    sinks = spec.sinks
    if not sinks.foxglove:
        return None
    # Imported here: the Foxglove SDK and the ROS messages only for runs that serve a view.
    from wigwag.foxglove import FoxgloveView

    return FoxgloveView(host=sinks.foxglove_host, port=sinks.foxglove_port, name=name)


def guard_options(spec: PipelineSpec) -> tuple[PipelineSpec, PipelineSpec | None]:
    """For a ros2 robot with ``robot.guard`` on (the default): the spec the run drives
    it with, whose Twists go to ``<cmd_vel>_in``, and the spec of the guard that relays
    them to the robot's ``cmd_vel`` (its guard section, and its namespace, TwistStamped or
    not, DDS domain and discovery, from the robot's options). The guard's watchdog is the
    run's frame watchdog (``controller.watchdog``; the guard's default when unset or off),
    and at least two intervals of the robot's ``rate_limit``, so that a rate-limited
    stream does not look silent. Otherwise ``spec`` itself and None."""
    robot = spec.robot
    if not robot_capabilities(robot.robot).speaks_ros or not robot.guard:
        return spec, None
    options = {} if robot.options_file is None else load_robot_options(robot.options_file, robot.robot)
    options |= check_robot_options(dict(robot.options), robot.robot) if robot.options else {}
    cmd_vel = str(options.get("cmd_vel_topic", "cmd_vel"))
    watchdog = spec.controller.watchdog or spec.guard.watchdog
    if options.get("rate_limit"):
        watchdog = max(watchdog, 2.0 / float(options["rate_limit"]))
    guard = PipelineSpec.of(
        guard_input=cmd_vel + "_in",
        guard_output=cmd_vel,
        guard_watchdog=watchdog,
        robot_stamped=bool(options.get("stamped", False)),
        robot_namespace=str(options.get("namespace", "/")),
        domain_id=options.get("domain_id"),
        discovery=options.get("discovery"),
        static_peers=tuple(options.get("static_peers", ())),
    )
    return spec.replace(options={**robot.options, "cmd_vel_topic": guard.guard.input}), guard


@contextlib.contextmanager
def guard_beside(spec: PipelineSpec) -> Iterator[tuple[PipelineSpec, GuardProcess | None]]:
    """The guard :func:`guard_options` asks for, started in its own process for the block
    (see :mod:`wigwag.nodes.guard_process`) and stopped after it, with the spec to build the
    pipeline from; ``(spec, None)`` when there is none."""
    driven, guarded = guard_options(spec)
    if guarded is None:
        yield spec, None
        return
    from wigwag.nodes.guard_process import GuardProcess

    with GuardProcess(guarded) as guard:
        yield driven, guard
