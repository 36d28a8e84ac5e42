"""Two aircraft on one DDS domain: two SIL graphs in the namespaces uav1 and uav2 (monitors
composed) share /diagnostics and /diagnostics_agg, and a fault injected into one is found in
that one only. uav1's SVMs classify the estimator's innovations (svm_features:=innovation, the
residual models), uav2's the filtered IMU: both feature sets run in the composed process.
Each status names its node with the namespace, and its hardware_id names the vehicle
(docs/design.md, "Diagnostics")."""

from __future__ import annotations

import os
import time

from diagnostic_msgs.msg import DiagnosticArray
import pytest
import rclpy
from swift_fdi.core.posterior import SHIPPED_MODEL_DIRS, artifact_id, load_manifest
from swift_fdi.live.demo import first_error
from swift_fdi.live.graph import GraphObserver, LaunchedGraph, sil_launch_file
from swift_msgs_py.levels import ERROR
from swift_msgs_py.names import (
    DIAG_CONTROL_RESPONSE,
    DIAG_EFFECTIVENESS,
    DIAG_ELEVATOR,
    DIAG_ISOLATION,
    DIAG_SIMULATOR,
    DIAGNOSTICS_AGG_TOPIC,
    DIAGNOSTICS_TOPIC,
)
from swift_msgs_py.qos import DIAGNOSTICS_QOS

from swift_msgs_py import conversions as cv

pytestmark = pytest.mark.slow
#: Two graphs share the two cores: each flies at this many sim seconds per wall second at most,
#: real time as onboard. Faster, the machine is saturated: at 3 a loaded CI machine fell behind
#: once (uav2's estimator refused 34 samples and then raised a false alarm); at 2 the processes
#: asked for about 2.2 cores, uav1's container ran up to 4 sim s behind its clock, refused and
#: lost samples, and in one CI run its residual elevator SVM, its windows thin, gave no verdict
#: within the 10 s the test flies after the fault.
RTF = 1.0
FAULT_AT_S = 40.0
#: The estimator's alarm after a 50 % elevator LOE in calm air, with room for a loaded machine
#: (and the elevator residual SVM's: 0.68 s median on development flights, docs/estimator.md).
DELAY_BOUND_S = 5.0
#: What each aircraft's SVMs classify.
FEATURES = {'/uav1': 'innovation', '/uav2': 'imu'}


def _model_id(features: str, name: str) -> str:
    """The id the shipped model ``name`` of a feature set gives in its detector's status."""
    manifest = load_manifest(SHIPPED_MODEL_DIRS[features])
    return artifact_id(name, manifest['models'][name])


def _file_levels(
    tree: dict[str, set[int]], rolled: list[tuple[int, int]], msg: DiagnosticArray
) -> None:
    """Add each path's level in one /diagnostics_agg array to ``tree``, and to ``rolled`` the
    pair (uav1's effectiveness level, uav1's root level) of that array."""
    levels = {s.name: cv.status_level(s) for s in msg.status}
    for name, level in levels.items():
        tree.setdefault(name, set()).add(level)
    if '/uav1/actuators/effectiveness' in levels and '/uav1' in levels:
        rolled.append((levels['/uav1/actuators/effectiveness'], levels['/uav1']))


