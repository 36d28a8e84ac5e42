"""A node given a bad parameter exits in one line naming it."""

import os
from pathlib import Path
import subprocess
import sys

import pytest

BIN = Path(sys.executable).parent


@pytest.mark.parametrize(
    ('exe', 'args', 'field'),
    [
        ('simulator', ['-p', 'real_time_factor:=-1'], 'real_time_factor'),
        ('simulator', ['-p', 'turbulence:=storm'], 'turbulence'),
        ('lqr_controller', ['-p', 'design:=pid'], 'design'),
        ('imu_filter', ['-p', 'window:=0'], 'window'),
        ('svm_detector', ['-p', 'surface:=rudder'], 'surface'),
        ('svm_detector', ['-p', 'model_dir:=/nonexistent'], 'manifest'),
        ('control_response', ['-p', 'model_dir:=/nonexistent'], 'control_response.json'),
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
