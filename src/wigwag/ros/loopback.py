"""Cyclone DDS's receive sockets made to take packets from this machine only, where the
discovery scope is this machine (plain Python, no DDS import).

Cyclone binds every receive socket to the wildcard address (``ddsi_udp_create_conn`` in
its ``ddsi_udp.c`` sets ``bind_to_any`` for unicast and multicast receive sockets, whatever
interfaces are configured), and no configuration element changes that: with
``ROS_LOCALHOST_ONLY=1`` a participant still listens on its discovery and data ports on
every address, so a host on the LAN could send it RTPS packets (announce a participant,
publish on ``cmd_vel``). Tying the sockets to ``lo`` (``SO_BINDTODEVICE``) is not the
answer: the kernel reports local packets sent to a LAN address as arriving on that
address's interface, so Jazzy's localhost nodes, which advertise their LAN address, would
be cut off.

On Linux :func:`local_senders_only` instead attaches a socket filter (classic BPF,
``SO_ATTACH_FILTER``, which needs no privilege) to each IPv4 UDP socket bound to the
wildcard address that a Cyclone domain opens: it keeps packets whose source is a loopback
address (127.0.0.0/8) or one of this machine's own addresses when the domain was opened,
and drops the rest before Cyclone reads them. The kernel already drops packets that arrive
from the network claiming such a source (a martian source, unless ``accept_local`` or
``route_localnet`` are set), so what passes comes from this machine. Where the system
allows no filter (not Linux), it logs a warning and changes nothing.
"""

from __future__ import annotations

import ctypes
import ipaddress
import logging
import os
import socket
import struct
import sys
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["MAX_OWN_ADDRESSES", "local_senders_filter", "local_senders_only", "own_addresses"]

logger = logging.getLogger(__name__)

_FDS = Path("/proc/self/fd")
#: SO_ATTACH_FILTER on Linux (asm-generic; the architectures wigwag runs on).
_SO_ATTACH_FILTER = getattr(socket, "SO_ATTACH_FILTER", 26)
#: Classic BPF: loads relative to the network header (the IPv4 source is at 12).
_SKF_NET_OFF = -0x100000
_LD_W_ABS, _ALU_AND_K, _JEQ_K, _RET_K = 0x20, 0x54, 0x15, 0x06
_KEEP, _DROP = 0xFFFFFFFF, 0
#: Most addresses of this machine a filter lets through (a classic BPF jump is 8 bits).
MAX_OWN_ADDRESSES = 250


def own_addresses() -> list[str]:
    """This machine's IPv4 addresses, loopback ones apart."""
    import psutil

    found = {
        address.address
        for addresses in psutil.net_if_addrs().values()
        for address in addresses
        if address.family == socket.AF_INET and not address.address.startswith("127.")
    }
    return sorted(found)


def local_senders_filter(addresses: Iterable[str]) -> list[tuple[int, int, int, int]]:
    """A classic BPF program, as (code, jt, jf, k) instructions, that keeps an IPv4 packet
    whose source is in 127.0.0.0/8 or is one of ``addresses``, and drops any other."""
    own = [int(ipaddress.IPv4Address(a)) for a in addresses]
    if len(own) > MAX_OWN_ADDRESSES:  # a jump spans at most 255 instructions
        raise ValueError(f"{len(own)} addresses; a filter holds at most {MAX_OWN_ADDRESSES}")
    source = (_LD_W_ABS, 0, 0, (_SKF_NET_OFF + 12) & 0xFFFFFFFF)
    program = [source, (_ALU_AND_K, 0, 0, 0xFF000000)]
    # Each jump skips to the final "keep" when it matches: count what lies between.
    keep_at = 2 + 1 + 1 + len(own) + 1  # the checks, the drop, then keep
    program.append((_JEQ_K, keep_at - 3, 0, 0x7F000000))
    program.append(source)
    for index, address in enumerate(own):
        here = 4 + index
        program.append((_JEQ_K, keep_at - here - 1, 0, address))
    program += [(_RET_K, 0, 0, _DROP), (_RET_K, 0, 0, _KEEP)]
    return program


def _attach(sock: socket.socket, program: list[tuple[int, int, int, int]]) -> None:
    code = b"".join(struct.pack("HBBI", *instruction) for instruction in program)
    buffer = ctypes.create_string_buffer(code)
    fprog = struct.pack("HL", len(program), ctypes.addressof(buffer))  # struct sock_fprog
    sock.setsockopt(socket.SOL_SOCKET, _SO_ATTACH_FILTER, fprog)


def _socket_fds() -> dict[int, str]:
    """This process's open socket descriptors, each with its inode (``socket:[123]``)."""
    found: dict[int, str] = {}
    try:
        entries = list(_FDS.iterdir())
    except OSError:
        return found
    for entry in entries:
        try:
            target = os.readlink(entry)
        except OSError:  # closed meanwhile
            continue
        if target.startswith("socket:"):
            found[int(entry.name)] = target
    return found


def _filter_socket(fd: int, program: list[tuple[int, int, int, int]]) -> int | None:
    """Attach ``program`` to the IPv4 UDP socket ``fd`` bound to the wildcard address;
    its port, or None when it is another kind of socket (or bound to one address)."""
    try:
        sock = socket.socket(fileno=os.dup(fd))
    except OSError:
        return None
    with sock:  # closes the duplicate only: the filter is on the socket itself
        if sock.type != socket.SOCK_DGRAM or sock.family != socket.AF_INET:
            return None
        address, port = sock.getsockname()
        if address != "0.0.0.0":
            return None
        _attach(sock, program)
        return int(port)


@contextmanager
def local_senders_only(where: str, *, enabled: bool = True) -> Iterator[None]:
    """Make the IPv4 UDP sockets bound to every address that are opened inside the block
    (a Cyclone domain's receive sockets) take packets from this machine only; ``where``
    names them in the log. Does nothing unless ``enabled``; warns, and leaves them as they
    are, where the system does not allow it."""
    if not enabled:
        yield
        return
    before = _socket_fds()
    yield
    if not sys.platform.startswith("linux"):
        logger.warning("%s: its receive sockets take packets from every host (no socket filter here)", where)
        return
    try:
        program = local_senders_filter(own_addresses())
    except ValueError as err:
        logger.warning("%s: its receive sockets take packets from every host (no filter: %s)", where, err)
        return
    ports: list[int] = []
    for fd, inode in _socket_fds().items():
        if before.get(fd) == inode:
            continue
        try:
            port = _filter_socket(fd, program)
        except OSError as err:
            logger.warning("%s: a receive socket takes packets from every host (no filter: %s)", where, err)
            continue
        if port is not None:
            ports.append(port)
    if ports:
        logger.debug("%s: receive ports %s take packets from this machine only", where, sorted(ports))
