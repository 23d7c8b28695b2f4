"""Which DDS domain and network wigwag's ROS 2 traffic uses (plain Python, no DDS import).

The domain is ROS 2's: ``ROS_DOMAIN_ID``, default 0. How far discovery reaches is ROS 2's
too, read as rcl and rmw_cyclonedds_cpp (Jazzy and later) read it:

- ``ROS_AUTOMATIC_DISCOVERY_RANGE``: ``SUBNET`` (unset or empty: the default; multicast
  discovery on the LAN), ``LOCALHOST`` (this machine only, plus any static peers), ``OFF``
  (no discovery, not even on this machine) or ``SYSTEM_DEFAULT`` (Cyclone's own
  configuration, untouched). Any other value is taken as ``LOCALHOST``, with a warning.
- ``ROS_STATIC_PEERS``: ``;``-separated addresses also to discover nodes on (ignored with
  ``OFF`` and ``SYSTEM_DEFAULT``).
- ``ROS_LOCALHOST_ONLY=1`` (Humble's variable, deprecated since Iron but still honoured):
  ``LOCALHOST`` whatever the other two say, static peers dropped.

:func:`discovery_scope` turns these (or explicit options, which replace the first two
variables as rcl's init options do) into a :class:`DiscoveryScope`; :func:`cyclone_config`
turns that into the Cyclone DDS configuration of the domain, in front of the user's own
``CYCLONEDDS_URI`` (so an explicit setting there wins, and peer lists add up), as
rmw_cyclonedds_cpp does. ``loopback_config()`` gives one that keeps every packet on ``lo``.
"""

from __future__ import annotations

import difflib
import logging
import os
import socket
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

from wigwag.errors import ConfigError
from wigwag.values import MAX_DOMAIN_ID, check_domain_id

__all__ = [
    "DISCOVERY_RANGES",
    "DISCOVERY_RANGE_ENV",
    "DOMAIN_ID_ENV",
    "LOCALHOST_ONLY_ENV",
    "STATIC_PEERS_ENV",
    "DiscoveryScope",
    "check_discovery",
    "cyclone_config",
    "discovery_scope",
    "domain_id_from_env",
    "lan_interface_up",
    "loopback_config",
]

logger = logging.getLogger(__name__)

DOMAIN_ID_ENV = "ROS_DOMAIN_ID"
DISCOVERY_RANGE_ENV = "ROS_AUTOMATIC_DISCOVERY_RANGE"
STATIC_PEERS_ENV = "ROS_STATIC_PEERS"
LOCALHOST_ONLY_ENV = "ROS_LOCALHOST_ONLY"

#: The values of ``ROS_AUTOMATIC_DISCOVERY_RANGE``, as wigwag's options spell them.
DISCOVERY_RANGES = ("subnet", "localhost", "off", "system_default")

#: rcl skips a static peer longer than this (its buffer is 256 bytes with the NUL).
MAX_STATIC_PEER_LENGTH = 255

#: rmw_cyclonedds_cpp's participant indices for unicast discovery (0..32): at most 33 DDS
#: processes per domain on one machine, each probing the others' ports.
_MAX_AUTO_PARTICIPANT_INDEX = 32


def domain_id_from_env(environ: Mapping[str, str] | None = None) -> int:
    """The ROS 2 domain id from ``ROS_DOMAIN_ID`` (``os.environ`` unless given); 0 when it is
    unset or empty, as in ROS 2. Anything but an integer 0..232 raises ConfigError."""
    env = os.environ if environ is None else environ
    raw = env.get(DOMAIN_ID_ENV, "").strip()
    if not raw:
        return 0
    try:
        return check_domain_id(int(raw))
    except ValueError:
        raise ConfigError(
            f"{DOMAIN_ID_ENV}={raw!r} is not a domain id (an integer 0..{MAX_DOMAIN_ID})"
        ) from None


