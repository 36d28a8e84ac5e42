"""The composed monitor process (monitor_container): the same nodes, names, topics and
statuses as a process each, with the filtered samples and detector statuses handed on inside
the process; and its bad input refused in one line."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import pytest
import rclpy
from sensor_msgs.msg import Imu
from swift_fdi.live.demo import first_error
from swift_fdi.live.graph import GraphObserver, LaunchedGraph, sil_launch_file
from swift_fdi.nodes.monitor_container_node import MONITORS, check_monitors
from swift_msgs_py.in_process import own_ros_args
from swift_msgs_py.levels import ERROR
from swift_msgs_py.names import (
    DIAG_AILERON,
    DIAG_CONTROL_RESPONSE,
    DIAG_EFFECTIVENESS,
    DIAG_ELEVATOR,
    DIAG_IMU_FILTER,
    DIAG_ISOLATION,
    DIAG_SIMULATOR,
    DIAGNOSTICS_TOPIC,
    IMU_FILTERED_TOPIC,
)
from swift_msgs_py.qos import DIAGNOSTICS_QOS, SENSOR_SUBSCRIBER_QOS

BIN = Path(sys.executable).parent
FAULT_AT_S = 40.0


def test_own_ros_args_keep_everything_but_the_node_name():
    argv = ['x', '--ros-args', '-r', '__node:=mc', '-r', '/clock:=clock', '-p', 'a:=1', '--',
            'other', '--ros-args', '--params-file', 'f.yaml', '-r', '__ns:=/uav1']  # fmt: skip
    got = own_ros_args(argv)
    assert got == ['-r', '/clock:=clock', '-p', 'a:=1', '--params-file', 'f.yaml', '-r',
                   '__ns:=/uav1']  # fmt: skip


def test_monitors_are_checked_and_built_in_order():
    assert check_monitors(['fault_isolator', 'imu_filter']) == ['imu_filter', 'fault_isolator']
    with pytest.raises(ValueError, match='rudder'):
        check_monitors(['imu_filter', 'rudder_detector'])
    with pytest.raises(ValueError, match='once'):
        check_monitors(['imu_filter', 'imu_filter'])
    with pytest.raises(ValueError, match='at least one'):
        check_monitors([])


@pytest.mark.parametrize(
    ('cmd', 'words'),
    [
        (['monitor_container', '--ros-args', '-p', 'monitors:=[imu_filter, flap_detector]'],
         'flap_detector'),
        (['swift-launch', 'swift_fdi', 'fdi.launch.xml', 'composed:=maybe'], 'composed'),
    ],
)  # fmt: skip
def test_bad_composition_is_refused_in_one_line(cmd, words):
    env = {**os.environ, 'ROS_DOMAIN_ID': str(150 + os.getpid() % 50)}
    r = subprocess.run(
        [str(BIN / cmd[0]), *cmd[1:]], env=env, capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 2, r.stdout + r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], r.stderr


@pytest.mark.slow
def test_composed_graph_finds_an_elevator_loe_and_publishes_what_the_nodes_do(tmp_path):
    domain = 100 + os.getpid() % 40
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    obs = GraphObserver(context=ctx, name='test_observer', follow_clock=True)
    names: set[str] = set()
    filtered: list[float] = []
    obs.create_subscription(
        DiagnosticArray,
        DIAGNOSTICS_TOPIC,
        lambda m: names.update(s.name for s in m.status),
        DIAGNOSTICS_QOS,
    )
    obs.create_subscription(
        Imu, IMU_FILTERED_TOPIC, lambda m: filtered.append(obs.sim_time_s), SENSOR_SUBSCRIBER_QOS
    )
    args = {
        'composed': 'true',
        # 3x real time: at 5x the 2-core machine fell behind, refused samples (no demand
        # stamped alike) and the estimator once raised a false alarm before the fault
        'real_time_factor': 3.0,
        'seed': 4,
        'wait_for_imu_subscribers': 1,  # the container's one subscription
    }
    log = tmp_path / 'graph.log'
    g = LaunchedGraph(sil_launch_file(), args, log_path=log, env={'ROS_DOMAIN_ID': str(domain)})
    g.start()
    try:
        up = obs.spin_until(lambda: obs.latest(DIAG_EFFECTIVENESS) or not g.alive(), 90)
        assert up and g.alive(), g.log()[-3000:]
        results = obs.inject('elevator', 0.5, FAULT_AT_S)
        assert all(ok for ok, _ in results), results
        end = FAULT_AT_S + 8.0
        assert obs.spin_until(lambda: obs.sim_time_s >= end, 120), g.log()[-3000:]
        obs.spin_for(1.0)
    finally:
        code = g.stop()
        obs.destroy_node()
        rclpy.try_shutdown(context=ctx)
    text = log.read_text()
    assert code == 0, text[-3000:]
    # one monitor process, not six
    assert 'started monitor_container' in text and 'started imu_filter' not in text, text[:2000]
    assert 'monitor_container finished cleanly' in text, text[-2000:]
    # every status, under the name the separate node gives it
    for task, node in (
        (DIAG_ELEVATOR, 'elevator_detector'),
        (DIAG_AILERON, 'aileron_detector'),
        (DIAG_ISOLATION, 'fault_isolator'),
        (DIAG_CONTROL_RESPONSE, 'control_response'),
        (DIAG_EFFECTIVENESS, 'effectiveness_estimator'),
        (DIAG_IMU_FILTER, 'imu_filter'),
    ):
        assert f'{node}: {task}' in names, sorted(names)
    # the filtered stream still goes out over DDS (50 Hz) all through the flight. It is best
    # effort on 2 cores shared with the whole SIL: at 5x real time the observer heard 1,504-1,826
    # of about 2,150 samples, lost evenly over the flight, with or without a fault (throughput
    # is bench/graph_latency.py's), so each 8 s must hold some, not most
    heard = np.histogram(filtered, bins=np.arange(8.0, end + 1e-9, 8.0))[0]
    assert len(filtered) > 0.5 * 50 * (end - 5.0) and (heard > 0.25 * 50 * 8).all(), heard
    hit = first_error(obs.statuses[DIAG_EFFECTIVENESS])
    assert hit is not None and FAULT_AT_S <= hit.t_s <= FAULT_AT_S + 5.0, hit
    assert hit.values['isolated_surface'] == 'elevator'
    # the isolator heard the estimator inside the process
    assert obs.latest(DIAG_ISOLATION).values['isolated_surface'] == 'elevator'
    assert first_error(obs.statuses[DIAG_AILERON]) is None
    assert all(r.level != ERROR for r in obs.statuses[DIAG_SIMULATOR])
    assert set(MONITORS) <= {n.split(': ')[0] for n in names}


def _fly_and_record(tmp_path, domain: int, args: dict, until_s: float) -> dict:
    """The /swift/imu samples (stamp -> 6 values) and /swift/actuators/command count of one
    SIL flight with ``args``."""
    from sensor_msgs.msg import JointState
    from swift_msgs_py.names import ACTUATOR_COMMAND_TOPIC, IMU_TOPIC
    from swift_msgs_py.qos import COMMAND_QOS

    from swift_msgs_py import conversions as cv

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    obs = GraphObserver(context=ctx, name='test_observer', follow_clock=True)
    imu: dict[float, tuple] = {}
    commands: list[float] = []

    def on_imu(m) -> None:
        t, row = cv.imu_to_array(m)
        imu[round(t, 6)] = tuple(row)

    obs.create_subscription(Imu, IMU_TOPIC, on_imu, SENSOR_SUBSCRIBER_QOS)
    obs.create_subscription(
        JointState, ACTUATOR_COMMAND_TOPIC, lambda m: commands.append(1.0), COMMAND_QOS
    )
    base = {'real_time_factor': 5.0, 'seed': 5, 'fdi': 'false', 'wait_for_imu_subscribers': 1}
    log = tmp_path / f'{domain}.log'
    g = LaunchedGraph(sil_launch_file(), {**base, **args}, log_path=log, env={
        'ROS_DOMAIN_ID': str(domain)})  # fmt: skip
    g.start()
    try:
        flown = obs.spin_until(lambda: obs.sim_time_s >= until_s or not g.alive(), 120)
        assert flown and g.alive(), g.log()[-3000:]
    finally:
        code = g.stop()
        obs.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert code == 0, log.read_text()[-3000:]
    return {'imu': imu, 'commands': len(commands), 'log': log.read_text()}


@pytest.mark.slow
def test_the_controller_in_the_simulators_process_flies_the_same_flight(tmp_path):
    """controller_in_simulator:=true: one process for both, and the lockstep loop gives the
    very samples the two processes give (the same seed), with the commands still on DDS."""
    domain = 140 + os.getpid() % 10
    apart = _fly_and_record(tmp_path, domain, {}, 40.0)
    together = _fly_and_record(tmp_path, domain, {'controller_in_simulator': 'true'}, 40.0)
    assert (
        'started sil_container' in together['log']
        and 'started lqr_controller' not in (together['log'])
    )
    common = sorted(set(apart['imu']) & set(together['imu']))
    # 50 Hz for 40 s; the first seconds may go by before a best-effort subscriber has matched
    # (DDS discovery took up to 2.4 s wall here), so at least 15 s in common
    assert len(common) >= 50 * 15, len(common)
    assert max(common) >= 39.0
    assert all(apart['imu'][t] == together['imu'][t] for t in common)
    assert together['commands'] >= 50 * 15, together['commands']


@pytest.mark.slow
def test_the_sil_on_the_pitot_flies_the_offline_flight_of_a_law_on_the_airspeed(tmp_path):
    """speed_feedback:=airspeed: the controller feeds back /swift/pitot's airspeed, and the
    SIL flies the offline flight of the same law, not the inertial law's, in turbulence: in
    one process (the pitot reading reaches the law before its state) and in two (a state that
    comes over DDS before its pitot reading waits for it)."""
    from swift_control.lqr import design_controller
    from swift_sim.excitation import default_maneuvers
    from swift_sim.flight import simulate
    from swift_sim.imu import SMALL_UAV_NOISE_STD, ImuModel
    from swift_sim.scenario import CRUISE_SPEED_MPS, Scenario

    domain = 150 + os.getpid() % 10
    args = {'speed_feedback': 'airspeed', 'turbulence': 'light', 'duration_s': '40.0'}
    sils = [
        _fly_and_record(tmp_path, domain, {**args, 'controller_in_simulator': c}, 39.0)
        for c in ('true', 'false')
    ]

    def offline(speed: str):
        return simulate(
            Scenario(
                duration_s=40.0,
                airspeed_mps=CRUISE_SPEED_MPS,
                maneuvers=default_maneuvers(40.0),
                turbulence='light',
                imu=ImuModel(noise_std=SMALL_UAV_NOISE_STD),
                seed=5,
                controller=design_controller('lqr', CRUISE_SPEED_MPS, speed=speed),
            )
        )

    flights = {s: offline(s) for s in ('airspeed', 'inertial')}
    for sil in sils:
        assert 'airspeed speed feedback' in sil['log']
        assert 'no pitot reading' not in sil['log']
        common = sorted(sil['imu'])
        assert len(common) >= 50 * 15 and max(common) >= 38.0, len(common)
        for speed, f in flights.items():
            rows = {round(float(t), 6): row for t, row in zip(f.t_s, f.imu, strict=True)}
            gap = max(np.abs(np.subtract(sil['imu'][t], rows[t])).max() for t in common)
            assert (gap < 1e-6) == (speed == 'airspeed'), (speed, gap)
