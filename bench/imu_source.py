"""The publisher of bench/graph_latency.py, in its own process: Imu samples on /swift/imu at a
fixed rate, each stamped with the wall clock (CLOCK_REALTIME, ns) at its publication, so the
receiver computes the latency from the stamp alone.

Run: ``imu_source.py RATE_HZ SECONDS``; waits for a subscriber first; prints the count sent.
"""

from __future__ import annotations

import sys
import time

import numpy as np
import rclpy
from rclpy.node import Node
from sensor_msgs.msg import Imu
from swift_msgs_py.names import IMU_TOPIC
from swift_msgs_py.qos import SENSOR_QOS

from swift_msgs_py import conversions as cv


def main() -> None:
    rate_hz, seconds = float(sys.argv[1]), float(sys.argv[2])
    rclpy.init()
    node = Node('bench_imu_source')
    pub = node.create_publisher(Imu, IMU_TOPIC, SENSOR_QOS)
    deadline = time.monotonic() + 30
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(2.0)  # the rest of the chain discovers itself
    # a second of warm-up samples, stamped before 1970-01-01T00:00:01 (the receiver skips them)
    for i in range(int(rate_hz)):
        msg = cv.imu_msg(i / rate_hz / 1e3, np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0]))
        pub.publish(msg)
        time.sleep(1.0 / rate_hz)
    rng = np.random.default_rng(0)
    row = np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0])
    period = 1.0 / rate_hz
    n = int(rate_hz * seconds)
    t0 = time.perf_counter()
    for i in range(n):
        wait = t0 + i * period - time.perf_counter()
        if wait > 0:
            time.sleep(wait)
        msg = cv.imu_msg(0.0, row + rng.normal(0.0, 0.01, 6))
        stamp = time.time_ns()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        pub.publish(msg)
    print(n, flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
