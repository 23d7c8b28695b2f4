"""ROS 2 topics over Cyclone DDS, without a ROS install.

``DdsTransport`` owns one DomainParticipant on the ROS 2 domain (``ROS_DOMAIN_ID``, default
0) and makes publishers and subscriptions under ROS 2's wire names, so ROS 2 nodes on the
same domain see them as ordinary topics::

    with DdsTransport() as dds:
        cmd_vel = dds.publisher("/cmd_vel", Twist)
        cmd_vel.publish(twist_from_command(Velocity(0.2, 0.0)))

How far discovery reaches follows ROS 2's variables (``ROS_AUTOMATIC_DISCOVERY_RANGE``,
``ROS_STATIC_PEERS``, ``ROS_LOCALHOST_ONLY``) or an explicit
:class:`~wigwag.ros.network.DiscoveryScope`: the transports of one process share one
Cyclone domain per domain id, configured when the first of them opens it (the scope's
fragment, then the user's ``CYCLONEDDS_URI``; see :func:`wigwag.ros.network.cyclone_config`)
and logged at INFO; a transport asking the same domain for another scope is refused, as
rmw_cyclonedds_cpp refuses nodes with different discovery options. Tests use
``wigwag.ros.loopback_config()`` as ``CYCLONEDDS_URI`` to stay on ``lo``. Reads never
block unless asked to, and every blocking call takes a timeout in seconds.

Importing this module needs the ``cyclonedds`` package.
"""

from __future__ import annotations

import logging
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from types import TracebackType
from typing import Generic, TypeVar

try:
    import cyclonedds  # noqa: F401  # only to fail early with a clear message
except ImportError as err:
    raise ImportError(f"{__name__} needs the cyclonedds package: pip install cyclonedds") from err

from cyclonedds.core import (
    DDSException,
    Entity,
    InstanceState,
    Policy,
    Qos,
    ReadCondition,
    SampleState,
    ViewState,
    WaitSet,
)
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from wigwag.errors import BackendError
from wigwag.ros.loopback import local_senders_only
from wigwag.ros.names import dds_topic_name, resolve_topic, ros_type_name
from wigwag.ros.network import (
    DiscoveryScope,
    cyclone_config,
    discovery_scope,
    domain_id_from_env,
    lan_interface_up,
)
from wigwag.ros.qos import COMMANDS, QosProfile
from wigwag.values import check_domain_id

__all__ = ["DdsTransport", "Publisher", "Subscription", "dds_qos"]

log = logging.getLogger(__name__)

M = TypeVar("M", bound=IdlStruct)

#: How long a reliable writer may block when a reader's history is full (ROS 2's default).
_MAX_BLOCKING = duration(milliseconds=100)
_POLL_S = 0.005
#: DDS_RETCODE_PRECONDITION_NOT_MET: dds_create_domain on a domain that already exists.
_PRECONDITION_NOT_MET = -4


def dds_qos(profile: QosProfile) -> Qos:
    """The Cyclone DDS QoS for a profile, with plain CDR (XCDR1) as ROS 2 nodes use."""
    return Qos(
        Policy.Reliability.Reliable(max_blocking_time=_MAX_BLOCKING)
        if profile.reliable
        else Policy.Reliability.BestEffort,
        Policy.Durability.TransientLocal if profile.transient_local else Policy.Durability.Volatile,
        Policy.History.KeepLast(depth=profile.depth),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )


@dataclass
class _SharedDomain:
    """A Cyclone domain this process's transports share; ``domain`` is None when it was
    made outside wigwag (a bare DomainParticipant), whose configuration then stands."""

    domain: Domain | None
    scope: DiscoveryScope
    users: int = 0


_domains: dict[int, _SharedDomain] = {}
_domains_lock = threading.Lock()


