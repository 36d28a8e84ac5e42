"""A dead controller is not an actuator fault (#18 item 4): SIGKILL the LQR controller in a
calm SIL flight; the simulator holds trim and says why, and no monitor raises an actuator
alarm: the detectors say there are no commands, the model-based monitors still compare the
aircraft with the demand."""

from __future__ import annotations

import os
from pathlib import Path
import signal

import pytest
import rclpy
from swift_fdi.live.demo import first_error
from swift_fdi.live.graph import GraphObserver, LaunchedGraph, sil_launch_file
from swift_msgs_py.levels import WARN
from swift_msgs_py.names import (
    DIAG_AILERON,
    DIAG_CONTROL_RESPONSE,
    DIAG_EFFECTIVENESS,
    DIAG_ELEVATOR,
    DIAG_ISOLATION,
    DIAG_SIMULATOR,
)

pytestmark = pytest.mark.slow
KILL_AT_S = 40.0
#: How far the flight goes on after the kill (sim s); before this change the elevator
#: detector raised ERROR 9 s after the kill (seed 2), and the isolator named the elevator.
AFTER_S = 40.0


def test_a_killed_controller_raises_no_actuator_alarm(tmp_path: Path):
    domain = 170 + os.getpid() % 20
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    obs = GraphObserver(context=ctx, name='test_observer', follow_clock=True)
    args = {'real_time_factor': 5.0, 'seed': 2, 'wait_for_imu_subscribers': 2}
    log = tmp_path / 'graph.log'
    g = LaunchedGraph(sil_launch_file(), args, log_path=log, env={'ROS_DOMAIN_ID': str(domain)})
    g.start()
    try:
        # a node that dies before the kill (CI once saw the estimator segfault while it
        # started) ends the wait at once, its stack in the log
        up = obs.spin_until(lambda: obs.sim_time_s >= KILL_AT_S or not g.alive() or g.dead(), 120)
        assert up and g.alive() and not g.dead(), (obs.sim_time_s, g.log()[-5000:])
        pid = g.pids()['lqr_controller']
        os.kill(pid, signal.SIGKILL)
        killed_at = obs.sim_time_s
        # the simulator waits lockstep_timeout (5 s wall) for the command, then holds trim
        end = killed_at + AFTER_S
        assert obs.spin_until(lambda: obs.sim_time_s >= end, 90), obs.sim_time_s
    finally:
        g.stop()
        obs.destroy_node()
        rclpy.try_shutdown(context=ctx)
    sim = obs.latest(DIAG_SIMULATOR)
    assert 'holding trim' in sim.message, sim
    for task in (DIAG_ELEVATOR, DIAG_AILERON, DIAG_CONTROL_RESPONSE, DIAG_EFFECTIVENESS):
        err = first_error([r for r in obs.statuses[task] if r.t_s >= killed_at])
        assert err is None, (task, err)
    iso = [r for r in obs.statuses[DIAG_ISOLATION] if r.t_s >= killed_at]
    assert all(r.values['isolated_surface'] == '' for r in iso), iso[-1]
    for task in (DIAG_ELEVATOR, DIAG_AILERON):
        last = obs.latest(task)
        assert last.level == WARN and 'no actuator commands' in last.message, (task, last)
