"""The composed process's bus, with real rclpy nodes: a local topic reaches the process's
subscribers by a call (the same message object) and still goes out over DDS; an outside
topic is received once for the process and fanned out."""

from __future__ import annotations

import os
import time

import rclpy
from rclpy.node import Node
from std_msgs.msg import String
from swift_msgs_py.in_process import InProcessBus
from swift_msgs_py.qos import SENSOR_QOS, SENSOR_SUBSCRIBER_QOS


def _spin(nodes, ctx, until, timeout_s=10.0) -> bool:
    ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
    for n in nodes:
        ex.add_node(n)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not until():
        ex.spin_once(timeout_sec=0.05)
    ex.shutdown()
    return until()


def test_local_topics_by_call_outside_topics_once():
    domain = 200 + os.getpid() % 30
    inside, outside = rclpy.Context(), rclpy.Context()
    rclpy.init(context=inside, domain_id=domain)
    rclpy.init(context=outside, domain_id=domain)
    try:
        owner = Node('container', context=inside)
        producer = Node('producer', context=inside)
        consumer = Node('consumer', context=inside)
        bus = InProcessBus(owner, {'/local'})
        pub = bus.publisher(producer, String, 'local', SENSOR_QOS)
        got_local: list = []
        handle = bus.subscribe(consumer, String, 'local', got_local.append, SENSOR_SUBSCRIBER_QOS)
        a: list = []
        b: list = []
        bus.subscribe(consumer, String, 'remote', a.append, SENSOR_SUBSCRIBER_QOS)
        bus.subscribe(producer, String, 'remote', b.append, SENSOR_SUBSCRIBER_QOS)
        # the local topic has no DDS subscription in the process; the outside one has one
        assert owner.count_subscribers('/local') == 0
        assert len(list(owner.subscriptions)) == 1

        far = Node('far', context=outside)
        heard_far: list = []
        far.create_subscription(String, '/local', heard_far.append, SENSOR_SUBSCRIBER_QOS)
        remote_pub = far.create_publisher(String, '/remote', SENSOR_QOS)

        sent: list = []

        def local_sent_and_heard() -> bool:
            sent.append(String(data='x'))
            pub.publish(sent[-1])  # best effort: repeated until the far side has matched
            return _spin([far], outside, lambda: heard_far, timeout_s=0.2)

        deadline = time.monotonic() + 10
        while not local_sent_and_heard() and time.monotonic() < deadline:
            pass
        assert heard_far and heard_far[0].data == 'x'  # over DDS
        # and by a call, every one, the same objects
        assert len(got_local) == len(sent)
        assert all(g is m for g, m in zip(got_local, sent, strict=True))

        def sent_and_heard() -> bool:
            remote_pub.publish(String(data='y'))
            return _spin([owner], inside, lambda: a and b, timeout_s=0.2)

        deadline = time.monotonic() + 10
        while not sent_and_heard() and time.monotonic() < deadline:
            pass
        assert a and b and a[0] is b[0], (a, b)  # one reception, handed to both

        bus.unsubscribe(handle)
        pub.publish(String(data='z'))
        assert len(got_local) == len(sent)
    finally:
        rclpy.try_shutdown(context=inside)
        rclpy.try_shutdown(context=outside)
