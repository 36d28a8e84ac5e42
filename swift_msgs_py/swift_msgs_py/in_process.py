"""Topics handed between the nodes of one process by a function call (the composed monitor
process, ``swift_fdi monitor_container``, and the simulator with its controller,
``swift_control sil_container``).

rclpy has no intra-process transport: two nodes of one process still exchange every message
through DDS, serialised, delivered and deserialised once per subscriber. At 1 kHz that per-
message work, not the classifiers, is what the graph costs (issue 20). Here a publisher of a
topic that is *local* (produced inside the process) still publishes over DDS, for whoever
listens outside, and then calls each local subscriber with the same message object; a topic
that comes from outside gets one DDS subscription for the whole process, owned by the
container's own node, fanned out to every local subscriber. Subscribers must not change the
message they are handed (none of the monitor nodes does).

A loop of local topics (the simulator's state to the controller, its command back to the
simulator, which then steps and publishes the next state) would nest one call inside the
other for every sample: with ``deferred`` the bus queues what is published while it is
delivering and delivers it after the call returns, for at most :data:`DRAIN_SLICE_S` of wall
time at once; the rest waits for the executor's next turn (a timer), so the process's
services and timers still run. (rclpy's events executor has no guard conditions.)
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
import sys
import time
from typing import Any

from rclpy.node import Node

Callback = Callable[[Any], None]
#: With ``deferred``: the longest the bus delivers queued messages at once (wall s).
DRAIN_SLICE_S = 0.02
#: With ``deferred``: the period of the timer that resumes a delivery cut at the slice (s).
RESUME_PERIOD_S = 1e-4


@dataclass(frozen=True)
class Handle:
    """One local subscription (what :meth:`InProcessBus.unsubscribe` takes back)."""

    topic: str
    callback: Callback


class LocalPublisher:
    """A DDS publisher that also hands each message to the process's local subscribers."""

    def __init__(
        self, publisher, listeners: list[Callback], deliver: Callable | None = None
    ) -> None:
        self.publisher = publisher
        self.listeners = listeners
        self.deliver = deliver or _fan_out

    def publish(self, msg) -> None:
        self.publisher.publish(msg)
        if self.listeners:
            self.deliver(self.listeners, msg)


class InProcessBus:
    """The local topics of one process, and the shared subscriptions to outside ones.

    ``local_topics`` are the fully qualified topics some node of this process publishes (the
    container knows them before it builds its nodes, so no subscriber ever takes a local topic
    from DDS as well)."""

    def __init__(self, owner: Node, local_topics: set[str], deferred: bool = False) -> None:
        self.owner = owner
        self.local_topics = set(local_topics)
        self.listeners: dict[str, list[Callback]] = {}
        self._dds: dict[str, Any] = {}  # outside topic -> the process's one subscription
        self._queue: deque[tuple[list[Callback], Any]] = deque()
        self._draining = False
        self._resume = None
        if deferred:
            self._resume = owner.create_timer(RESUME_PERIOD_S, self._drain)
            self._resume.cancel()

    def publisher(self, node: Node, msg_type, topic: str, qos) -> LocalPublisher:
        """``node``'s publisher of ``topic``; local subscribers hear it by a call."""
        name = node.resolve_topic_name(topic)
        pub = node.create_publisher(msg_type, topic, qos)
        if name not in self.local_topics:
            return LocalPublisher(pub, [])
        deliver = self._enqueue if self._resume is not None else None
        return LocalPublisher(pub, self.listeners.setdefault(name, []), deliver)

    def subscribe(self, node: Node, msg_type, topic: str, callback: Callback, qos) -> Handle:
        """``callback`` hears ``topic``: from a local publisher by a call, or from the one
        DDS subscription of the process (made on the first request, with its QoS)."""
        name = node.resolve_topic_name(topic)
        listeners = self.listeners.setdefault(name, [])
        listeners.append(callback)
        if name not in self.local_topics and name not in self._dds:
            self._dds[name] = self.owner.create_subscription(
                msg_type, name, lambda msg: _fan_out(listeners, msg), qos
            )
        return Handle(name, callback)

    def unsubscribe(self, handle: Handle) -> None:
        """Stop handing ``handle``'s topic to its callback (the DDS subscription stays for the
        process: another node may configure again)."""
        listeners = self.listeners.get(handle.topic, [])
        if handle.callback in listeners:
            listeners.remove(handle.callback)

    def _enqueue(self, listeners: list[Callback], msg) -> None:
        self._queue.append((listeners, msg))
        if not self._draining:
            self._drain()

    def _drain(self) -> None:
        """Deliver what is queued (and what that publishes) for up to one slice."""
        self._draining = True
        deadline = time.monotonic() + DRAIN_SLICE_S
        try:
            while self._queue and time.monotonic() < deadline:
                listeners, msg = self._queue.popleft()
                _fan_out(listeners, msg)
        finally:
            self._draining = False
        if self._queue:
            self._resume.reset()
        else:
            self._resume.cancel()


def publisher(node: Node, bus: InProcessBus | None, msg_type, topic: str, qos):
    """``node``'s publisher of ``topic``: through ``bus`` in a composed process, a plain DDS
    publisher without one (the same ``publish``)."""
    if bus is None:
        return node.create_publisher(msg_type, topic, qos)
    return bus.publisher(node, msg_type, topic, qos)


def subscription(node: Node, bus: InProcessBus | None, msg_type, topic: str, callback, qos):
    """``node`` hears ``topic``: through ``bus`` in a composed process (a :class:`Handle`),
    a plain DDS subscription without one."""
    if bus is None:
        return node.create_subscription(msg_type, topic, callback, qos)
    return bus.subscribe(node, msg_type, topic, callback, qos)


def component_options(
    name: str, overrides: list | None = None, argv: list[str] | None = None
) -> dict:
    """The rclpy ``Node`` keyword arguments of a node a container builds: the process's ROS
    arguments (``argv``, default ``sys.argv``) with its own name, and the parameters only the
    container sets."""
    args = own_ros_args(sys.argv if argv is None else argv)
    return {
        'cli_args': ['--ros-args', *args, '-r', f'__node:={name}'],
        'use_global_arguments': False,
        'parameter_overrides': list(overrides or []),
    }


def own_ros_args(argv: list[str]) -> list[str]:
    """The ROS arguments of the command line (every ``--ros-args ... [--]`` block) without
    a node-name remap, which would give every node of the process the same name."""
    out: list[str] = []
    inside = False
    it = iter(argv)
    for arg in it:
        if arg == '--ros-args':
            inside = True
        elif arg == '--':
            inside = False
        elif inside and arg in ('-r', '--remap'):
            rule = next(it, '')
            if not rule.startswith(('__node:=', '__name:=')):
                out += [arg, rule]
        elif inside:
            out.append(arg)
    return out


def _fan_out(listeners: list[Callback], msg) -> None:
    for callback in tuple(listeners):
        callback(msg)
