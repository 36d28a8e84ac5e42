"""A detector that stops reporting is noticed where its status is consumed: the isolator,
fed a detector's ERROR that then falls silent, stops believing it within its
``detector_stale_after`` (steady clock, so a stopped sim clock does not hide it) and says
WARN, never an alarm."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
import rclpy
from rclpy.executors import SingleThreadedExecutor
from swift_msgs_py.levels import ERROR, OK, STALE, WARN
from swift_msgs_py.names import DIAG_ELEVATOR, DIAG_ISOLATION
from swift_msgs_py.qos import DIAGNOSTICS_QOS

from swift_msgs_py import conversions as cv

BIN = Path(sys.executable).parent


def test_the_isolator_notices_a_silent_detector():
    domain = 40 + os.getpid() % 20
    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
    cmd = [str(BIN / 'fault_isolator'), '--ros-args', '-p', 'detector_stale_after:=1.0']
    cmd += ['-p', 'status_period_s:=0.2']
    proc = subprocess.Popen(
        cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node('fake_detector', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    pub = node.create_publisher(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
    iso = []
    node.create_subscription(
        DiagnosticArray,
        '/diagnostics',
        lambda m: iso.extend(s for s in m.status if s.name == DIAG_ISOLATION),
        DIAGNOSTICS_QOS,
    )

    def spin(seconds: float, publish: bool) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if publish:
                pub.publish(
                    cv.status_array(0.0, DIAG_ELEVATOR, 'swift/elevator', ERROR, 'fault', {})
                )
            ex.spin_once(timeout_sec=0.1)

    try:
        deadline = time.monotonic() + 30
        while pub.get_subscription_count() < 2 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)  # the isolator's subscription, and ours
        spin(2.0, publish=True)
        believed = [s for s in iso if 'reported by elevator' in s.message]
        assert believed, [s.message for s in iso]
        iso.clear()
        spin(2.5, publish=False)
        last = iso[-1]
        assert cv.status_level(last) == WARN and 'no status from the elevator' in last.message
        values = {kv.key: kv.value for kv in last.values}
        assert values['silent_detectors'] == 'elevator' and values['reported_by'] == ''
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        proc.terminate()
        out, _ = proc.communicate(timeout=10)
    assert proc.returncode == 0, out


def test_the_imu_filter_says_stale_when_its_input_stops():
    """Before any sample and after the IMU stops, on the wall clock (a dead simulator stops
    sim time, so a sim-time check would never fire)."""
    from sensor_msgs.msg import Imu
    from swift_msgs_py.names import DIAG_IMU_FILTER, IMU_TOPIC
    from swift_msgs_py.qos import SENSOR_QOS

    domain = 40 + (os.getpid() + 7) % 20
    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
    proc = subprocess.Popen(
        [str(BIN / 'imu_filter'), '--ros-args', '-p', 'stale_after:=1.0'],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node('imu_source', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    pub = node.create_publisher(Imu, IMU_TOPIC, SENSOR_QOS)
    heard = []
    node.create_subscription(
        DiagnosticArray,
        '/diagnostics',
        lambda m: heard.extend(s for s in m.status if s.name == DIAG_IMU_FILTER),
        DIAGNOSTICS_QOS,
    )

    def spin(seconds: float, imu: bool) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if imu:
                msg = Imu()
                msg.header.frame_id = 'base_link'
                msg.header.stamp = node.get_clock().now().to_msg()
                msg.orientation_covariance[0] = -1.0
                msg.linear_acceleration.z = 9.81
                pub.publish(msg)
            ex.spin_once(timeout_sec=0.02)

    try:
        deadline = time.monotonic() + 30
        while not heard and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        assert heard and cv.status_level(heard[-1]) == STALE, [s.message for s in heard]
        assert 'no input yet' in heard[-1].message
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        spin(2.5, imu=True)
        assert cv.status_level(heard[-1]) == OK, [s.message for s in heard]
        heard.clear()
        spin(2.5, imu=False)
        assert cv.status_level(heard[-1]) == STALE
        assert 'no input for more than 1 s' in heard[-1].message
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        proc.terminate()
        out, _ = proc.communicate(timeout=10)
    assert proc.returncode == 0, out
