"""What is particular to each node in the pipeline spec: the checks that depend on which
node reads the spec (``check_estimator`` and the others, run at the start of each node's
main function and by ``launch`` before it starts anything; the guard's is
:func:`wigwag.nodes.guard.check_guard`).

Every other option is a field of :class:`~wigwag.spec.PipelineSpec`, validated there; the
nodes read the spec itself. A failed check raises ConfigError naming the node.
"""

from __future__ import annotations

from wigwag.errors import ConfigError
from wigwag.robots.kinds import robot_capabilities
from wigwag.spec import PipelineSpec

__all__ = [
    "NODES",
    "check_controller",
    "check_estimator",
    "check_recognizer",
]

#: The stages, in pipeline order; ``wait_for`` names come from here.
NODES = ("estimator", "recognizer", "controller")


def check_estimator(spec: PipelineSpec) -> None:
    """Raise ConfigError unless ``spec`` names a source and waits only for nodes downstream
    of the estimator."""
    if spec.source.source is None:
        raise ConfigError("estimator: --source is required (or source.source in --config)")
    _check_wait_for("estimator", spec)


def check_recognizer(spec: PipelineSpec) -> None:
    """Raise ConfigError unless ``spec`` waits only for nodes downstream of the recognizer."""
    _check_wait_for("recognizer", spec)


def check_controller(spec: PipelineSpec) -> None:
    """Raise ConfigError unless the world is given only to a robot that drives in one (the
    simulator). (``wait_for`` is not the controller's: it ignores it.)"""
    robot = spec.robot
    if robot.world is not None and not robot_capabilities(robot.robot).has_world:
        raise ConfigError(f"controller: world is a simulator map; robot {robot.robot!r} has none")


def _check_wait_for(node: str, spec: PipelineSpec) -> None:
    downstream = NODES[NODES.index(node) + 1 :]
    for name in spec.nodes.wait_for:
        if name not in downstream:
            known = ", ".join(downstream) or "none"
            raise ConfigError(f"{node}: cannot wait for {name!r}; the nodes after it are: {known}")
