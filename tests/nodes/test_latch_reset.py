"""A live detector latches a confirmed fault after its evidence is gone, and `swift-fdi reset`
(the nodes' ~/reset service, std_srvs/Trigger) releases it."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys
import time

from support import listen_statuses, node_process, spin_for

BIN = Path(sys.executable).parent


def test_a_latched_fault_holds_until_swift_fdi_reset_releases_it():
    from sensor_msgs.msg import Imu
    from swift_msgs_py.levels import ERROR, OK
    from swift_msgs_py.names import IMU_FILTERED_TOPIC
    from swift_msgs_py.qos import SENSOR_QOS

    from swift_msgs_py import conversions as cv

    domain = 200 + os.getpid() % 30
    args = ['-r', '__node:=det', '-p', 'status_period_s:=0.2', '-p', 'persistence:=5']
    with node_process('svm_detector', *args, domain=domain) as (proc, node, ex):
        statuses = listen_statuses(node, 'elevator actuator')
        pub = node.create_publisher(Imu, IMU_FILTERED_TOPIC, SENSOR_QOS)
        k, faulty = 0, True

        def sample() -> None:  # filtered samples (FLU) at about 50 Hz
            nonlocal k
            msg = Imu()
            msg.header.stamp = cv.to_stamp(10.0 + 0.02 * k)
            msg.header.frame_id = 'base_link'
            msg.linear_acceleration.z = 9.81  # the specific force of level flight
            if faulty:  # what the shipped elevator model calls a fault (P > 0.99)
                msg.linear_acceleration.x, msg.angular_velocity.y = 1.0, 0.3
            pub.publish(msg)
            k += 1
            time.sleep(0.02)

        def latest():
            return cv.status_level(statuses[-1]) if statuses else None

        end = time.monotonic() + 30.0
        while latest() != ERROR and time.monotonic() < end:
            spin_for(ex, 0.1, sample)
        assert latest() == ERROR, [cv.status_values(s) for s in statuses[-1:]]
        faulty = False  # the evidence goes: trim samples, P(fault) about 1e-25
        statuses.clear()
        spin_for(ex, 1.5, sample)
        assert statuses and all(cv.status_level(s) == ERROR for s in statuses)
        assert float(cv.status_values(statuses[-1])['p_fault']) < 1e-6
        values = cv.status_values(statuses[-1])
        assert 'latched since' in statuses[-1].message and values['latched_since'] != ''
        since = values['latched_since']

        # the user's reset, samples still flowing meanwhile
        env = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
        reset = subprocess.Popen(
            [str(BIN / 'swift-fdi'), 'reset', '--timeout', '20'],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        while reset.poll() is None:
            spin_for(ex, 0.1, sample)
        out, err = reset.communicate()
        assert reset.returncode == 0, err
        assert f'det: released the alarm of {float(since):.2f} s' in out, out
        statuses.clear()
        spin_for(ex, 1.0, sample)
        assert statuses and cv.status_level(statuses[-1]) == OK, statuses[-1].message
        assert cv.status_values(statuses[-1])['latched_since'] == ''
        assert proc.poll() is None  # the node runs on


def test_swift_fdi_reset_without_a_graph_says_so_in_one_line():
    env = {**os.environ, 'ROS_DOMAIN_ID': str(230 + os.getpid() % 2)}
    r = subprocess.run(
        [str(BIN / 'swift-fdi'), 'reset', '--timeout', '1'],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and 'no monitor in namespace / offers ~/reset' in lines[0], r.stderr
