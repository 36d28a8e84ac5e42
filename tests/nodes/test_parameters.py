"""A node given a bad parameter exits in one line naming it."""

import os
from pathlib import Path
import subprocess
import sys

import pytest
from support import call, node_process

BIN = Path(sys.executable).parent


@pytest.mark.parametrize(
    ('exe', 'args', 'field'),
    [
        ('simulator', ['-p', 'real_time_factor:=-1'], 'real_time_factor'),
        ('simulator', ['-p', 'turbulence:=storm'], 'turbulence'),
        ('lqr_controller', ['-p', 'design:=pid'], 'design'),
        ('lqr_controller', ['-p', 'speed_feedback:=groundspeed'], 'speed_feedback'),
        ('imu_filter', ['-p', 'window:=0'], 'window'),
        ('svm_detector', ['-p', 'surface:=rudder'], 'surface'),
        ('svm_detector', ['-p', 'model_dir:=/nonexistent'], 'manifest'),
        ('control_response', ['-p', 'model_dir:=/nonexistent'], 'control_response.json'),
        ('effectiveness_estimator', ['-p', 'surfaces:=elevator,flap'], 'surfaces'),
        ('effectiveness_estimator', ['-p', 'turbulence:=storm'], 'turbulence'),
        ('effectiveness_estimator', ['-p', 'airspeed_mps:=40.0'], 'airspeed_mps'),
    ],
)
def test_a_node_with_a_bad_parameter_exits_in_one_line(exe, args, field):
    r = subprocess.run(
        [str(BIN / exe), '--ros-args', *args],
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, 'ROS_DOMAIN_ID': str(50 + os.getpid() % 40)},
    )
    assert r.returncode == 2, r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith('error: ') and field in last, r.stderr


def _set(ex, client, name: str, value):
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    req = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    return call(ex, client, req).results[0]


def test_a_running_detector_refuses_bad_parameters_and_applies_good_ones():
    """set_parameters on a live svm_detector: a string threshold, a negative persistence and
    a read-only surface are refused with the reason and change nothing; a valid threshold is
    applied (the published status reports it)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rcl_interfaces.srv import GetParameters, SetParameters
    from swift_fdi.core.posterior import SHIPPED_MODEL_DIRS, load_posterior
    from swift_msgs_py.qos import DIAGNOSTICS_QOS

    own_persistence = load_posterior(SHIPPED_MODEL_DIRS['imu'], 'elevator').alarm_rule('light')[1]
    args = ['-r', '__node:=det', '-p', 'status_period_s:=0.2']
    with node_process('svm_detector', *args, domain=80 + os.getpid() % 20) as (proc, node, ex):
        statuses = []
        node.create_subscription(
            DiagnosticArray, '/diagnostics', lambda m: statuses.extend(m.status), DIAGNOSTICS_QOS
        )
        set_cli = node.create_client(SetParameters, '/det/set_parameters')
        get_cli = node.create_client(GetParameters, '/det/get_parameters')
        assert set_cli.wait_for_service(timeout_sec=30.0), 'the detector did not come up'
        assert get_cli.wait_for_service(timeout_sec=10.0)
        bad = _set(ex, set_cli, 'threshold', 'high')
        assert not bad.successful and 'threshold' in bad.reason and 'number' in bad.reason
        bad = _set(ex, set_cli, 'persistence', -3)
        assert not bad.successful and 'persistence' in bad.reason  # rclpy's range or ours
        ro = _set(ex, set_cli, 'surface', 'aileron')
        assert not ro.successful and 'read-only' in ro.reason
        good = _set(ex, set_cli, 'threshold', 0.8)
        assert good.successful, good.reason
        names = ['threshold', 'persistence', 'surface']
        values = call(ex, get_cli, GetParameters.Request(names=names)).values
        # persistence left at 0: the model's own for the node's turbulence (light, the
        # default), from its manifest's rule (200 samples for the shipped IMU model)
        assert values[0].double_value == 0.8 and values[1].integer_value == 0
        assert values[2].string_value == 'elevator'
        statuses.clear()
        for _ in range(50):
            said = [(kv.key, kv.value) for s in statuses for kv in s.values]
            if ('threshold', '0.8') in said:
                assert ('persistence', str(own_persistence)) in said, said
                break
            ex.spin_once(timeout_sec=0.1)
        else:
            raise AssertionError('the status never reported the new threshold')
    assert proc.returncode == 0, proc.output
