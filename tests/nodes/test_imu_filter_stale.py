"""The imu_filter says STALE before its first sample and after its input stops, on the
steady clock: a dead simulator stops sim time, so a sim-time check would never fire."""

from __future__ import annotations

import os
import time

from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import Imu
from support import node_process
from swift_msgs_py.levels import OK, STALE
from swift_msgs_py.names import DIAG_IMU_FILTER, IMU_TOPIC
from swift_msgs_py.qos import DIAGNOSTICS_QOS, SENSOR_QOS

from swift_msgs_py import conversions as cv


def _listen(node, name: str) -> list:
    heard = []
    node.create_subscription(
        DiagnosticArray,
        '/diagnostics',
        lambda m: heard.extend(s for s in m.status if s.name == name),
        DIAGNOSTICS_QOS,
    )
    return heard


def _spin(ex, seconds: float, each=None) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if each is not None:
            each()
        ex.spin_once(timeout_sec=0.05)


def test_the_imu_filter_says_stale_when_its_input_stops():
    domain = 40 + (os.getpid() + 7) % 20
    with node_process('imu_filter', '-p', 'stale_after:=1.0', domain=domain) as (proc, node, ex):
        pub = node.create_publisher(Imu, IMU_TOPIC, SENSOR_QOS)
        heard = _listen(node, DIAG_IMU_FILTER)

        def sample() -> None:
            msg = Imu()
            msg.header.frame_id = 'base_link'
            msg.header.stamp = node.get_clock().now().to_msg()
            msg.orientation_covariance[0] = -1.0
            msg.linear_acceleration.z = 9.81
            pub.publish(msg)

        deadline = time.monotonic() + 30
        while not heard and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        assert heard and cv.status_level(heard[-1]) == STALE, [s.message for s in heard]
        assert 'no input yet' in heard[-1].message
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        _spin(ex, 2.5, sample)
        assert cv.status_level(heard[-1]) == OK, [s.message for s in heard]
        heard.clear()
        _spin(ex, 2.5)
        assert cv.status_level(heard[-1]) == STALE
        assert 'no input for more than 1 s' in heard[-1].message
    assert proc.returncode == 0, proc.output
