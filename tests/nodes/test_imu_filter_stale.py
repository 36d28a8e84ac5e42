"""The imu_filter says STALE before its first sample and after its input stops, on the
steady clock: a dead simulator stops sim time, so a sim-time check would never fire. Garbage
from the sensor (beyond its range, all zero) makes it say ERROR "IMU implausible" and pass
nothing on: the monitors downstream never see it."""

from __future__ import annotations

import os
import time

import numpy as np
from sensor_msgs.msg import Imu
from support import listen_statuses, node_process, spin_for
from swift_msgs_py.levels import ERROR, OK, STALE
from swift_msgs_py.names import DIAG_IMU_FILTER, IMU_FILTERED_TOPIC, IMU_TOPIC
from swift_msgs_py.qos import SENSOR_QOS

from swift_msgs_py import conversions as cv


def test_the_imu_filter_says_stale_when_its_input_stops():
    domain = 40 + (os.getpid() + 7) % 20
    with node_process('imu_filter', '-p', 'stale_after:=1.0', domain=domain) as (proc, node, ex):
        pub = node.create_publisher(Imu, IMU_TOPIC, SENSOR_QOS)
        heard = listen_statuses(node, DIAG_IMU_FILTER)

        rng = np.random.default_rng(0)

        def sample() -> None:
            msg = Imu()
            msg.header.frame_id = 'base_link'
            msg.header.stamp = node.get_clock().now().to_msg()
            msg.orientation_covariance[0] = -1.0
            msg.linear_acceleration.z = 9.81 + 0.1 * rng.standard_normal()  # a live sensor
            msg.angular_velocity.x = 0.01 * rng.standard_normal()
            pub.publish(msg)

        deadline = time.monotonic() + 30
        while not heard and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        assert heard and cv.status_level(heard[-1]) == STALE, [s.message for s in heard]
        assert 'no input yet' in heard[-1].message
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        spin_for(ex, 2.5, sample)
        assert cv.status_level(heard[-1]) == OK, [s.message for s in heard]
        heard.clear()
        spin_for(ex, 2.5)
        assert cv.status_level(heard[-1]) == STALE
        assert 'no input for more than 1 s' in heard[-1].message
    assert proc.returncode == 0, proc.output


def test_garbage_from_the_sensor_is_an_imu_error_and_never_reaches_the_monitors():
    domain = 40 + (os.getpid() + 11) % 20
    with node_process('imu_filter', domain=domain) as (proc, node, ex):
        pub = node.create_publisher(Imu, IMU_TOPIC, SENSOR_QOS)
        heard = listen_statuses(node, DIAG_IMU_FILTER)
        passed = []
        node.create_subscription(Imu, IMU_FILTERED_TOPIC, passed.append, SENSOR_QOS)

        def garbage(accel: float) -> None:
            msg = Imu()
            msg.header.frame_id = 'base_link'
            msg.header.stamp = node.get_clock().now().to_msg()
            msg.orientation_covariance[0] = -1.0
            msg.linear_acceleration.x = accel
            pub.publish(msg)

        deadline = time.monotonic() + 30
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        for accel, why in ((1e6, 'out of range'), (0.0, 'dead sensor')):
            heard.clear()
            spin_for(ex, 2.5, lambda a=accel: garbage(a))
            errors = [s for s in heard if cv.status_level(s) == ERROR]
            assert errors and why in errors[-1].message, [s.message for s in heard]
            assert 'IMU implausible' in errors[-1].message
        assert not passed  # nothing went on to the monitors
    assert proc.returncode == 0, proc.output
