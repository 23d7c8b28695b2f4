"""The socket filter that keeps a localhost-only participant's receive sockets to packets
from this machine (issue 29, item 5). What it drops from another host is measured in a
network namespace (``tests/ros/test_network.py``); here, that the kernel takes the program
and that a socket under it still receives what this machine sends."""

from __future__ import annotations

import socket
import sys

import pytest

from wigwag.ros.loopback import MAX_OWN_ADDRESSES, local_senders_filter, local_senders_only, own_addresses

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="socket filters: Linux")


def test_the_filter_keeps_loopback_and_each_own_address_and_drops_the_rest() -> None:
    program = local_senders_filter(["192.168.1.5", "10.0.0.2"])
    keep, drop = len(program) - 1, len(program) - 2
    assert program[keep] == (0x06, 0, 0, 0xFFFFFFFF) and program[drop] == (0x06, 0, 0, 0)
    # Every check jumps to the keep on a match and falls through otherwise.
    checks = [(i, ins) for i, ins in enumerate(program) if ins[0] == 0x15]
    assert [ins[3] for _, ins in checks] == [0x7F000000, 0xC0A80105, 0x0A000002]
    assert all(i + 1 + ins[1] == keep and ins[2] == 0 for i, ins in checks)
    longest = local_senders_filter([f"10.0.{i // 250}.{i % 250 + 1}" for i in range(MAX_OWN_ADDRESSES)])
    assert max(ins[1] for ins in longest) <= 255
    with pytest.raises(ValueError, match="at most 250"):
        local_senders_filter([f"10.1.{i // 250}.{i % 250 + 1}" for i in range(MAX_OWN_ADDRESSES + 1)])


def test_a_udp_socket_opened_inside_takes_the_filter_and_still_hears_this_machine() -> None:
    with local_senders_only("test"):
        receiver = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        receiver.bind(("0.0.0.0", 0))
    port = receiver.getsockname()[1]
    # SO_GET_FILTER (SO_ATTACH_FILTER's number): the program's length, b"" with no filter.
    assert receiver.getsockopt(socket.SOL_SOCKET, 26, 1000) != b""
    with receiver, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sender:
        receiver.settimeout(2.0)
        for address in ["127.0.0.1", *own_addresses()]:
            sender.sendto(b"ping", (address, port))
            assert receiver.recv(16) == b"ping", address
