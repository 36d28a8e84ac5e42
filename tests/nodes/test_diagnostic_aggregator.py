"""The diagnostic_aggregator node over DDS: what the test publishes on /diagnostics comes
back as a tree on /diagnostics_agg, and a status that stops turns STALE after stale_after
wall seconds (1.5 by default), up to the vehicle's line (a dead node shows)."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from support import node_process, spin_for
from swift_msgs_py.levels import ERROR, HEARTBEAT_S, OK, STALE
from swift_msgs_py.names import (
    DIAG_ELEVATOR,
    DIAG_IMU_FILTER,
    DIAGNOSTICS_AGG_TOPIC,
    DIAGNOSTICS_TOPIC,
)
from swift_msgs_py.qos import DIAGNOSTICS_QOS

from swift_msgs_py import conversions as cv


def test_the_tree_and_a_dead_node():
    """At its defaults: statuses at the nodes' heartbeat (0.5 s) stay what they are, and one
    that stops is STALE within 2 s (three heartbeats, and a tree every 0.25 s)."""
    domain = 40 + (os.getpid() + 13) % 20
    with node_process('diagnostic_aggregator', domain=domain) as (proc, node, ex):
        pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS)
        trees: list[tuple[float, dict]] = []  # (wall s, path -> (level, message))
        node.create_subscription(
            DiagnosticArray,
            DIAGNOSTICS_AGG_TOPIC,
            lambda m: trees.append(
                (time.monotonic(), {s.name: (cv.status_level(s), s.message) for s in m.status})
            ),
            DIAGNOSTICS_QOS,
        )
        sent = {'elevator': -1.0, 'filter': -1.0}  # wall s of each one's last status

        def beat(*which: str) -> None:
            now = time.monotonic()
            for who in which:
                if now - sent[who] < HEARTBEAT_S:
                    continue
                sent[who] = now
                if who == 'elevator':
                    st = cv.status_array(0.0, DIAG_ELEVATOR, 'swift/elevator', ERROR, 'fault', {})
                else:
                    st = cv.status_array(0.0, DIAG_IMU_FILTER, 'swift/imu', OK, 'ok', {})
                pub.publish(st)

        deadline = time.monotonic() + 30
        while not (trees and '/swift' in trees[-1][1]) and time.monotonic() < deadline:
            spin_for(ex, 0.2, lambda: beat('elevator', 'filter'))
        # three seconds at the heartbeat: never STALE
        t0 = time.monotonic()
        spin_for(ex, 3.0, lambda: beat('elevator', 'filter'))
        beating = [tree for w, tree in trees if w > t0]
        assert beating and all(t['/swift'] == (ERROR, 'Error: actuators') for t in beating)
        assert all(t['/swift/sensors/imu filter'] == (OK, 'ok') for t in beating)
        # the elevator detector dies: only the filter goes on
        died = sent['elevator']
        spin_for(ex, 2.5, lambda: beat('filter'))
        stale = next(
            (w for w, t in trees if w > died and t['/swift/actuators/elevator'][0] == STALE), None
        )
        assert stale is not None and stale - died <= 2.0, (stale, died, trees[-1])
        last = trees[-1][1]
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
