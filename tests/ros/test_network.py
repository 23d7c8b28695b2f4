"""How far DDS discovery reaches: ROS 2's variables read as rcl reads them, the Cyclone
configuration each scope gives, and real participants in a network namespace of their own.

The pure tests are tables: environment (and options) → scope → Cyclone configuration.
The namespace tests run a participant with no ``CYCLONEDDS_URI`` (the path a user takes)
inside ``unshare --net``: a fresh network namespace holding only ``lo`` and a veth pair that
stands in for the LAN, so even a broken implementation cannot reach a real network. They
need Linux, ``unshare`` and the right to make namespaces (root), and skip otherwise.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import subprocess
import sys
import textwrap
from typing import Any

import pytest

from wigwag.errors import ConfigError
from wigwag.ros.network import DiscoveryScope, cyclone_config, discovery_scope

# --- Environment → scope, as rcl (Jazzy) decides it ---------------------------------------------

SCOPES: dict[str, tuple[dict[str, str], str, tuple[str, ...]]] = {
    "nothing set: the subnet, as ROS 2's default": ({}, "subnet", ()),
    "Humble's ROS_LOCALHOST_ONLY=1": ({"ROS_LOCALHOST_ONLY": "1"}, "localhost", ()),
    "ROS_LOCALHOST_ONLY=0 is not localhost": ({"ROS_LOCALHOST_ONLY": "0"}, "subnet", ()),
    "ROS_LOCALHOST_ONLY=true is not localhost either (only 1 is)": (
        {"ROS_LOCALHOST_ONLY": "true"},
        "subnet",
        (),
    ),
    "ROS_LOCALHOST_ONLY=1 overrides the range and drops the peers": (
        {
            "ROS_LOCALHOST_ONLY": "1",
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
            "ROS_STATIC_PEERS": "10.0.0.5",
        },
        "localhost",
        (),
    ),
    "range LOCALHOST": ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}, "localhost", ()),
    "range LOCALHOST with static peers": (
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": "10.0.0.5;robot.local"},
        "localhost",
        ("10.0.0.5", "robot.local"),
    ),
    "ROS_LOCALHOST_ONLY=0 leaves the range to the new variable": (
        {"ROS_LOCALHOST_ONLY": "0", "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"},
        "localhost",
        (),
    ),
    "static peers on the subnet": ({"ROS_STATIC_PEERS": "10.0.0.5"}, "subnet", ("10.0.0.5",)),
    "empty items of ROS_STATIC_PEERS are skipped": (
        {"ROS_STATIC_PEERS": ";;10.0.0.5; ;robot.local;"},
        "subnet",
        ("10.0.0.5", "robot.local"),
    ),
    "range OFF ignores static peers": (
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF", "ROS_STATIC_PEERS": "10.0.0.5"},
        "off",
        (),
    ),
    "range SYSTEM_DEFAULT ignores static peers": (
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT", "ROS_STATIC_PEERS": "10.0.0.5"},
        "system_default",
        (),
    ),
    "an empty range is the default": ({"ROS_AUTOMATIC_DISCOVERY_RANGE": ""}, "subnet", ()),
    "an unknown range is localhost, as rcl assumes": (
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "EVERYWHERE"},
        "localhost",
        (),
    ),
    "rcl compares in upper case, so lower case is unknown too": (
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "subnet"},
        "localhost",
        (),
    ),
}


@pytest.mark.parametrize(("env", "expected_range", "expected_peers"), SCOPES.values(), ids=SCOPES.keys())
def test_ros2_variables_give_the_scope_rcl_gives(
    env: dict[str, str], expected_range: str, expected_peers: tuple[str, ...]
) -> None:
    scope = discovery_scope(env)

    assert (scope.range, scope.static_peers) == (expected_range, expected_peers)


@pytest.mark.parametrize(
    ("env", "peers", "warning"),
    [
        ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "EVERYWHERE"}, [], "assuming LOCALHOST"),
        ({"ROS_LOCALHOST_ONLY": "1", "ROS_STATIC_PEERS": "10.0.0.5"}, [], "ROS_LOCALHOST_ONLY=1 is set"),
        ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"}, ["10.0.0.5"], "are ignored"),
        ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT"}, ["10.0.0.5"], "are ignored"),
    ],
)
def test_what_ros2_would_ignore_or_guess_is_a_warning(
    env: dict[str, str], peers: list[str], warning: str, caplog: pytest.LogCaptureFixture
) -> None:
    with caplog.at_level(logging.WARNING, logger="wigwag.ros.network"):
        discovery_scope(env, static_peers=peers)

    assert warning in caplog.text


def test_options_replace_the_range_and_peers_variables() -> None:
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "ROS_STATIC_PEERS": "10.0.0.5"}

    scope = discovery_scope(env, range="localhost", static_peers=["robot.local"])

    assert (scope.range, scope.static_peers) == ("localhost", ("robot.local",))
    assert scope.source == "discovery option 'localhost', static_peers option"


def test_an_option_range_keeps_the_peers_of_the_environment() -> None:
    scope = discovery_scope({"ROS_STATIC_PEERS": "10.0.0.5"}, range="localhost")

    assert scope.static_peers == ("10.0.0.5",)


def test_ros_localhost_only_still_overrides_an_option_as_in_rcl() -> None:
    scope = discovery_scope({"ROS_LOCALHOST_ONLY": "1"}, range="subnet", static_peers=["10.0.0.5"])

    assert (scope.range, scope.static_peers) == ("localhost", ())


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"range": "localhst"}, "did you mean 'localhost'"),
        ({"range": "LOCALHOST"}, "did you mean 'localhost'"),
        ({"range": "everywhere"}, "discovery must be one of subnet, localhost, off, system_default"),
        ({"static_peers": "10.0.0.5"}, "static_peers must be a list"),
        ({"static_peers": ["10.0.0.5;10.0.0.6"]}, "no ';'"),
        ({"static_peers": [""]}, "static peer ''"),
        ({"static_peers": [5]}, "static peer 5"),
    ],
)
def test_a_bad_option_is_a_config_error_saying_what(options: dict[str, Any], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        discovery_scope({}, **options)


def test_the_scope_says_in_one_line_what_is_in_force() -> None:
    assert discovery_scope({"ROS_LOCALHOST_ONLY": "1"}).describe() == "localhost only (ROS_LOCALHOST_ONLY=1)"
    assert (
        discovery_scope({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": "a;b"}).describe()
        == "localhost only, static peers a, b (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, ROS_STATIC_PEERS)"
    )
    assert discovery_scope({}).describe() == (
        "subnet (multicast discovery on the LAN) (ROS_AUTOMATIC_DISCOVERY_RANGE unset)"
    )


# --- Scope → Cyclone configuration, as rmw_cyclonedds_cpp (Jazzy) builds it ---------------------

NO_MULTICAST = "<AllowMulticast>false</AllowMulticast>"
UNICAST = "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>"


def config(range: str, peers: tuple[str, ...] = (), *, user_uri: str = "", lan: bool = True) -> str:
    return cyclone_config(DiscoveryScope(range, peers), user_uri=user_uri, pid=4242, lan=lan)


def test_the_default_and_system_default_leave_cyclone_the_users_configuration() -> None:
    assert config("subnet") == ""
    assert config("system_default") == ""
    assert config("system_default", user_uri="file:///etc/cyclone.xml") == "file:///etc/cyclone.xml"


def test_localhost_turns_multicast_off_and_probes_localhost_and_the_peers() -> None:
    got = config("localhost", ("10.0.0.5",), user_uri="<CycloneDDS/>")

    assert got == (
        f"<CycloneDDS><Domain><General>{NO_MULTICAST}</General>"
        f'<Discovery>{UNICAST}<Peers><Peer address="localhost"/><Peer address="10.0.0.5"/></Peers>'
        "</Discovery></Domain></CycloneDDS>,<CycloneDDS/>"
    )


def test_localhost_without_a_user_config_also_uses_the_loopback_interface() -> None:
    with_lan = config("localhost")
    lo_only = config("localhost", lan=False)

    assert (
        '<Interfaces><NetworkInterface address="127.0.0.1"/><NetworkInterface autodetermine="true"/>'
        "</Interfaces>" + NO_MULTICAST in with_lan
    )
    assert '<Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>' + NO_MULTICAST in lo_only
    assert not with_lan.endswith(",")


def test_off_allows_no_multicast_no_index_and_tags_the_domain_with_the_process() -> None:
    assert config("off") == (
        f"<CycloneDDS><Domain><General>{NO_MULTICAST}</General>"
        "<Discovery><ParticipantIndex>none</ParticipantIndex><Tag>ros_discovery_off_4242</Tag>"
        "</Discovery></Domain></CycloneDDS>"
    )


def test_static_peers_on_the_subnet_add_unicast_discovery_and_keep_multicast() -> None:
    got = config("subnet", ("robot.local",))

    assert "AllowMulticast" not in got
    assert f'{UNICAST}<Peers><Peer address="robot.local"/></Peers>' in got


def test_the_user_config_comes_last_so_its_settings_win() -> None:
    user = "file:///home/me/cyclonedds.xml"

    got = config("localhost", user_uri=user)

    assert got.endswith("</CycloneDDS>," + user)
    assert "Interfaces" not in got  # the user's interface choice stands


def test_a_peer_is_quoted_into_the_xml() -> None:
    got = config("subnet", ('a"b',))

    assert "<Peer address='a\"b'/>" in got


# --- Real participants in a network namespace of their own ---------------------------------------

#: Inside the namespace: ``lo`` up, no IPv6 (so the stand-in LAN stays silent unless DDS
#: speaks on it), and a veth pair with addresses, which Cyclone picks as it would a LAN.
NAMESPACE_SETUP = (
    "set -e; ip link set lo up; "
    "sysctl -qw net.ipv6.conf.all.disable_ipv6=1 net.ipv6.conf.default.disable_ipv6=1 || true; "
    "ip link add v0 type veth peer name v1; "
    "ip addr add 192.168.77.2/24 dev v0; ip addr add 192.168.77.3/24 dev v1; "
    "ip link set v0 up; ip link set v1 up; "
)

#: Jazzy's rmw_cyclonedds_cpp with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (or
#: ROS_LOCALHOST_ONLY=1): its own fragment, the interface Cyclone picks.
JAZZY_NODE = (
    "<CycloneDDS><Domain><General><AllowMulticast>false</AllowMulticast></General><Discovery>"
    f'{UNICAST}<Peers><Peer address="localhost"/></Peers></Discovery></Domain></CycloneDDS>'
)
#: Humble's with ROS_LOCALHOST_ONLY=1: bound to 127.0.0.1, where its Cyclone (0.10, on a
#: loopback without the MULTICAST flag, as Ubuntu sets it up) falls back to unicast
#: discovery on localhost by itself; spelled out here for this newer Cyclone.
HUMBLE_NODE = (
    '<CycloneDDS><Domain><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>'
    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
    '<MaxAutoParticipantIndex>9</MaxAutoParticipantIndex><Peers><Peer address="localhost"/></Peers>'
    "</Discovery></Domain></CycloneDDS>"
)

# A ROS 2 node on this machine: hears one String on the topic, says so, and exits.
LISTENER = textwrap.dedent(
    """
    import sys
    from wigwag.ros.messages import String
    from wigwag.ros.transport import DdsTransport

    with DdsTransport() as dds:
        sub = dds.subscription(sys.argv[1], String)
        try:
            print(sub.take_one(timeout=float(sys.argv[2])).data, flush=True)
        except TimeoutError:
            print("", flush=True)
    """
)

# wigwag's participant, scope from the environment: publishes until both listeners heard it
# (or the time is up), and reports its sockets, multicast groups and the packets each
# interface sent meanwhile.
PROBE = textwrap.dedent(
    """
    import json, os, subprocess, sys, time
    import psutil
    from wigwag.ros.messages import String
    from wigwag.ros.transport import DdsTransport

    listener, topic, nodes, seconds = sys.argv[1], sys.argv[2], json.loads(sys.argv[3]), 8.0

    def tx_packets():
        counts = {}
        with open("/proc/net/dev") as f:
            for line in f.readlines()[2:]:
                name, data = line.split(":", 1)
                counts[name.strip()] = int(data.split()[9])
        return counts

    def drops(port):
        with open("/proc/net/udp") as f:
            for line in f.readlines()[1:]:
                fields = line.split()
                if int(fields[1].split(":")[1], 16) == port:
                    return int(fields[-1])
        return 0

    def spoofed_drops(source, destination, port):
        import socket, struct
        before = drops(port)
        payload = b"RTPS\x02\x01\x01\x10" + bytes(12)
        udp = struct.pack("!HHHH", 40000, port, 8 + len(payload), 0) + payload
        ip = struct.pack("!BBHHHBBH4s4s", 0x45, 0, 20 + len(udp), 1, 0, 64, 17, 0,
                         socket.inet_aton(source), socket.inet_aton(destination))
        with socket.socket(socket.AF_INET, socket.SOCK_RAW, socket.IPPROTO_RAW) as raw:
            raw.sendto(ip + udp, (destination, 0))
        time.sleep(0.2)
        return drops(port) - before

    def groups():
        found, device = [], None
        with open("/proc/net/igmp") as f:
            for line in f.readlines()[1:]:
                if not line[0].isspace():
                    device = line.split()[1]
                else:
                    raw = line.split()[0]
                    found.append((device, ".".join(str(int(raw[i:i + 2], 16)) for i in (6, 4, 2, 0))))
        return sorted(found)

    before = tx_packets()
    env = {k: v for k, v in os.environ.items() if not k.startswith("ROS_") or k == "ROS_DOMAIN_ID"}
    children = [
        subprocess.Popen([sys.executable, "-c", listener, topic, str(seconds)], text=True,
                         stdout=subprocess.PIPE, env={**env, "CYCLONEDDS_URI": config})
        for config in nodes.values()
    ]
    with DdsTransport() as dds:
        pub = dds.publisher(topic, String)
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline and any(c.poll() is None for c in children):
            pub.publish(String(data="wigwag"))
            time.sleep(0.05)
        sockets = sorted({(c.laddr.ip, c.laddr.port)
                          for c in psutil.Process().net_connections(kind="udp")})
        wildcard = [port for ip, port in sockets if ip == "0.0.0.0"]
        # A datagram to each port that listens on every address from each source, crafted
        # (raw IP, root in the namespace): which the socket drops, counted by the kernel.
        dropped = {source: sum(spoofed_drops(source, "192.168.77.3", port) for port in wildcard)
                   for source in ("192.168.77.9", "127.0.0.1", "192.168.77.3")}
        joined = groups()
    heard = {name: c.communicate(timeout=30)[0].strip() == "wigwag" for name, c in zip(nodes, children)}
    after = tx_packets()
    print(json.dumps({"heard": heard, "sockets": sockets, "dropped": dropped, "groups": joined,
                      "sent": {name: after[name] - before.get(name, 0) for name in after}}))
    """
)


def namespaces_available() -> str | None:
    """Why the namespace tests cannot run here, or None when they can."""
    if not sys.platform.startswith("linux"):
        return "network namespaces are Linux only"
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return "needs unshare and ip (util-linux, iproute2)"
    try:
        made = subprocess.run(
            ["unshare", "--net", "sh", "-c", "ip link add v0 type veth peer name v1"],
            capture_output=True,
            timeout=30,
        )
    except (OSError, subprocess.TimeoutExpired) as err:
        return f"cannot make a network namespace: {err}"
    if made.returncode != 0:
        return f"cannot make a network namespace with a veth pair: {made.stderr.decode().strip()}"
    return None


def probe_in_namespace(env: dict[str, str], nodes: dict[str, str]) -> dict[str, Any]:
    """Run PROBE in a fresh network namespace with ``env`` (and no CYCLONEDDS_URI), with a
    listener for each of ``nodes`` (name → its CYCLONEDDS_URI)."""
    reason = namespaces_available()
    if reason is not None:
        pytest.skip(reason)
    base = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith("ROS_") and k not in ("CYCLONEDDS_URI", "ROS_DOMAIN_ID")
    }
    # Domain 0 is safe here: the namespace is a network of its own.
    command = f'{NAMESPACE_SETUP} exec "$0" -c "$1" "$2" "$3" "$4"'
    args = [sys.executable, PROBE, LISTENER, "/scope_probe", json.dumps(nodes)]
    result = subprocess.run(
        ["unshare", "--net", "sh", "-c", command, *args],
        env={**base, "ROS_DOMAIN_ID": "0", **env},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    report: dict[str, Any] = json.loads(result.stdout.strip().splitlines()[-1])
    print(json.dumps(report))
    return report


@pytest.mark.subprocess
@pytest.mark.parametrize(
    "env",
    [{"ROS_LOCALHOST_ONLY": "1"}, {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}],
    ids=["ROS_LOCALHOST_ONLY=1", "ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST"],
)
def test_localhost_sends_only_on_loopback_and_reaches_jazzy_and_humble_nodes_there(
    env: dict[str, str],
) -> None:
    report = probe_in_namespace(env, {"jazzy": JAZZY_NODE, "humble": HUMBLE_NODE})

    assert report["heard"] == {"jazzy": True, "humble": True}
    assert report["sent"]["v0"] == 0 and report["sent"]["v1"] == 0, report["sent"]
    assert report["sent"]["lo"] > 0
    # Only the all-hosts group every interface joins by itself: no DDS multicast group.
    assert {group for _, group in report["groups"]} == {"224.0.0.1"}
    # No multicast ports (7400, 7401 on domain 0): the unicast ones of a participant index.
    ports = {port for _, port in report["sockets"]}
    assert not ports & {7400, 7401}
    assert ports & set(range(7410, 7476))
    # Cyclone binds its receive ports to every address (as ss -ulpn shows, 0.0.0.0:7410);
    # a filter drops what another host sends them, and keeps what this machine sends
    # (issue 29, item 5). Before, the datagram from 192.168.77.9 was taken too.
    assert report["dropped"] == {"192.168.77.9": 2, "127.0.0.1": 0, "192.168.77.3": 0}, report["dropped"]


@pytest.mark.subprocess
def test_the_default_joins_the_multicast_group_on_the_lan_and_binds_every_address() -> None:
    # What "subnet" exposes, measured: the negative control for the test above.
    report = probe_in_namespace({}, {})

    lan = {device for device, group in report["groups"] if group == "239.255.0.1"}
    assert lan and lan <= {"v0", "v1"}
    assert ("0.0.0.0", 7400) in {tuple(s) for s in report["sockets"]}
    assert report["dropped"] == {"192.168.77.9": 0, "127.0.0.1": 0, "192.168.77.3": 0}  # no filter
    assert report["sent"]["v0"] + report["sent"]["v1"] > 0