@dataclass(frozen=True)
class DiscoveryScope:
    """How far a participant discovers others: ``range`` (one of :data:`DISCOVERY_RANGES`),
    the ``static_peers`` it also probes, and ``source``, what decided it (for the log)."""

    range: str = "subnet"
    static_peers: tuple[str, ...] = ()
    source: str = f"{DISCOVERY_RANGE_ENV} unset"

    def __post_init__(self) -> None:
        check_discovery("DDS", self.range, self.static_peers)

    def describe(self) -> str:
        """One line for the log, e.g. ``localhost only (ROS_LOCALHOST_ONLY=1)``."""
        what = {
            "subnet": "subnet (multicast discovery on the LAN)",
            "localhost": "localhost only",
            "off": "discovery off (not even this machine)",
            "system_default": "Cyclone DDS's own configuration",
        }[self.range]
        if self.static_peers:
            what += ", static peers " + ", ".join(self.static_peers)
        return f"{what} ({self.source})"


def check_discovery(owner: str, range: object, static_peers: object = ()) -> None:
    """Raise ConfigError naming ``owner`` unless ``range`` is None or one of
    :data:`DISCOVERY_RANGES` and every static peer is a non-empty address without ``;``."""
    if range is not None and range not in DISCOVERY_RANGES:
        close = difflib.get_close_matches(str(range).lower(), DISCOVERY_RANGES, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        if range is False:
            hint = "; YAML reads a bare off as false: write 'off' in quotes"
        raise ConfigError(
            f"{owner}: discovery must be one of {', '.join(DISCOVERY_RANGES)}, got {range!r}{hint}"
        )
    if isinstance(static_peers, str) or not isinstance(static_peers, Sequence):
        raise ConfigError(f"{owner}: static_peers must be a list of addresses, got {static_peers!r}")
    for peer in static_peers:
        if not isinstance(peer, str) or not peer.strip() or ";" in peer or len(peer) > MAX_STATIC_PEER_LENGTH:
            raise ConfigError(
                f"{owner}: static peer {peer!r} must be one host name or address "
                f"(1..{MAX_STATIC_PEER_LENGTH} characters, no ';')"
            )


def _env_peers(raw: str) -> tuple[str, ...]:
    peers: list[str] = []
    for item in raw.split(";"):
        peer = item.strip()
        if not peer:
            continue
        if len(peer) > MAX_STATIC_PEER_LENGTH:
            logger.warning(
                "DDS: skipping static peer %r from %s: longer than %d characters (as ROS 2 does)",
                peer,
                STATIC_PEERS_ENV,
                MAX_STATIC_PEER_LENGTH,
            )
            continue
        peers.append(peer)
    return tuple(peers)


def discovery_scope(
    environ: Mapping[str, str] | None = None,
    *,
    range: str | None = None,
    static_peers: Sequence[str] = (),
) -> DiscoveryScope:
    """The discovery scope as ROS 2 Jazzy's rcl decides it, from ``os.environ`` unless given.

    ``range`` (one of :data:`DISCOVERY_RANGES`) replaces ``ROS_AUTOMATIC_DISCOVERY_RANGE``
    and non-empty ``static_peers`` replace ``ROS_STATIC_PEERS``, as rcl's init options
    do; ``ROS_LOCALHOST_ONLY=1`` still overrides both. A bad ``range`` or peer raises
    ConfigError; a bad environment value is read as ROS 2 reads it (a warning, then
    ``LOCALHOST``) so that wigwag and the ROS 2 nodes sharing its environment agree.
    """
    check_discovery("DDS", range, static_peers)
    env = os.environ if environ is None else environ
    if env.get(LOCALHOST_ONLY_ENV, "") == "1":
        if range not in (None, "localhost") or static_peers or env.get(STATIC_PEERS_ENV, "").strip():
            logger.warning(
                "DDS: %s=1 is set, so the discovery range and static peers are ignored (as ROS 2 does)",
                LOCALHOST_ONLY_ENV,
            )
        return DiscoveryScope("localhost", (), f"{LOCALHOST_ONLY_ENV}=1")
    if range is not None:
        chosen, source = range, f"discovery option {range!r}"
    else:
        raw = env.get(DISCOVERY_RANGE_ENV, "")
        if not raw:
            chosen, source = "subnet", f"{DISCOVERY_RANGE_ENV} unset"
        elif raw.lower() in DISCOVERY_RANGES and raw == raw.upper():
            chosen, source = raw.lower(), f"{DISCOVERY_RANGE_ENV}={raw}"
        else:
            # rcl compares exactly (upper case) and falls back to the narrower range.
            logger.warning(
                "DDS: invalid %s=%r (SUBNET, LOCALHOST, OFF or SYSTEM_DEFAULT); assuming LOCALHOST "
                "as ROS 2 does",
                DISCOVERY_RANGE_ENV,
                raw,
            )
            chosen, source = "localhost", f"invalid {DISCOVERY_RANGE_ENV}={raw!r}"
    peers = tuple(p.strip() for p in static_peers)
    if peers:
        source += ", static_peers option"
    elif chosen != "off":
        peers = _env_peers(env.get(STATIC_PEERS_ENV, ""))
        if peers:
            source += f", {STATIC_PEERS_ENV}"
    if peers and chosen in ("off", "system_default"):
        logger.warning(
            "DDS: discovery is %s, so static peers %s are ignored (as ROS 2 does)",
            chosen.upper(),
            ", ".join(peers),
        )
        peers = ()
    return DiscoveryScope(chosen, peers, source)


def lan_interface_up() -> bool:
    """Whether a network interface other than loopback is up with an IPv4 address."""
    import psutil

    stats = psutil.net_if_stats()
    for name, addresses in psutil.net_if_addrs().items():
        up = name in stats and stats[name].isup
        if up and any(a.family == socket.AF_INET and not a.address.startswith("127.") for a in addresses):
            return True
    return False


def cyclone_config(scope: DiscoveryScope, *, user_uri: str, pid: int, lan: bool) -> str:
    """The Cyclone DDS configuration of a domain with ``scope``, for ``dds_create_domain``.

    As rmw_cyclonedds_cpp (Jazzy) builds it: a fragment for the scope, then ``user_uri``
    (the user's ``CYCLONEDDS_URI``: XML or file URLs) after a comma, so that the user's
    explicit settings win and peer lists add up. Cyclone reads ``CYCLONEDDS_URI`` only for
    a domain it opens by itself, so the user's part must be passed here ("" is Cyclone's
    defaults).

    - ``subnet``: nothing, or with peers unicast discovery of them besides multicast;
      ``system_default``: nothing.
    - ``localhost``: no multicast; unicast discovery of ``localhost`` and the peers, at
      participant indices 0..32.
    - ``off``: no multicast, no participant index and a domain tag of this process
      (``pid``), so that no other process can match it.

    One addition: with ``localhost`` and no ``user_uri``, the loopback interface is used
    next to the one Cyclone picks (``lan``: one other than loopback is up), so that both
    Jazzy's nodes (which advertise the LAN address) and Humble's ``ROS_LOCALHOST_ONLY=1``
    nodes (bound to 127.0.0.1) on this machine can be reached; nothing is sent to another
    host either way.
    """
    if scope.range == "system_default" or (scope.range == "subnet" and not scope.static_peers):
        return user_uri
    general = ""
    if scope.range in ("localhost", "off"):
        if scope.range == "localhost" and not user_uri:
            # A duplicate interface is an error, so Cyclone's automatic pick is only added
            # where it cannot be loopback itself.
            auto = '<NetworkInterface autodetermine="true"/>' if lan else ""
            general += f'<Interfaces><NetworkInterface address="127.0.0.1"/>{auto}</Interfaces>'
        general += "<AllowMulticast>false</AllowMulticast>"
    discovery = ""
    if scope.range == "off":
        discovery = f"<ParticipantIndex>none</ParticipantIndex><Tag>ros_discovery_off_{pid}</Tag>"
    else:
        peers = (["localhost"] if scope.range == "localhost" else []) + list(scope.static_peers)
        discovery = (
            "<ParticipantIndex>auto</ParticipantIndex>"
            f"<MaxAutoParticipantIndex>{_MAX_AUTO_PARTICIPANT_INDEX}</MaxAutoParticipantIndex>"
            "<Peers>" + "".join(f"<Peer address={quoteattr(p)}/>" for p in peers) + "</Peers>"
        )
    fragment = (
        "<CycloneDDS><Domain>"
        + (f"<General>{general}</General>" if general else "")
        + f"<Discovery>{discovery}</Discovery></Domain></CycloneDDS>"
    )
    return f"{fragment},{user_uri}" if user_uri else fragment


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
