"""``swift-fdi play``: a rosbag2 back into a running graph, the ``ros2 bag play`` workflow.

Publishes every recorded message as it was recorded (serialized, never converted), on its
topic (or a remapped one), at its recorded time scaled by ``rate``, with the QoS its
publishers offered when it was recorded, and ``/clock`` from the recording's log time (so
nodes with ``use_sim_time`` follow the bag). A recorded ``/clock`` is replaced by this one.
ROS 1 bags carry ROS 1 messages (a Header with ``seq``): convert them first with
``rosbags-convert --src FLIGHT.bag --dst FLIGHT``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
import time

from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from swift_msgs_py.bags import GRAPH_TOPICS, message_class, rclpy_qos
from swift_msgs_py.names import CLOCK_TOPIC
from swift_msgs_py.qos import CLOCK_QOS, DEFAULT_QOS

from swift_fdi.offline.bag_reader import BagError, open_bag
from swift_msgs_py import conversions as cv

#: /clock is published at least this often (wall Hz) while waiting for the next message.
CLOCK_HZ = 100.0


def parse_remaps(remaps: list[str]) -> dict[str, str]:
    """``FROM:=TO`` pairs as a dict; ValueError naming a malformed one."""
    out = {}
    for r in remaps:
        src, sep, dst = r.partition(':=')
        if not sep or not src.startswith('/') or not dst.startswith('/'):
            raise ValueError(f'remap {r!r} is not /from:=/to')
        out[src] = dst
    return out


class BagPlayer(Node):
    """Plays one bag; see the module docstring. :meth:`play` blocks until the end."""

    def __init__(
        self,
        bag: str | Path,
        rate: float = 1.0,
        topics: list[str] | None = None,
        remap: dict[str, str] | None = None,
        clock: bool = True,
        context=None,
    ) -> None:
        super().__init__('bag_player', context=context)
        if not rate > 0.0:
            raise ValueError(f'rate must be > 0, got {rate}')
        self.bag = Path(bag)
        if self.bag.is_file() and self.bag.suffix == '.bag':
            raise BagError(
                f'{self.bag}: a ROS 1 bag: convert it first (rosbags-convert --src {self.bag} '
                f'--dst {self.bag.with_suffix("")}) or replay it offline with swift-fdi replay'
            )
        self.reader = open_bag(self.bag)
        self.rate = float(rate)
        remap = remap or {}
        recorded = {c.topic for c in self.reader.connections}
        wanted = set(topics) if topics else recorded
        missing = sorted(wanted - recorded)
        if missing:
            raise BagError(
                f'{self.bag}: no topic {", ".join(missing)}; topics: {", ".join(sorted(recorded))}'
            )
        if clock:
            wanted.discard(CLOCK_TOPIC)
        self.connections = [c for c in self.reader.connections if c.topic in wanted]
        self.publishers_by_topic = {}
        for c in self.connections:
            if c.topic not in self.publishers_by_topic:
                self.publishers_by_topic[c.topic] = self.create_publisher(
                    message_class(c.msgtype), remap.get(c.topic, c.topic), self._qos(c)
                )
        self.clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS) if clock else None
        self.published = 0

    @staticmethod
    def _qos(conn) -> QoSProfile:
        offered = getattr(conn.ext, 'offered_qos_profiles', None)
        if offered:
            return rclpy_qos(offered[0])
        return GRAPH_TOPICS.get(conn.topic, (None, DEFAULT_QOS))[1]

    def wait_for_subscribers(self, topics: list[str], timeout_s: float) -> None:
        """Block until each of ``topics`` (recorded names) has a subscriber."""
        deadline = time.monotonic() + timeout_s
        pubs = [self.publishers_by_topic[t] for t in topics if t in self.publishers_by_topic]
        while not all(p.get_subscription_count() > 0 for p in pubs):
            if time.monotonic() > deadline:
                raise RuntimeError(f'no subscriber on {", ".join(topics)} after {timeout_s:g} s')
            time.sleep(0.02)

    def _publish_clock(self, t_ns: int) -> None:
        if self.clock_pub is not None:
            self.clock_pub.publish(cv.clock(t_ns * 1e-9))

    def _messages(self):
        """The bag's messages in time order; a damaged file is a BagError, not a traceback."""
        it = self.reader.messages(connections=self.connections)
        while True:
            try:
                item = next(it)
            except StopIteration:
                return
            except Exception as exc:  # rosbags raises several kinds for a damaged file
                raise BagError(
                    f'{self.bag}: damaged after {self.published} messages: {exc}'
                ) from None
            yield item

    def play(self, should_stop: Callable[[], bool] = lambda: False) -> int:
        """Publish the bag in time order; the number of messages published."""
        wall0 = t0 = None
        period = 1.0 / CLOCK_HZ
        last_clock = None
        for conn, t_ns, raw in self._messages():
            if should_stop():
                break
            if t0 is None:
                wall0, t0 = time.monotonic(), t_ns
            due = wall0 + (t_ns - t0) * 1e-9 / self.rate
            while (wait := due - time.monotonic()) > 0:
                time.sleep(min(wait, period))
                if last_clock is not None and wait > period:  # keep time going in gaps
                    now_ns = t0 + int((time.monotonic() - wall0) * self.rate * 1e9)
                    self._publish_clock(min(now_ns, t_ns))
            if t_ns != last_clock:
                self._publish_clock(t_ns)
                last_clock = t_ns
            self.publishers_by_topic[conn.topic].publish(bytes(raw))
            self.published += 1
        return self.published

    def destroy_node(self) -> None:
        """Close the bag (if it was opened), then the node."""
        reader = getattr(self, 'reader', None)
        if reader is not None:
            reader.close()
            self.reader = None
        super().destroy_node()
