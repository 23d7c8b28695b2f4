"""Which DDS domain and network wigwag's ROS 2 traffic uses (plain Python, no DDS import).

The domain is ROS 2's: ``ROS_DOMAIN_ID``, default 0. Cyclone DDS reads its configuration
from ``CYCLONEDDS_URI`` (an XML string or a file URL) when the first participant of a
process is created; ``loopback_config()`` gives one that keeps every packet on ``lo``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

from wigwag.errors import ConfigError

__all__ = ["DOMAIN_ID_ENV", "MAX_DOMAIN_ID", "domain_id_from_env", "loopback_config"]

DOMAIN_ID_ENV = "ROS_DOMAIN_ID"

#: The largest domain id whose RTPS ports (7400 + 250 * id + ...) still fit in 16 bits.
MAX_DOMAIN_ID = 232


def domain_id_from_env(environ: Mapping[str, str] | None = None) -> int:
    """The ROS 2 domain id from ``ROS_DOMAIN_ID`` (``os.environ`` unless given); 0 when it is
    unset or empty, as in ROS 2. Anything but an integer 0..232 raises ConfigError."""
    env = os.environ if environ is None else environ
    raw = env.get(DOMAIN_ID_ENV, "").strip()
    if not raw:
        return 0
    try:
        domain_id = int(raw)
    except ValueError:
        raise ConfigError(
            f"{DOMAIN_ID_ENV}={raw!r} is not an integer domain id (0..{MAX_DOMAIN_ID})"
        ) from None
    if not 0 <= domain_id <= MAX_DOMAIN_ID:
        raise ConfigError(f"{DOMAIN_ID_ENV}={domain_id} is outside 0..{MAX_DOMAIN_ID}")
    return domain_id


def loopback_config(*, max_participants: int = 20) -> str:
    """A Cyclone DDS configuration (for ``CYCLONEDDS_URI``) that stays on this machine.

    Only the ``lo`` interface, no multicast, and unicast discovery of peers at 127.0.0.1:
    each process takes a free participant index (up to ``max_participants`` processes on
    one domain) and probes the others' discovery ports on localhost. Used by tests and
    examples so that nothing leaves the machine.
    """
    if not 1 <= max_participants <= 120:
        raise ValueError(f"max_participants must be 1..120, got {max_participants}")
    return (
        '<CycloneDDS><Domain Id="any">'
        "<General>"
        '<Interfaces><NetworkInterface name="lo"/></Interfaces>'
        "<AllowMulticast>false</AllowMulticast>"
        "</General>"
        "<Discovery>"
        "<ParticipantIndex>auto</ParticipantIndex>"
        f"<MaxAutoParticipantIndex>{max_participants - 1}</MaxAutoParticipantIndex>"
        '<Peers><Peer Address="127.0.0.1"/></Peers>'
        "</Discovery>"
        "</Domain></CycloneDDS>"
    )
