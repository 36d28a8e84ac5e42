"""The isolator believes the detectors, not anyone on /diagnostics: a fake "elevator
actuator" ERROR published there by another node leaves it at "no fault to isolate"; the same
status on the detectors' own topic starts an isolation."""

from __future__ import annotations

import os
import time

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from sensor_msgs.msg import Imu
from support import listen_statuses, node_process, spin_for
from swift_msgs_py.levels import ERROR, OK, STALE
from swift_msgs_py.names import (
    DETECTOR_STATUS_TOPIC,
    DIAG_ELEVATOR,
    DIAG_ISOLATION,
    DIAGNOSTICS_TOPIC,
    IMU_FILTERED_TOPIC,
)
from swift_msgs_py.qos import DIAGNOSTICS_QOS, SENSOR_QOS

from swift_msgs_py import conversions as cv


def test_a_spoofed_detector_status_on_diagnostics_is_no_detection():
    domain = 40 + (os.getpid() + 17) % 20
    with node_process('fault_isolator', domain=domain) as (proc, node, ex):
        diag = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS)
        feed = node.create_publisher(DiagnosticArray, DETECTOR_STATUS_TOPIC, DIAGNOSTICS_QOS)
        imu = node.create_publisher(Imu, IMU_FILTERED_TOPIC, SENSOR_QOS)
        statuses = listen_statuses(node, DIAG_ISOLATION)
        rng = np.random.default_rng(0)
        fault = cv.status_array(0.0, DIAG_ELEVATOR, 'swift/elevator', ERROR, 'fault', {})

        def spin(seconds: float, pub) -> None:
            def each() -> None:
                pub.publish(fault)
                row = [0.3, 0, -9.8, 0, 0, 0] + 0.05 * rng.standard_normal(6)
                imu.publish(cv.imu_msg(time.monotonic(), row))

            spin_for(ex, seconds, each)
            heard[:] = [(cv.status_level(s), s.message) for s in statuses]

        heard: list = []

        deadline = time.monotonic() + 30
        while not statuses and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        while feed.get_subscription_count() < 1 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        assert statuses, proc.output if proc.poll() is not None else 'no isolator status'
        spin(2.0, diag)  # the spoof
        assert all(level == OK for level, _ in heard), heard[-5:]
        assert heard[-1][1] == 'no fault to isolate'
        spin(2.0, feed)  # the detector's own topic
        assert any('reported by elevator' in msg for _, msg in heard), heard[-5:]
    assert proc.returncode == 0, proc.output


def test_a_detector_that_dies_in_error_turns_the_isolator_stale():
    """The elevator detector reports ERROR, then falls silent (its process died): within
    reporter_timeout (1.5 s) plus a timer tick the isolator no longer says ERROR but STALE,
    naming the silent reporter; when it reports again, the isolation resumes."""
    domain = 40 + (os.getpid() + 19) % 20
    with node_process('fault_isolator', domain=domain) as (proc, node, ex):
        feed = node.create_publisher(DiagnosticArray, DETECTOR_STATUS_TOPIC, DIAGNOSTICS_QOS)
        imu = node.create_publisher(Imu, IMU_FILTERED_TOPIC, SENSOR_QOS)
        statuses = listen_statuses(node, DIAG_ISOLATION)
        rng = np.random.default_rng(1)
        fault = cv.status_array(0.0, DIAG_ELEVATOR, 'swift/elevator', ERROR, 'fault', {})

        def each(report: bool):
            def go() -> None:
                if report:
                    feed.publish(fault)
                row = [0.3, 0, -9.8, 0, 0, 0] + 0.05 * rng.standard_normal(6)
                imu.publish(cv.imu_msg(time.monotonic(), row))

            return go

        deadline = time.monotonic() + 30
        while feed.get_subscription_count() < 1 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        spin_for(ex, 2.0, each(True))
        assert cv.status_level(statuses[-1]) == ERROR, [s.message for s in statuses][-5:]
        died = time.monotonic()
        stale_at = None
        end = died + 5.0
        while time.monotonic() < end and stale_at is None:
            each(False)()
            ex.spin_once(timeout_sec=0.05)
            if statuses and cv.status_level(statuses[-1]) == STALE:
                stale_at = time.monotonic() - died
        assert stale_at is not None and stale_at <= 2.0, [s.message for s in statuses][-5:]
        assert 'no status from elevator' in statuses[-1].message
        print(f'stale_reported_s {stale_at:.2f}')
        spin_for(ex, 1.0, each(True))
        assert cv.status_level(statuses[-1]) == ERROR  # it is back, and still says fault
    assert proc.returncode == 0, proc.output