def _create_domain(domain_id: int, scope: DiscoveryScope) -> Domain | None:
    user_uri = os.environ.get("CYCLONEDDS_URI", "").strip()
    lan = scope.range == "localhost" and not user_uri and lan_interface_up()
    config = cyclone_config(scope, user_uri=user_uri, pid=os.getpid(), lan=lan)
    where = f"DDS domain {domain_id}: {scope.describe()}" + (" + CYCLONEDDS_URI" if user_uri else "")
    # This machine only: Cyclone binds its receive sockets to every address whatever the
    # interfaces, so they are filtered to take packets from this machine only (not with
    # static peers, nor with the user's own URI).
    local = scope.range == "off" or (scope.range == "localhost" and not scope.static_peers)
    try:
        with local_senders_only(where, enabled=local and not user_uri):
            domain = Domain(domain_id, config)
    except DDSException as err:
        if err.code == _PRECONDITION_NOT_MET:
            log.warning(
                "DDS domain %d was opened in this process outside wigwag; its configuration stands, not %s",
                domain_id,
                scope.describe(),
            )
            return None
        raise BackendError(
            f"Could not open {where} (check CYCLONEDDS_URI): {err}; configuration: {config}"
        ) from err
    except UnicodeEncodeError as err:
        raise BackendError(f"Could not open {where}: CYCLONEDDS_URI must be ASCII ({err})") from err
    log.info("%s", where)
    return domain


def _acquire_domain(domain_id: int, scope: DiscoveryScope) -> None:
    with _domains_lock:
        shared = _domains.get(domain_id)
        if shared is None:
            shared = _SharedDomain(_create_domain(domain_id, scope), scope)
            _domains[domain_id] = shared
        elif (shared.scope.range, shared.scope.static_peers) != (scope.range, scope.static_peers):
            raise BackendError(
                f"DDS domain {domain_id} is open in this process with {shared.scope.describe()}; "
                f"a transport cannot join it with {scope.describe()}"
            )
        shared.users += 1


def _release_domain(domain_id: int) -> None:
    with _domains_lock:
        shared = _domains.get(domain_id)
        if shared is None:
            return
        shared.users -= 1
        if shared.users > 0:
            return
        del _domains[domain_id]
        # Participants made outside wigwag would go with the domain, so it stays for them.
        if shared.domain is not None and not shared.domain.get_participants():
            shared.domain.__del__()


def _nanoseconds(timeout: float) -> int:
    if timeout < 0:
        raise ValueError(f"timeout must be >= 0 seconds, got {timeout}")
    return int(timeout * 1e9)


