"""The effectiveness_estimator node as a process over DDS: fed a recorded closed-loop flight
(IMU and demands stamped alike) it finds the fault, names it and publishes its estimates;
without demands, or with garbage from the IMU, it says WARN and never ERROR."""

from __future__ import annotations

import os
import time

import numpy as np
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray
from support import listen_statuses, node_process, spin_for, wait_for_subscriber
from swift_fdi.scorecard.protocol import Condition, FaultCell, FlightSpec
from swift_msgs_py.levels import ERROR, WARN
from swift_msgs_py.names import (
    ACTUATOR_DEMAND_TOPIC,
    DETECTOR_STATUS_TOPIC,
    DIAG_EFFECTIVENESS,
    EFFECTIVENESS_TOPIC,
    IMU_TOPIC,
)
from swift_msgs_py.qos import SENSOR_QOS, SENSOR_SUBSCRIBER_QOS
from swift_sim.flight import simulate

from swift_msgs_py import conversions as cv

T_F = 20.0


def test_fed_a_flight_it_finds_names_and_publishes():
    spec = FlightSpec(
        0,
        Condition('light', 'pilot', 15.0),
        FaultCell('elevator', 'loe', 0.5),
        670,
        T_F,
        1.0,
        30.0,
    )
    f = simulate(spec.scenario())
    domain = 40 + (os.getpid() + 13) % 20
    args = ('-p', 'turbulence:=light', '-p', 'use_sim_time:=false')
    with node_process('effectiveness_estimator', *args, domain=domain) as (proc, node, ex):
        imu_pub = node.create_publisher(Imu, IMU_TOPIC, SENSOR_QOS)
        dem_pub = node.create_publisher(JointState, ACTUATOR_DEMAND_TOPIC, SENSOR_QOS)
        heard = listen_statuses(node, DIAG_EFFECTIVENESS)
        feed = listen_statuses(node, DIAG_EFFECTIVENESS, DETECTOR_STATUS_TOPIC)
        estimates = []
        node.create_subscription(
            Float64MultiArray, EFFECTIVENESS_TOPIC, estimates.append, SENSOR_SUBSCRIBER_QOS
        )
        wait_for_subscriber(ex, imu_pub, 'the estimator')
        wait_for_subscriber(ex, dem_pub, 'the estimator')
        for k in range(len(f.t_s)):  # 5x real time, in the order the simulator publishes
            imu_pub.publish(cv.imu_msg(float(f.t_s[k]), f.imu[k]))
            dem_pub.publish(cv.joint_state(float(f.t_s[k]), f.command[k]))
            spin_for(ex, 0.004)
        spin_for(ex, 1.5)
        errors = [s for s in heard if cv.status_level(s) == ERROR]
        assert errors, [s.message for s in heard][-10:]
        values = {kv.key: kv.value for kv in errors[0].values}
        assert T_F <= float(values['fault_detected_at']) <= T_F + 2.0, values
        assert values['isolated_surface'] == 'elevator' and 'elevator' in errors[0].message
        last = {kv.key: kv.value for kv in errors[-1].values}  # (then STALE: input stopped)
        assert last['fault_kind'] == 'loe' and abs(float(last['loe_estimate']) - 0.5) <= 0.1
        assert any(cv.status_level(s) == ERROR for s in feed)  # the isolator's feed too
        assert len(estimates) > 0.9 * len(f.t_s)  # one per sample (best effort: a few lost)
        dims = [d.label for d in estimates[-1].layout.dim]
        assert dims == ['surface (elevator,aileron)', 'effectiveness,std']
        assert abs(estimates[-1].data[0] - 0.5) <= 0.1 and estimates[-1].data[2] > 0.95
    assert proc.returncode == 0, proc.output


def test_without_demands_or_with_garbage_it_warns_and_never_alarms():
    domain = 40 + (os.getpid() + 17) % 20
    args = ('-p', 'use_sim_time:=false')
    with node_process('effectiveness_estimator', *args, domain=domain) as (proc, node, ex):
        imu_pub = node.create_publisher(Imu, IMU_TOPIC, SENSOR_QOS)
        heard = listen_statuses(node, DIAG_EFFECTIVENESS)
        wait_for_subscriber(ex, imu_pub, 'the estimator')
        rng = np.random.default_rng(1)
        t0 = time.monotonic()

        def sample(garbage: bool = False):
            row = rng.normal(0.0, 0.01, 6) + np.array([0, 0, -9.81, 0, 0, 0])
            if garbage:
                row = np.array([1e6, 0.0, 0.0, 1e3, 0.0, 0.0])
            imu_pub.publish(cv.imu_msg(time.monotonic() - t0, row))

        spin_for(ex, 2.0, sample)
        assert heard and cv.status_level(heard[-1]) == WARN, [s.message for s in heard]
        assert 'no surface demand' in heard[-1].message
        spin_for(ex, 2.0, lambda: sample(garbage=True))
        assert cv.status_level(heard[-1]) == WARN and 'implausible' in heard[-1].message
        assert not any(cv.status_level(s) == ERROR for s in heard)
    assert proc.returncode == 0, proc.output
