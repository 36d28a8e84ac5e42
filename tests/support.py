"""Helpers the tests share: a serialized Imu and a bag of them, a known ARX record, one
node executable run as its own process beside a test-side rclpy node in its own domain, and
that node's listening and spinning."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
import os
from pathlib import Path
import subprocess
import sys
import time

import numpy as np
from swift_msgs_py.bags import TYPESTORE, BagWriter
from swift_msgs_py.names import IMU_TOPIC, status_task

T = TYPESTORE.types


def imu_cdr(t_ns: int, row_flu, frame: str = 'base_link') -> bytes:
    """A serialized Kilted Imu (FLU values as given)."""
    V3, z = T['geometry_msgs/msg/Vector3'], np.zeros(9)
    header = T['std_msgs/msg/Header'](
        T['builtin_interfaces/msg/Time'](t_ns // 10**9, t_ns % 10**9), frame
    )
    msg = T['sensor_msgs/msg/Imu'](
        header,
        T['geometry_msgs/msg/Quaternion'](0, 0, 0, 1),
        z,
        V3(*row_flu[3:]),
        z,
        V3(*row_flu[:3]),
        z,
    )
    return TYPESTORE.serialize_cdr(msg, 'sensor_msgs/msg/Imu')


def write_imu_bag(path: Path, t_s, rows=None, frame='base_link', storage='mcap', **kw) -> Path:
    if rows is None:  # a live sensor: gravity, and noise (a constant stream reads as frozen)
        scale = np.array([0.1, 0.1, 0.1, 0.01, 0.01, 0.01])
        noise = np.random.default_rng(0).standard_normal((len(t_s), 6)) * scale
        rows = np.tile([0.5, 0.0, 9.8, 0.0, 0.0, 0.0], (len(t_s), 1)) + noise
    with BagWriter(path, [IMU_TOPIC], storage, **kw) as w:
        for t, r in zip(t_s, rows, strict=True):
            w.write(IMU_TOPIC, int(round(t * 1e9)), imu_cdr(int(round(t * 1e9)), r, frame))
    return path


def arx_record(n: int, gain_after: float = 1.0, change_at: int | None = None, seed: int = 0):
    """u: a random binary command; y: y_k = 0.8 y_{k-1} + g 0.2 u_{k-1} + 0.05 + noise."""
    rng = np.random.default_rng(seed)
    u = np.repeat(rng.choice([-1.0, 1.0], size=n // 10 + 1), 10)[:n]
    y = np.zeros(n)
    for k in range(1, n):
        g = gain_after if change_at is not None and k >= change_at else 1.0
        y[k] = 0.8 * y[k - 1] + 0.2 * g * u[k - 1] + 0.05 + 0.002 * rng.standard_normal()
    return u, y


BIN = Path(sys.executable).parent


@contextmanager
def node_process(exe: str, *ros_args: str, domain: int) -> Iterator[tuple]:
    """Run ``exe --ros-args *ros_args`` in DDS domain ``domain`` beside a test-side node;
    yields (process, node, executor). On exit the node is shut down and the process is
    sent SIGTERM; its output is ``process.output`` and its status ``process.returncode``."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
    proc = subprocess.Popen(
        [str(BIN / exe), '--ros-args', *ros_args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node('test_client', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        yield proc, node, ex
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        proc.terminate()
        proc.output, _ = proc.communicate(timeout=10)


#: A query unanswered this long (wall s) is sent again (see :func:`call`).
RESEND_AFTER_S = 2.0


def call(ex, client, request, idempotent: bool = False):
    """A service call answered within 10 s, or an AssertionError naming the service.

    wait_for_service says the server exists, not that it has matched this client's reply
    reader: on a loaded machine the first answer can be lost to that DDS discovery race
    (seen once for a lifecycle get_state in a full run). An ``idempotent`` request (a query)
    is then sent again every RESEND_AFTER_S, as GraphObserver.inject does; a state change is
    sent once."""
    deadline = time.monotonic() + 10.0
    while True:
        future = client.call_async(request)
        wait_s = deadline - time.monotonic()
        if idempotent:
            wait_s = min(wait_s, RESEND_AFTER_S)
        ex.spin_until_future_complete(future, timeout_sec=max(wait_s, 0.0))
        if future.done() or time.monotonic() >= deadline:
            break
        client.remove_pending_request(future)
    assert future.done(), f'no answer from {client.srv_name}'
    return future.result()


def listen_statuses(node, name: str, topic: str = '/diagnostics') -> list:
    """The DiagnosticStatus messages named ``name`` that ``node`` hears on ``topic``, in a
    list that grows as they come."""
    from diagnostic_msgs.msg import DiagnosticArray
    from swift_msgs_py.qos import DIAGNOSTICS_QOS

    heard: list = []
    node.create_subscription(
        DiagnosticArray,
        topic,
        lambda m: heard.extend(s for s in m.status if status_task(s.name) == name),
        DIAGNOSTICS_QOS,
    )
    return heard


def spin_for(ex, seconds: float, each=None) -> None:
    """Spin ``ex`` for ``seconds`` of wall time, calling ``each()`` before every spin."""
    end = time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0.0:
        if each is not None:
            each()
        ex.spin_once(timeout_sec=min(left, 0.05))  # never past the end: a short spin is short


def live_transitions(bag: Path) -> dict[str, list[tuple[float, int]]]:
    """(stamp s, new level) of each monitor's level changes, from the recorded /diagnostics."""
    from rosbags.highlevel import AnyReader
    from swift_msgs_py.bags import TYPESTORE
    from swift_msgs_py.names import DIAGNOSTICS_TOPIC

    out: dict[str, list[tuple[float, int]]] = {}
    with AnyReader([bag], default_typestore=TYPESTORE) as r:
        conns = [c for c in r.connections if c.topic == DIAGNOSTICS_TOPIC]
        for c, _, raw in r.messages(connections=conns):
            msg = r.deserialize(raw, c.msgtype)
            t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            for st in msg.status:
                seen = out.setdefault(status_task(st.name), [])
                if not seen or seen[-1][1] != st.level:
                    seen.append((round(t, 6), int(st.level)))
    return out


def wait_for_subscriber(ex, pub, who: str, deadline_s: float = 30.0) -> None:
    """Spin ``ex`` until publisher ``pub`` has a subscriber (the node under test, ``who``,
    has subscribed), failing after ``deadline_s``."""
    end = time.monotonic() + deadline_s
    while pub.get_subscription_count() < 1 and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.1)
    assert pub.get_subscription_count() >= 1, f'{who} never subscribed'
