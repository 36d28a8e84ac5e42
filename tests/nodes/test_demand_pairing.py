"""Pairing a sample with the demand it was measured under (nodes/base.DemandPairing), the rule
of the estimator and the control-response monitor: a sample waits for a demand that trails it,
goes on without one that does not come, and never waits behind a new flight. Then the
control_response node as a process over DDS, its demands trailing its samples by more than a
demand may be old: it pairs every sample and refuses none, and without demands it says so."""

from __future__ import annotations

import os

import numpy as np
from sensor_msgs.msg import Imu, JointState
from support import listen_statuses, node_process, spin_for, wait_for_subscriber
from swift_fdi.nodes.base import PAIR_WAIT_S, DemandHistory, DemandPairing
from swift_msgs_py.levels import WARN
from swift_msgs_py.names import ACTUATOR_DEMAND_TOPIC, DIAG_CONTROL_RESPONSE, IMU_FILTERED_TOPIC
from swift_msgs_py.qos import SENSOR_QOS
from swift_sim.flight import simulate
from swift_sim.scenario import Scenario

from swift_msgs_py import conversions as cv

DT_S = 0.02  # the simulator's output rate, 50 Hz


def _pairing() -> tuple[DemandHistory, DemandPairing]:
    demands = DemandHistory()
    return demands, DemandPairing(demands)


def _demand(demands: DemandHistory, t_s: float) -> None:
    assert demands.take(cv.joint_state(t_s, np.full(4, t_s)), print)


def test_a_sample_waits_for_its_trailing_demand_then_goes_in_order():
    demands, pairing = _pairing()
    _demand(demands, 0.0)
    for k in range(1, 6):  # five samples ahead of their demands
        pairing.push(k * DT_S, np.zeros(6))
        assert list(pairing.ready()) == []
    _demand(demands, 0.06)  # the demands of the first three came
    assert [round(t, 2) for t, _ in pairing.ready()] == [0.02, 0.04, 0.06]
    assert len(pairing.pending) == 2


def test_a_demand_that_does_not_come_is_given_up_after_the_wait():
    demands, pairing = _pairing()
    _demand(demands, 0.0)
    n = round(PAIR_WAIT_S / DT_S)
    for k in range(1, n + 1):
        pairing.push(k * DT_S, np.zeros(6))
    assert list(pairing.ready()) == []  # the newest is less than the wait past the oldest
    pairing.push((n + 1.5) * DT_S, np.zeros(6))
    assert [round(t, 2) for t, _ in pairing.ready()] == [0.02]


def test_time_going_back_releases_the_old_flight():
    demands, pairing = _pairing()
    _demand(demands, 100.0)
    pairing.push(100.01, np.zeros(6))
    pairing.push(100.02, np.zeros(6))
    _demand(demands, 0.0)  # a new flight: the history starts again
    pairing.push(0.01, np.zeros(6))
    assert [t for t, _ in pairing.ready()] == [100.01, 100.02]  # then 0.01 waits its own
    assert [t for t, _ in pairing.pending] == [0.01]


def test_control_response_pairs_samples_whose_demands_trail_them():
    f = simulate(Scenario(duration_s=6.0, turbulence='light', seed=671))
    lag = 8  # 0.16 s: more than a demand may be old (DEMAND_MAX_AGE_S), less than the wait
    domain = 40 + (os.getpid() + 19) % 20
    args = ('-p', 'use_sim_time:=false', '-p', 'status_period_s:=0.2')
    with node_process('control_response', *args, domain=domain) as (proc, node, ex):
        imu_pub = node.create_publisher(Imu, IMU_FILTERED_TOPIC, SENSOR_QOS)
        dem_pub = node.create_publisher(JointState, ACTUATOR_DEMAND_TOPIC, SENSOR_QOS)
        heard = listen_statuses(node, DIAG_CONTROL_RESPONSE)
        for pub in (imu_pub, dem_pub):
            wait_for_subscriber(ex, pub, 'control_response')
        # the publishers have matched the node's readers; the readers may match them a moment
        # later, and a best-effort message sent before is lost (in one fresh-clone CI run 41
        # samples were refused for want of their demand, as losing the first demands would do)
        spin_for(ex, 1.0)
        for k in range(len(f.t_s)):
            imu_pub.publish(cv.imu_msg(float(f.t_s[k]), f.imu[k]))
            if k >= lag:
                dem_pub.publish(cv.joint_state(float(f.t_s[k - lag]), f.command[k - lag]))
            spin_for(ex, 0.004)
        spin_for(ex, 0.5)
        assert heard, proc.output
        values = {kv.key: kv.value for kv in heard[-1].values}
        # none refused for want of its demand (before the pairing rule: all 297 after the
        # first demand); best effort, a few of the first messages of either stream may be
        # lost while DDS matches, and the last ``lag`` samples still wait for demands never
        # sent: hence the margins
        assert int(values['rejected_samples']) <= lag, (values, heard[-1].message)
        assert int(values['samples']) > len(f.t_s) // 2, values
        # then the demands stop: the samples are refused once they waited, and it says why
        t0 = float(f.t_s[-1])
        for k in range(1, 100):
            imu_pub.publish(cv.imu_msg(t0 + k * DT_S, f.imu[-1]))
            spin_for(ex, 0.01)
        spin_for(ex, 0.5)
        last = heard[-1]
        assert cv.status_level(last) == WARN and 'no surface demand' in last.message, last
    assert proc.returncode == 0, proc.output
