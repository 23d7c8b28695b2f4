"""The Twist receipts helper: a reader in another process, on the machine's one monotonic
clock, and the pairing of Twists sent with their arrivals."""

from __future__ import annotations

import random
import time
import uuid
from collections.abc import Iterator

import pytest

from wigwag.ros.receipts import Receipt, TwistReceipts, match_receipts


def _at(at: float, linear: float = 0.0, angular: float = 0.0) -> Receipt:
    return Receipt("/cmd_vel", at, linear, angular)


def test_each_twist_sent_is_paired_with_its_own_arrival_in_order() -> None:
    sent = [(1.0, 0.2, 0.0), (2.0, 0.2, 0.0), (3.0, 0.0, 0.0)]
    arrived = [_at(1.001, 0.2), _at(2.001, 0.2), _at(3.001)]
    assert match_receipts(sent, arrived) == arrived


def test_a_guards_own_zeros_are_passed_over() -> None:
    # The guard's zero as it starts (before anything was sent), and its zero after the
    # input fell silent, which came before the zero that was sent.
    sent = [(1.0, 0.2, 0.0), (3.0, 0.0, 0.0)]
    start, moving, silence, stop = _at(0.5), _at(1.001, 0.2), _at(1.6), _at(3.002)
    assert match_receipts(sent, [start, moving, silence, stop]) == [moving, stop]


def test_a_twist_that_never_arrived_is_none_and_the_next_still_pairs() -> None:
    sent = [(1.0, 0.2, 0.0), (2.0, 0.3, 0.0), (3.0, 0.0, 0.5)]
    arrived = [_at(1.001, 0.2), _at(3.001, 0.0, 0.5)]
    assert match_receipts(sent, arrived) == [arrived[0], None, arrived[1]]


def test_an_arrival_before_its_sending_is_not_its_own() -> None:
    assert match_receipts([(2.0, 0.0, 0.0)], [_at(1.9)]) == [None]


@pytest.fixture
def loopback_domain(monkeypatch: pytest.MonkeyPatch) -> Iterator[str]:
    monkeypatch.setenv("ROS_DOMAIN_ID", str(random.randint(1, 200)))
    yield f"/receipts_{uuid.uuid4().hex[:8]}"


@pytest.mark.dds
@pytest.mark.subprocess
def test_the_child_stamps_arrivals_on_the_clock_of_this_process(loopback_domain: str) -> None:
    from wigwag.ros.messages import Twist, Vector3
    from wigwag.ros.qos import COMMANDS
    from wigwag.ros.transport import DdsTransport

    with TwistReceipts(("cmd_vel",), namespace=loopback_domain) as receipts:
        before, child, after = receipts.clock_bracket()
        # CLOCK_MONOTONIC is the machine's: the child's reading lies between two of ours.
        assert before <= child <= after
        with DdsTransport(namespace=loopback_domain) as dds:
            cmd_vel = dds.publisher("cmd_vel", Twist, qos=COMMANDS)
            assert receipts.wait_for_publishers(timeout=10.0)
            assert cmd_vel.wait_for_subscribers(timeout=10.0)
            sent = []
            for i in range(5):
                sent.append((time.monotonic(), 0.1 * i, 0.0))
                cmd_vel.publish(Twist(linear=Vector3(x=0.1 * i)))
                time.sleep(0.01)
            arrived = receipts.stop()
    assert {r.topic for r in arrived} == {f"{loopback_domain}/cmd_vel"}
    paired = match_receipts(sent, arrived)
    assert all(r is not None for r in paired)
    hops = [r.at - s[0] for s, r in zip(sent, paired, strict=True) if r is not None]
    # After its sending, and well within a frame on loopback (a loaded machine's margin).
    assert all(0.0 < hop < 0.5 for hop in hops), hops
