"""Topics handed between the nodes of one process by a function call (the composed monitor
process, :mod:`swift_fdi.nodes.monitor_container`).

rclpy has no intra-process transport: two nodes of one process still exchange every message
through DDS, serialised, delivered and deserialised once per subscriber. At 1 kHz that per-
message work, not the classifiers, is what the graph costs (issue 20). Here a publisher of a
topic that is *local* (produced inside the process) still publishes over DDS, for whoever
listens outside, and then calls each local subscriber with the same message object; a topic
that comes from outside gets one DDS subscription for the whole process, owned by the
container's own node, fanned out to every local subscriber. Subscribers must not change the
message they are handed (none of the monitor nodes does).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from rclpy.node import Node

Callback = Callable[[Any], None]


@dataclass(frozen=True)
class Handle:
    """One local subscription (what :meth:`InProcessBus.unsubscribe` takes back)."""

    topic: str
    callback: Callback


class LocalPublisher:
    """A DDS publisher that also hands each message to the process's local subscribers."""

    def __init__(self, publisher, listeners: list[Callback]) -> None:
        self.publisher = publisher
        self.listeners = listeners

    def publish(self, msg) -> None:
        self.publisher.publish(msg)
        for callback in tuple(self.listeners):
            callback(msg)


class InProcessBus:
    """The local topics of one process, and the shared subscriptions to outside ones.

    ``local_topics`` are the fully qualified topics some node of this process publishes (the
    container knows them before it builds its nodes, so no subscriber ever takes a local topic
    from DDS as well)."""

    def __init__(self, owner: Node, local_topics: set[str]) -> None:
        self.owner = owner
        self.local_topics = set(local_topics)
        self.listeners: dict[str, list[Callback]] = {}
        self._dds: dict[str, Any] = {}  # outside topic -> the process's one subscription

    def publisher(self, node: Node, msg_type, topic: str, qos) -> LocalPublisher:
        """``node``'s publisher of ``topic``; local subscribers hear it by a call."""
        name = node.resolve_topic_name(topic)
        pub = node.create_publisher(msg_type, topic, qos)
        if name not in self.local_topics:
            return LocalPublisher(pub, [])
        return LocalPublisher(pub, self.listeners.setdefault(name, []))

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


def _fan_out(listeners: list[Callback], msg) -> None:
    for callback in tuple(listeners):
        callback(msg)
