"""Value types that the options of several stages share, each checked in one place.

``Annotated`` types for pydantic models (the pipeline spec, the nodes', the guard's and the
robots' options): a DDS domain id, a ROS topic name and namespace, a rate in Hz, seconds.
Code that checks a value outside a model (an environment variable, a keyword argument)
calls the same check (:func:`check_domain_id`). Imports nothing of wigwag at load time, so
that every layer may use it; the ROS name rules are ``wigwag.ros.names``', imported when a
name is checked.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, BeforeValidator, Field

__all__ = [
    "MAX_DOMAIN_ID",
    "DomainId",
    "Hz",
    "NonNegativeSeconds",
    "Positive",
    "RosNamespace",
    "RosTopic",
    "Seconds",
    "check_domain_id",
]

#: The largest domain id whose RTPS ports (7400 + 250 * id + ...) still fit in 16 bits.
MAX_DOMAIN_ID = 232


def check_domain_id(value: object) -> int:
    """``value`` if it is a DDS domain id (an integer 0..232, not a bool); else ValueError
    saying the range."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_DOMAIN_ID:
        raise ValueError(f"must be an integer 0..{MAX_DOMAIN_ID}, got {value!r}")
    return value


def _check_topic(name: str) -> str:
    # Whether a name is valid does not depend on the (separately checked) namespace.
    _check_ros_name(name)
    return name


def _check_namespace(namespace: str) -> str:
    _check_ros_name("x", namespace=namespace)
    return namespace


def _check_ros_name(name: str, *, namespace: str = "/") -> None:
    """ValueError (what a pydantic validator raises) unless ``name`` in ``namespace`` is a
    valid ROS topic name; imported here so that loading a spec needs no ROS module."""
    from wigwag.errors import ConfigError
    from wigwag.ros.names import resolve_topic

    try:
        resolve_topic(name, namespace=namespace)
    except ConfigError as err:
        raise ValueError(str(err)) from None


#: A DDS domain id, 0..232 (validated before pydantic's int check, so a bool is refused).
DomainId = Annotated[int, BeforeValidator(check_domain_id)]
#: A ROS topic name, relative (``cmd_vel``) or absolute (``/robot1/cmd_vel``); not private.
RosTopic = Annotated[str, AfterValidator(_check_topic)]
#: A ROS namespace (``/``, ``/robot1``).
RosNamespace = Annotated[str, AfterValidator(_check_namespace)]
#: A positive finite number (a speed bound, a distance).
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
#: A positive finite number of seconds.
Seconds = Annotated[float, Field(gt=0, allow_inf_nan=False)]
#: Seconds where 0 means "none" or "off".
NonNegativeSeconds = Annotated[float, Field(ge=0, allow_inf_nan=False)]
#: A positive finite rate, per second.
Hz = Annotated[float, Field(gt=0, allow_inf_nan=False)]
