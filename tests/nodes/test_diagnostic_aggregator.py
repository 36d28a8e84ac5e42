"""The diagnostic_aggregator node over DDS: what the test publishes on /diagnostics comes
back as a tree on /diagnostics_agg, and a status that stops turns STALE after stale_after
wall seconds, up to the vehicle's line (a dead node shows)."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from support import node_process, spin_for
from swift_msgs_py.levels import ERROR, OK, STALE
from swift_msgs_py.names import (
    DIAG_ELEVATOR,
    DIAG_IMU_FILTER,
    DIAGNOSTICS_AGG_TOPIC,
    DIAGNOSTICS_TOPIC,
)
from swift_msgs_py.qos import DIAGNOSTICS_QOS

from swift_msgs_py import conversions as cv


def test_the_tree_and_a_dead_node():
    domain = 40 + (os.getpid() + 13) % 20
    with node_process(
        'diagnostic_aggregator', '-p', 'stale_after:=1.0', '-p', 'period:=0.2', domain=domain
    ) as (proc, node, ex):
        pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS)
        trees = []
        node.create_subscription(
            DiagnosticArray,
            DIAGNOSTICS_AGG_TOPIC,
            lambda m: trees.append({s.name: (cv.status_level(s), s.message) for s in m.status}),
            DIAGNOSTICS_QOS,
        )

        def both() -> None:
            pub.publish(cv.status_array(0.0, DIAG_ELEVATOR, 'swift/elevator', ERROR, 'fault', {}))
            pub.publish(cv.status_array(0.0, DIAG_IMU_FILTER, 'swift/imu', OK, 'ok', {}))

        deadline = time.monotonic() + 30
        while not (trees and '/swift' in trees[-1]) and time.monotonic() < deadline:
            spin_for(ex, 0.2, both)
        assert trees and trees[-1]['/swift'] == (ERROR, 'Error: actuators'), trees[-1:]
        assert trees[-1]['/swift/sensors/imu filter'] == (OK, 'ok')
        # the elevator detector dies: only the filter goes on
        spin_for(
            ex,
            2.0,
            lambda: pub.publish(cv.status_array(0.0, DIAG_IMU_FILTER, 'swift/imu', OK, 'ok', {})),
        )
        last = trees[-1]
        assert last['/swift/actuators/elevator'][0] == STALE, last
        assert 'no status for' in last['/swift/actuators/elevator'][1]
        assert last['/swift'][0] == STALE and last['/swift/sensors'][0] == OK
        # swift-fdi diagnostics prints the same tree
        env = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
        r = subprocess.run(
            [str(Path(sys.executable).parent / 'swift-fdi'), 'diagnostics'],
            capture_output=True,
            text=True,
            timeout=60,
            env=env,
        )
        assert r.returncode == 0, r.stderr
        lines = r.stdout.splitlines()
        assert lines[0].split()[:2] == ['swift', 'Stale'], r.stdout
        assert any(ln.split()[:2] == ['elevator', 'Stale'] for ln in lines), r.stdout
    assert proc.returncode == 0, proc.output