def test_two_namespaced_aircraft_never_collide(tmp_path):
    domain = 90 + os.getpid() % 10
    env = {'ROS_DOMAIN_ID': str(domain)}
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    obs = {
        ns: GraphObserver(name='test_observer', follow_clock=True, context=ctx, namespace=ns)
        for ns in ('/uav1', '/uav2')
    }
    heard: dict[str, str] = {}  # status name -> hardware_id, as on /diagnostics
    tree: dict[str, set[int]] = {}  # every level /diagnostics_agg gave each path
    rolled: list[tuple[int, int]] = []  # (uav1 effectiveness, uav1 root) per aggregated array
    listener = obs['/uav1']
    listener.create_subscription(
        DiagnosticArray,
        DIAGNOSTICS_TOPIC,
        lambda m: heard.update({s.name: s.hardware_id for s in m.status}),
        DIAGNOSTICS_QOS,
    )
    listener.create_subscription(
        DiagnosticArray,
        DIAGNOSTICS_AGG_TOPIC,
        lambda m: _file_levels(tree, rolled, m),
        DIAGNOSTICS_QOS,
    )
    graphs = {}
    try:
        for ns in obs:
            args = {
                'namespace': ns.lstrip('/'),
                'real_time_factor': RTF,
                'seed': 11 if ns == '/uav1' else 12,
                # the monitors as one process per aircraft (half the processes of two graphs
                # on two cores); its one subscription to /swift/imu starts the flight
                'composed': 'true',
                'wait_for_imu_subscribers': 1,
                # one aggregator per /diagnostics bus: it files every vehicle's statuses
                'aggregate': 'true' if ns == '/uav1' else 'false',
                'svm_features': FEATURES[ns],
            }
            log = tmp_path / f'{ns.strip("/")}.log'
            graphs[ns] = LaunchedGraph(sil_launch_file(), args, log_path=log, env=env).start()

        def spin_until(cond, timeout_s: float) -> bool:
            deadline = time.monotonic() + timeout_s
            while time.monotonic() < deadline:
                if cond() or not all(g.alive() for g in graphs.values()):
                    return cond()
                for o in obs.values():  # each observer spins on its own executor
                    o.spin_for(0.02)
            return cond()

        up = spin_until(lambda: all(o.latest(DIAG_EFFECTIVENESS) for o in obs.values()), 90)
        assert up, {ns: g.log()[-2000:] for ns, g in graphs.items()}
        # through /uav1/swift/inject_fault only
        results = obs['/uav1'].inject('elevator', 0.5, FAULT_AT_S)
        assert results and all(ok for ok, _ in results), results
        end = FAULT_AT_S + 10.0
        flown = spin_until(lambda: all(o.sim_time_s >= end for o in obs.values()), 120)
        assert flown, ({ns: o.sim_time_s for ns, o in obs.items()}, graphs['/uav1'].log()[-2000:])

        one, two = obs['/uav1'], obs['/uav2']
        assert one.latest(DIAG_SIMULATOR).values['active_faults'] == 'elevator'
        assert two.latest(DIAG_SIMULATOR).values['active_faults'] == ''
        hit = first_error(one.statuses[DIAG_EFFECTIVENESS])
        assert hit is not None and FAULT_AT_S <= hit.t_s <= FAULT_AT_S + DELAY_BOUND_S, hit
        assert hit.values['isolated_surface'] == 'elevator', hit
        assert one.latest(DIAG_ISOLATION).values['isolated_surface'] == 'elevator'
        # each aircraft's detectors run the models of its feature set; uav1's residual elevator
        # SVM, composed beside the estimator whose innovations it classifies, finds the fault
        for ns, o in obs.items():
            model = o.latest(DIAG_ELEVATOR).values['model']
            assert model == _model_id(FEATURES[ns], 'elevator'), (ns, model)
        hit = first_error(one.statuses[DIAG_ELEVATOR])
        assert hit is not None and FAULT_AT_S <= hit.t_s <= FAULT_AT_S + DELAY_BOUND_S, (
            hit,
            [(r.t_s, r.level, r.message) for r in one.statuses[DIAG_ELEVATOR][-8:]],
        )
        # the other aircraft: its model-based monitors saw nothing, and nothing was isolated
        # from them (the SVMs' own false alarms are issue 16's, not cross-talk)
        for task in (DIAG_EFFECTIVENESS, DIAG_CONTROL_RESPONSE):
            records = two.statuses[task]
            assert all(r.level != ERROR for r in records), (task, first_error(records))
        by = {r.values.get('isolated_by') for r in two.statuses[DIAG_ISOLATION]}
        assert 'estimator' not in by, two.statuses[DIAG_ISOLATION][-5:]

        # the names: node with namespace, hardware_id with the vehicle
        for vehicle in ('uav1', 'uav2'):
            name = f'{vehicle}/elevator_detector: {DIAG_ELEVATOR}'
            assert heard.get(name) == f'{vehicle}/elevator', sorted(heard)
            assert heard.get(f'{vehicle}/simulator: {DIAG_SIMULATOR}') == vehicle
        # one aggregated tree with both vehicles, each at its own level: uav1's fault is not
        # uav2's. On a loaded machine a status may come late and the tree say STALE for a
        # while (not heard for 1.5 s; seen in fresh-clone CI runs even at 5 s), and uav2's
        # estimator WARN (samples that never came); what uav2 must never show is ERROR.
        # The aggregator rolls up the worst child, and STALE (3) outranks ERROR (2): while a
        # late sibling is stale, uav1's root says STALE, so the roll-up asks for >= ERROR
        assert ERROR in tree.get('/uav1/actuators/effectiveness', ()), tree
        at_error = [root for eff, root in rolled if eff == ERROR]
        assert at_error and all(root >= ERROR for root in at_error), rolled
        assert tree.get('/uav2/actuators/effectiveness'), tree
        assert ERROR not in tree['/uav2/actuators/effectiveness'], tree
    finally:
        codes = {ns: g.stop() for ns, g in graphs.items()}
        for o in obs.values():
            o.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert all(c == 0 for c in codes.values()), codes