def _wait_until(condition: str, check: Callable[[], bool], timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while True:
        if check():
            return True
        if time.monotonic() >= deadline:
            log.debug("timed out after %.3f s waiting for %s", timeout, condition)
            return False
        time.sleep(_POLL_S)


class Publisher(Generic[M]):
    """Writes messages of one type to one topic. Made by ``DdsTransport.publisher``."""

    def __init__(self, transport: DdsTransport, topic: str, writer: DataWriter[M]) -> None:
        self.topic = topic
        self._transport = transport
        self._writer = writer

    @property
    def subscriber_count(self) -> int:
        """How many matched readers (any process, this one included) the topic has now."""
        self._transport._check_open()
        status = self._writer.get_publication_matched_status()  # type: ignore[no-untyped-call]
        return int(status.current_count)

    def wait_for_subscribers(self, count: int = 1, *, timeout: float) -> bool:
        """Block until at least ``count`` readers have matched, or ``timeout`` seconds pass;
        True when they have.

        A volatile reader gets only what is written after it matched, and Cyclone may still
        drop the very first samples that reach a new reader before the writer's first
        heartbeat (ros2/rmw_cyclonedds#367). For a stream (``cmd_vel`` at frame rate) that
        does not matter; where one sample must arrive, use LATCHED or an acknowledgement."""
        return _wait_until(
            f"{count} subscriber(s) on {self.topic}", lambda: self.subscriber_count >= count, timeout
        )

    def publish(self, message: M) -> None:
        """Send one message. Raises TypeError for a message of another type."""
        self._transport._check_open()
        try:
            self._writer.write(message)
        except DDSException as err:
            raise BackendError(f"Could not publish on {self.topic}: {err}") from err


class Subscription(Generic[M]):
    """Receives messages of one type from one topic. Made by ``DdsTransport.subscription``."""

    def __init__(
        self,
        transport: DdsTransport,
        topic: str,
        msg_type: type[M],
        reader: DataReader[M],
        condition: ReadCondition,
        waitset: WaitSet,
    ) -> None:
        self.topic = topic
        self.msg_type = msg_type
        self._transport = transport
        self._reader = reader
        self._condition = condition
        self._waitset = waitset

    @property
    def publisher_count(self) -> int:
        """How many matched writers (any process, this one included) the topic has now."""
        self._transport._check_open()
        status = self._reader.get_subscription_matched_status()  # type: ignore[no-untyped-call]
        return int(status.current_count)

    def wait_for_publishers(self, count: int = 1, *, timeout: float) -> bool:
        """Block until at least ``count`` writers have matched, or ``timeout`` seconds pass."""
        return _wait_until(
            f"{count} publisher(s) on {self.topic}", lambda: self.publisher_count >= count, timeout
        )

    def take(self, max_messages: int = 256) -> list[M]:
        """The messages received since the last take, oldest first, without blocking; an
        empty list when there are none. Each carries ``sample_info`` (e.g. the writer's
        ``source_timestamp`` in nanoseconds)."""
        self._transport._check_open()
        try:
            samples = self._reader.take(N=max_messages, condition=self._condition)
        except DDSException as err:
            raise BackendError(f"Could not take from {self.topic}: {err}") from err
        # Invalid samples only signal a writer leaving or disposing; they carry no message.
        return [s for s in samples if isinstance(s, self.msg_type)]

    def wait(self, *, timeout: float) -> bool:
        """Block until a message is waiting or ``timeout`` seconds pass; True when one is."""
        self._transport._check_open()
        try:
            return self._waitset.wait(_nanoseconds(timeout)) > 0
        except DDSException as err:
            raise BackendError(f"Could not wait on {self.topic}: {err}") from err

    def receive(self, *, timeout: float) -> list[M]:
        """The messages received so far, waiting up to ``timeout`` seconds for the first one;
        an empty list when none arrived in time."""
        deadline = time.monotonic() + timeout
        while True:
            messages = self.take()
            remaining = deadline - time.monotonic()
            if messages or remaining <= 0:
                return messages
            self.wait(timeout=remaining)

    def take_one(self, *, timeout: float) -> M:
        """The oldest waiting message, waiting up to ``timeout`` seconds for one; raises
        TimeoutError when none arrives."""
        deadline = time.monotonic() + timeout
        while True:
            messages = self.take(max_messages=1)
            if messages:
                return messages[0]
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise TimeoutError(
                    f"no {ros_type_name(self.msg_type.__idl_typename__)} on {self.topic} within {timeout:g} s"
                )
            self.wait(timeout=remaining)


class DdsTransport:
    """One DDS participant speaking ROS 2 on one domain; a context manager.

    ``domain_id`` defaults to ``ROS_DOMAIN_ID`` (0 when unset), ``discovery`` to the scope
    ROS 2's variables give (:func:`~wigwag.ros.network.discovery_scope`). Relative topic
    names are resolved in ``namespace`` (``"cmd_vel"`` in ``"/robot1"`` → ``/robot1/cmd_vel``).
    ``close()`` (or leaving the ``with`` block) deletes every reader and writer it made.
    Raises BackendError when the domain cannot be opened, or is open in this process with
    another scope.
    """

    def __init__(
        self, *, domain_id: int | None = None, namespace: str = "/", discovery: DiscoveryScope | None = None
    ) -> None:
        try:
            self.domain_id = domain_id_from_env() if domain_id is None else check_domain_id(domain_id)
        except ValueError as err:
            raise ValueError(f"domain_id {err}") from None
        resolve_topic("x", namespace=namespace)  # validates the namespace now, not at first use
        self.namespace = namespace
        self._closed = False
        self._entities: list[Entity] = []
        self._topics: dict[str, Topic[IdlStruct]] = {}
        self.discovery = discovery_scope() if discovery is None else discovery
        _acquire_domain(self.domain_id, self.discovery)
        try:
            self._participant = DomainParticipant(self.domain_id)
        except DDSException as err:
            _release_domain(self.domain_id)
            raise BackendError(
                f"Could not create a DDS participant on domain {self.domain_id} (check CYCLONEDDS_URI): {err}"
            ) from err
        self._entities.append(self._participant)

    def __enter__(self) -> DdsTransport:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def _check_open(self) -> None:
        if self._closed:
            raise BackendError(f"DDS transport on domain {self.domain_id} is closed")

    def _topic(self, dds_name: str, msg_type: type[M]) -> Topic[M]:
        topic = self._topics.get(dds_name)
        if topic is not None:
            if topic.data_type is not msg_type:
                raise BackendError(
                    f"topic {dds_name} already carries {topic.data_type.__idl_typename__}, "
                    f"not {msg_type.__idl_typename__}"
                )
            return topic  # type: ignore[return-value]  # same class, checked above
        try:
            new: Topic[M] = Topic(self._participant, dds_name, msg_type)
        except DDSException as err:
            raise BackendError(
                f"Could not create DDS topic {dds_name} of {msg_type.__idl_typename__}: {err}"
            ) from err
        self._topics[dds_name] = new  # type: ignore[assignment]  # keyed by name, type checked on reuse
        self._entities.append(new)
        return new

    def publisher(self, topic: str, msg_type: type[M], *, qos: QosProfile = COMMANDS) -> Publisher[M]:
        """A writer of ``msg_type`` on ROS topic ``topic`` (DDS topic ``rt/...``)."""
        self._check_open()
        name = resolve_topic(topic, namespace=self.namespace)
        dds_name = dds_topic_name(name)
        try:
            writer: DataWriter[M] = DataWriter(
                self._participant, self._topic(dds_name, msg_type), qos=dds_qos(qos)
            )
        except DDSException as err:
            raise BackendError(f"Could not create a DDS writer on {dds_name}: {err}") from err
        self._entities.append(writer)
        return Publisher(self, name, writer)

    def subscription(self, topic: str, msg_type: type[M], *, qos: QosProfile = COMMANDS) -> Subscription[M]:
        """A reader of ``msg_type`` on ROS topic ``topic`` (DDS topic ``rt/...``)."""
        self._check_open()
        name = resolve_topic(topic, namespace=self.namespace)
        dds_name = dds_topic_name(name)
        try:
            reader: DataReader[M] = DataReader(
                self._participant, self._topic(dds_name, msg_type), qos=dds_qos(qos)
            )
            self._entities.append(reader)
            # Any instance state: a writer that has gone leaves its samples readable.
            condition = ReadCondition(reader, SampleState.NotRead | ViewState.Any | InstanceState.Any)
            self._entities.append(condition)
            waitset = WaitSet(self._participant)
            self._entities.append(waitset)
            waitset.attach(condition)
        except DDSException as err:
            raise BackendError(f"Could not create a DDS reader on {dds_name}: {err}") from err
        return Subscription(self, name, msg_type, reader, condition, waitset)

    def close(self) -> None:
        """Delete every entity this transport made, newest first. Idempotent."""
        if self._closed:
            return
        self._closed = True
        for entity in reversed(self._entities):
            # Entity.__del__ is cyclonedds' only way to delete an entity now rather than at
            # garbage collection, and it makes the later collection a no-op.
            entity.__del__()
        self._entities.clear()
        self._topics.clear()
        _release_domain(self.domain_id)
