"""The node graph as its users run it: real processes started by swift-launch, over DDS,
each graph in its own ROS_DOMAIN_ID; faults go in through /swift/inject_fault (the service,
and the swift-fdi inject command), verdicts come out on /diagnostics."""

from __future__ import annotations

import itertools
import math
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64MultiArray
from swift_fdi.core.posterior import SHIPPED_MODEL_DIRS, load_posterior
from swift_fdi.live.demo import first_error
from swift_fdi.live.graph import GraphObserver, LaunchedGraph, fdi_launch_file, sil_launch_file
from swift_msgs_py.levels import OK, STALE, WARN
from swift_msgs_py.names import (
    CLOCK_TOPIC,
    DIAG_AILERON,
    DIAG_CONTROL_RESPONSE,
    DIAG_EFFECTIVENESS,
    DIAG_ELEVATOR,
    DIAG_IMU_FILTER,
    DIAG_ISOLATION,
    DIAG_SIMULATOR,
    EFFECTIVENESS_TOPIC,
    IMU_TOPIC,
)
from swift_msgs_py.qos import CLOCK_QOS, SENSOR_QOS, SENSOR_SUBSCRIBER_QOS

from swift_msgs_py import conversions as cv
from swift_msgs_py import inject_fault as inj

pytestmark = pytest.mark.slow
BIN = Path(sys.executable).parent
MONITORS = (DIAG_ELEVATOR, DIAG_AILERON, DIAG_ISOLATION, DIAG_CONTROL_RESPONSE)
#: Each graph gets its own DDS domain (tests running beside each other never hear each other).
_DOMAINS = itertools.count(20 + os.getpid() % 40 * 2)
#: The SIL graph's speed in the tests (an upper bound; two cores sustain about 12, a loaded
#: CI machine 2).
RTF = 10
#: A flight whose simulator clock stands still this long (wall s) has stalled.
STALL_S = 30.0
#: When the aileron flights' faults go in (sim s): what the demo does at 120 s, sooner. Offline,
#: in calm air (seeds 1, 2, 7), the aileron SVM sees a 50 % aileron LOE at 40, 80 or 120 s
#: after the doublet 15 s later, at 60 or 100 s after none of them (left for issue 16); the
#: estimator needs 2 s after its start. At 40 s rather than 80 s each flight is about 16 s
#: of wall time shorter; the elevator flight's fault comes later (below).
FAULT_AT_S = 40.0
#: How long the estimator's flight goes on after the fault (sim s): its alarm comes 0.2-1.1 s
#: after it offline, its LOE estimate is within 0.1 of the truth some seconds later.
ESTIMATOR_AFTER_S = 15.0
#: The elevator flight's: the control-response monitor sees a 50 % elevator LOE at 80 s offline
#: (0.3-0.6 s), not yet at 40 or 60 s (its response model still converging after its 30 s
#: warm-up); in the full suite it missed one at 80 s once (at 100 s offline 0.34 s): at 100 s
#: or later.
ELEVATOR_FAULT_AT_S = 100.0
#: The estimator's alarm after a 30 % aileron LOE in light turbulence (s): measured offline on
#: development flights at 0.2-1.1 s; the bound leaves room for a graph under load.
ESTIMATOR_DELAY_BOUND_S = 5.0
#: The residual aileron SVM's alarm in that flight (s): 8.5 s after the fault in the first
#: run (2026-12-21; median 0.81 s on development flights, docs/estimator.md "Residual SVMs"):
#: it needs the aileron to move; the bound is that, with room, not a target.
RESIDUAL_SVM_DELAY_BOUND_S = 12.0


class Graph:
    """A launched graph, an observer in the same domain, and its log."""

    def __init__(self, launch_file: Path, args: dict, log: Path) -> None:
        self.domain = next(_DOMAINS)
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=self.domain)
        self.observer = GraphObserver(context=self.context, name='test_observer')
        env = {'ROS_DOMAIN_ID': str(self.domain)}
        self.launched = LaunchedGraph(launch_file, args, log_path=log, env=env).start()
        self.env = {**os.environ, **env}
        self.rtf = float(args.get('real_time_factor', RTF))

    def wait_for(self, names: tuple[str, ...], timeout_s: float = 60.0) -> None:
        ok = self.observer.spin_until(
            lambda: all(self.observer.latest(n) for n in names) or not self.launched.alive(),
            timeout_s,
        )
        assert ok and self.launched.alive(), self.launched.log()[-3000:]

    def fly_until(self, t_s: float) -> None:
        """Spin until the simulator's clock reaches ``t_s``, however slowly the machine flies
        it; fail when the clock stands still for :data:`STALL_S`."""
        ok = self.observer.fly_until(t_s, STALL_S, self.launched.alive)
        assert ok, f'sim time {self.observer.sim_time_s:.1f} s\n{self.launched.log()[-3000:]}'

    def records(self, name: str):
        return self.observer.statuses.get(name, [])

    def first_error(self, name: str):
        return first_error(self.records(name))

    def close(self) -> int | None:
        self.observer.destroy_node()
        rclpy.try_shutdown(context=self.context)
        return self.launched.stop()


def _sil(tmp_path_factory, name: str, **args) -> Graph:
    log = tmp_path_factory.mktemp(name) / 'graph.log'
    g = Graph(sil_launch_file(), {'real_time_factor': RTF, **args}, log)
    g.wait_for((DIAG_SIMULATOR, *MONITORS))
    # discovery of the filtered stream may take a moment more than the first status
    ok = g.observer.spin_until(
        lambda: all(g.observer.latest(n).level == OK for n in (DIAG_ELEVATOR, DIAG_AILERON)),
        30,
    )
    assert ok, [g.observer.latest(n) for n in (DIAG_ELEVATOR, DIAG_AILERON)]
    return g


# --- SIL: elevator LOE, refused requests, the inject command ----------------------------------
@pytest.fixture(scope='class')
def elevator_graph(tmp_path_factory):
    g = _sil(tmp_path_factory, 'sil_elevator', seed=1)
    yield g
    assert g.close() == 0, g.launched.log()[-3000:]


BAD_REQUESTS = [
    ('surface', dict(surface='flap', loss_of_effectiveness=0.5)),
    ('loss_of_effectiveness', dict(surface='elevator', loss_of_effectiveness=1.5)),
    ('loss_of_effectiveness', dict(surface='elevator', loss_of_effectiveness=math.nan)),
    ('surface', dict(surface=None, loss_of_effectiveness=0.5)),
    ('start_time', dict(surface='elevator', loss_of_effectiveness=0.5, start_time_s=0.5)),
]


def _params(surface=None, loss_of_effectiveness=None, start_time_s=None):
    params = inj.to_parameters(surface or '', loss_of_effectiveness, start_time_s)
    return params if surface else params[1:]


#: The wall time one ``swift-fdi inject`` call may take on a loaded 2-core machine.
INJECT_CLI_WALL_S = 8.0


def _inject_cli(g: Graph, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(BIN / 'swift-fdi'), 'inject', *args],
        env=g.env,
        capture_output=True,
        text=True,
        timeout=60,
    )


class TestElevatorFlight:
    """One SIL flight: bad requests first, then the fault through the command line."""

    def test_refused_requests_name_the_field_and_change_nothing(self, elevator_graph):
        g = elevator_graph
        g.fly_until(3.0)  # so that a start time of 0.5 s is in the past
        for field, request in BAD_REQUESTS:
            results = g.observer.inject(None, parameters=_params(**request))
            assert results and not any(ok for ok, _ in results), (request, results)
            assert all(field in why for _, why in results), (request, results)
        g.observer.spin_for(1.5)
        sim = g.observer.latest(DIAG_SIMULATOR)
        assert sim.values['faults'] == '' and sim.values['injections'] == '0'
        assert sim.level == OK and sim.message == 'flying'
        assert g.launched.alive() and 'died' not in g.launched.log()
        for n in (DIAG_ELEVATOR, DIAG_AILERON):
            recs = g.records(n)
            assert recs[-1].level == OK, [(r.t_s, r.level, r.message) for r in recs][-20:]

    def test_inject_command_injects_then_refuses(self, elevator_graph):
        g = elevator_graph
        # two command-line calls before the fault: each starts rclpy and finds the service,
        # up to INJECT_CLI_WALL_S on a loaded machine (4 s of wall time for both was too
        # little in a fresh-clone CI run), while the flight goes on at g.rtf
        margin_s = 2 * INJECT_CLI_WALL_S * g.rtf + 10.0
        later = 20.0 * math.ceil((g.observer.sim_time_s + margin_s) / 20.0)
        g.t_fault_s = max(ELEVATOR_FAULT_AT_S, later)
        at = f'{g.t_fault_s:g}'
        r = _inject_cli(g, '--surface', 'elevator', '--loe', '0.5', '--at', at)
        assert r.returncode == 0, r.stderr
        assert f'elevator: loe 0.5 from t = {g.t_fault_s:.3f} s' in r.stdout
        r = _inject_cli(g, '--surface', 'flap', '--loe', '0.5')
        assert r.returncode == 2
        assert len(r.stderr.strip().splitlines()) == 1 and 'surface' in r.stderr, r.stderr
        g.observer.spin_for(1.5)  # the refusal left the scheduled fault as it was
        faults = g.observer.latest(DIAG_SIMULATOR).values['faults']
        assert faults == f'elevator:loe:0.5@{at}', faults
        assert g.observer.sim_time_s < g.t_fault_s, 'the flight reached the fault before the test'

    def test_elevator_loe_is_detected_and_isolated(self, elevator_graph):
        g = elevator_graph
        t_f = g.t_fault_s
        g.fly_until(t_f + 14.0)
        assert g.first_error(DIAG_ELEVATOR) is not None, (
            'the elevator monitor never raised',
            g.observer.latest(DIAG_ELEVATOR),
            g.observer.latest(DIAG_SIMULATOR),
            g.observer.latest(DIAG_IMU_FILTER),
        )
        hit = g.first_error(DIAG_ELEVATOR)
        # no alarm in the nominal flight before the fault; in calm air the model sees the
        # fault in the first elevator 3-2-1-1 after it (5-8.5 s after a fault on the 20 s
        # grid) and its budget's rule (0.7 for 35 samples) holds 1-2.5 s more: 9.78 s at
        # 200 s here, 10.72 s in make demo's flight
        assert t_f <= hit.t_s <= t_f + 12.0, hit
        assert float(hit.values['fault_detected_at']) >= t_f
        assert float(hit.values['p_fault']) > 0.7
        assert g.first_error(DIAG_AILERON) is None
        iso = g.observer.latest(DIAG_ISOLATION)
        assert iso.values['isolated_surface'] == 'elevator', iso
        assert float(iso.values['p_elevator']) > 0.5
        assert g.observer.latest(DIAG_SIMULATOR).values['active_faults'] == 'elevator'
        # the fourth monitor, its thresholds from the false-alarm budget since 2026-12-21 (in
        # calm air 70 on the pitch channel, where they were 1): heard, quiet before the fault,
        # and if it alarms, after the fault and on the pitch channel (on make demo's flight it
        # did, 1.22 s after)
        assert g.observer.latest(DIAG_CONTROL_RESPONSE) is not None
        resp = g.first_error(DIAG_CONTROL_RESPONSE)
        if resp is not None:
            assert t_f <= resp.t_s and resp.values['worst_channel'] == 'pitch_rate', resp


# --- SIL: a nominal flight, then an aileron LOE ----------------------------------------------
def test_a_nominal_flight_then_an_aileron_loe_detected_and_isolated(tmp_path_factory):
    g = _sil(tmp_path_factory, 'sil_aileron', seed=2)
    t_f = FAULT_AT_S
    try:
        results = g.observer.inject('aileron', 0.5, t_f)
        assert all(ok for ok, _ in results), results
        g.fly_until(t_f)
        # nominal until the fault: no monitor raised, the simulator reports no fault active
        for name in (DIAG_ELEVATOR, DIAG_AILERON, DIAG_CONTROL_RESPONSE):
            assert g.first_error(name) is None, g.first_error(name)
        for name in (DIAG_ELEVATOR, DIAG_AILERON):
            assert g.observer.latest(name).values['fault_detected_at'] == ''
        assert {r.level for r in g.records(DIAG_ISOLATION)} == {OK}, [
            (r.t_s, r.level, r.message) for r in g.records(DIAG_ISOLATION) if r.level != OK
        ]
        # the simulator's statuses stamped before the fault say none is active (the latest
        # may already be stamped after it: the clock passes t_f before the test looks)
        before = [r for r in g.records(DIAG_SIMULATOR) if r.t_s < t_f]
        assert before and {r.values['active_faults'] for r in before} == {''}, before[-3:]
        g.fly_until(t_f + 22.0)
        hit = g.first_error(DIAG_AILERON)
        # the aileron only shows its LOE when it moves: the first doublet after the fault
        # starts 15 s after it (one every 20 s from 15 s); offline the alarm follows it by 1.6 s
        assert hit is not None and t_f + 15.0 <= hit.t_s <= t_f + 20.0, (
            g.observer.latest(DIAG_AILERON),
            g.observer.latest(DIAG_SIMULATOR),
        )
        assert g.first_error(DIAG_ELEVATOR) is None
        iso = g.observer.latest(DIAG_ISOLATION)
        assert iso.values['isolated_surface'] == 'aileron', iso
        assert g.observer.latest(DIAG_SIMULATOR).values['active_faults'] == 'aileron'
    finally:
        assert g.close() == 0


# --- the monitors against another IMU source: gaps, NaN, a stale stream, a restart -----------
class ImuSource:
    """The test's own IMU and clock, from an offline nominal flight, in the graph's domain."""

    def __init__(self, g: Graph) -> None:
        from swift_fdi.learn.training import monitor_scenario
        from swift_sim.flight import simulate

        self.flight = simulate(monitor_scenario(None, 0.0, 11, 'none', duration_s=60.0))
        self.node = Node('test_imu_source', context=g.context)
        self.imu_pub = self.node.create_publisher(Imu, IMU_TOPIC, SENSOR_QOS)
        self.clock_pub = self.node.create_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS)
        self.g = g
        self.i = 0
        self.t_s = 0.0

    def run(
        self, sim_s: float, imu: bool = True, nan: bool = False, pace_s: float = 0.004
    ) -> None:
        """Publish ``sim_s`` of clock (and IMU), a sample every ``pace_s`` wall seconds at
        most (0.004: up to 5x real time; 0.02: real time)."""
        n = int(round(sim_s * 50))
        for _ in range(n):
            self.t_s = float(self.flight.t_s[self.i])
            self.clock_pub.publish(cv.clock(self.t_s))
            if imu:
                row = np.full(6, np.nan) if nan else self.flight.imu[self.i]
                self.imu_pub.publish(cv.imu_msg(self.t_s, row))
            self.i += 1
            self.g.observer.spin_for(pace_s)


def test_monitors_on_an_external_imu_stale_nan_and_restart(tmp_path_factory):
    log = tmp_path_factory.mktemp('fdi') / 'graph.log'
    g = Graph(fdi_launch_file(), {}, log)
    src = ImuSource(g)
    try:
        # clock only (the monitors' timers run on it) until every monitor has come up
        names = (*MONITORS, DIAG_IMU_FILTER)
        deadline = time.monotonic() + 60
        while not all(g.observer.latest(n) for n in names) and time.monotonic() < deadline:
            src.run(0.2, imu=False)
        assert all(g.observer.latest(n) for n in names), g.launched.log()[-3000:]
        g.observer.spin_until(
            lambda: (
                src.imu_pub.get_subscription_count() >= 1
                and src.clock_pub.get_subscription_count() >= 4
            ),
            20,
        )
        # the IMU too, until the detectors see the filtered stream (discovery of the chain)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not all(
            g.observer.latest(n).level == OK for n in (DIAG_ELEVATOR, DIAG_AILERON)
        ):
            src.run(0.2)
        src.run(3.0)
        for name in (DIAG_ELEVATOR, DIAG_AILERON):
            last = g.observer.latest(name)
            assert last.level == OK and int(last.values['samples']) > 50, (
                [(r.t_s, r.level, r.values['samples']) for r in g.records(name)],
                src.t_s,
                g.launched.log()[-2000:],
            )

        # one NaN sample: the filter drops, counts and reports it; the detectors never see it
        mark = {n: len(g.records(n)) for n in (DIAG_ELEVATOR, DIAG_AILERON)}
        src.run(0.02, nan=True)
        src.run(1.5)
        filt = [r for r in g.records(DIAG_IMU_FILTER) if r.level == WARN]
        assert filt and 'NaN' in filt[-1].message and filt[-1].values['dropped_samples'] == '1'
        for name, k in mark.items():
            assert all(r.level == OK for r in g.records(name)[k:]), g.records(name)[k:]

        # the IMU stops, the clock goes on: STALE after stale_after (1 s); it resumes: OK
        stop_t = src.t_s
        src.run(2.0, imu=False)
        for name in (DIAG_ELEVATOR, DIAG_AILERON):
            stale = next((r for r in g.records(name) if r.level == STALE and r.t_s > stop_t), None)
            assert stale is not None, [(r.t_s, r.level) for r in g.records(name)][-10:]
            assert 1.0 - 0.03 <= stale.t_s - stop_t <= 1.5, stale  # a sample's tolerance
        src.run(1.0)
        assert {g.observer.latest(n).level for n in (DIAG_ELEVATOR, DIAG_AILERON)} == {OK}

        # kill the elevator detector: the launcher reports it; a new one picks up at once
        # (from here at real time: discovery takes wall time, the claim is about sim time)
        pid = g.launched.pids()['elevator_detector']
        os.kill(pid, signal.SIGKILL)
        g.observer.spin_until(lambda: 'elevator_detector died' in g.launched.log(), 10)
        assert re.search(r'elevator_detector died \[pid \d+, exit code -9\]', g.launched.log())
        assert g.launched.alive()
        k = len(g.records(DIAG_ELEVATOR))
        spawn_t = src.t_s
        new = subprocess.Popen(
            [
                str(BIN / 'svm_detector'),
                '--ros-args',
                '-r',
                '__node:=elevator_detector',
                '-p',
                'surface:=elevator',
                '-p',
                'use_sim_time:=true',
            ],
            env=g.env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:

            def back():
                recs = g.records(DIAG_ELEVATOR)[k:]
                return next(
                    (r for r in recs if r.level == OK and r.values['samples'] != '0'), None
                )

            deadline = time.monotonic() + 30
            while back() is None and time.monotonic() < deadline:
                src.run(0.1, pace_s=0.02)
            rec = back()
            assert rec is not None, [(r.t_s, r.level) for r in g.records(DIAG_ELEVATOR)[k:]]
            # it classifies from the first sample it receives (the window lives in the
            # filter): its first sample is its sample count back from this status. Before it:
            # Python and rclpy starting (about 1.5 s) and DDS discovery (0 to 2.4 s measured)
            first_sample_t = rec.t_s - (int(rec.values['samples']) - 1) / 50.0
            assert first_sample_t - spawn_t <= 5.0, (spawn_t, rec)
        finally:
            new.send_signal(signal.SIGINT)
            assert new.wait(10) == 0
    finally:
        src.node.destroy_node()
        code = g.close()
    assert code == 1  # the launcher says a node died
    text = log.read_text()
    for label in ('imu_filter', 'aileron_detector', 'fault_isolator'):
        assert f'{label} finished cleanly' in text, text[-3000:]


def test_sigterm_stops_every_node_cleanly(tmp_path):
    log = tmp_path / 'graph.log'
    g = Graph(fdi_launch_file(), {'use_sim_time': 'false'}, log)
    try:
        g.wait_for(MONITORS)  # wall-clock statuses: every monitor is up
        g.launched.proc.send_signal(signal.SIGTERM)
        assert g.launched.proc.wait(20) == 0
    finally:
        g.close()
    text = log.read_text()
    for label in ('imu_filter', 'elevator_detector', 'aileron_detector', 'fault_isolator'):
        assert f'{label} finished cleanly' in text, text[-2000:]


def test_without_commands_the_simulator_holds_trim_and_says_so(tmp_path):
    g = Graph(sil_launch_file(), {'real_time_factor': RTF, 'fdi': 'false'}, tmp_path / 'g.log')
    try:
        g.wait_for((DIAG_SIMULATOR,))
        assert g.observer.spin_until(
            lambda: g.observer.latest(DIAG_SIMULATOR).message == 'flying', 30
        )
        os.kill(g.launched.pids()['lqr_controller'], signal.SIGKILL)
        ok = g.observer.spin_until(
            lambda: 'holding trim' in g.observer.latest(DIAG_SIMULATOR).message, 20
        )
        sim = g.observer.latest(DIAG_SIMULATOR)
        assert ok and sim.level == WARN, sim
        t = g.observer.sim_time_s
        g.observer.spin_for(2.0)  # the flight goes on, on trim
        assert g.observer.sim_time_s > t + 1.0
        assert g.observer.latest(DIAG_SIMULATOR).level == WARN
    finally:
        g.close()


def test_the_launch_ends_when_the_flight_does():
    """duration_s:=3: the simulator says the flight is over and exits, and swift-launch
    stops every other node and exits 0 (keep_running:=true would keep them)."""
    domain = next(_DOMAINS)
    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
    launcher = Path(sys.executable).parent / 'swift-launch'
    cmd = [
        str(launcher),
        'swift_sim',
        'sil.launch.xml',
        'duration_s:=3.0',
        'real_time_factor:=5.0',
    ]
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out[-3000:]
    assert 'flight over at t = 3.00 s' in out, out[-3000:]
    assert 'simulator exited: shutting down' in out, out[-3000:]
    for node in ('simulator', 'lqr_controller', 'imu_filter', 'elevator_detector'):
        assert re.search(rf'{node}\S* finished cleanly', out), (node, out[-3000:])


# --- SIL: the effectiveness estimator ------------------------------------------------------
def test_estimator_finds_isolates_and_sizes_an_aileron_loe_in_turbulence(tmp_path_factory):
    """30 % aileron LOE at FAULT_AT_S in light turbulence, through the service, the SVMs on
    the residual models (svm_features:=innovation): the estimator's ERROR names the aileron
    and an LOE, sizes it, and publishes the estimates; the aileron SVM, reading the
    estimator's innovations, raises its ERROR too, the elevator SVM none; nothing before the
    fault."""
    # the flight starts when the imu_filter and the estimator listen to /swift/imu
    g = _sil(
        tmp_path_factory, 'sil_estimator', seed=3, turbulence='light', wait_for_imu_subscribers=2,
        svm_features='innovation',
    )  # fmt: skip
    try:
        g.wait_for((DIAG_EFFECTIVENESS,))
        estimates = []
        g.observer.create_subscription(
            Float64MultiArray,
            EFFECTIVENESS_TOPIC,
            lambda m: estimates.append((g.observer.sim_time_s, list(m.data))),
            SENSOR_SUBSCRIBER_QOS,
        )
        results = g.observer.inject('aileron', 0.3, FAULT_AT_S)
        assert all(ok for ok, _ in results), results
        g.fly_until(FAULT_AT_S + ESTIMATOR_AFTER_S)
        recs = g.records(DIAG_EFFECTIVENESS)
        hit = g.first_error(DIAG_EFFECTIVENESS)
        assert hit is not None, [(r.t_s, r.level, r.message) for r in recs][-20:]
        assert FAULT_AT_S <= hit.t_s <= FAULT_AT_S + ESTIMATOR_DELAY_BOUND_S, hit
        assert hit.values['isolated_surface'] == 'aileron', hit
        last = g.observer.latest(DIAG_EFFECTIVENESS)
        assert last.values['fault_kind'] == 'loe', last
        assert abs(float(last.values['loe_estimate']) - 0.3) <= 0.1, last
        assert abs(float(last.values['effectiveness_aileron']) - 0.7) <= 0.1, last
        assert float(last.values['effectiveness_elevator']) > 0.95, last
        # the topic: [e_elevator, sd_elevator, e_aileron, sd_aileron]
        assert estimates and all(len(d) == 4 for _, d in estimates)
        before = [d for t, d in estimates if t < FAULT_AT_S - 1.0]
        assert before and min(d[2] for d in before) > 0.95
        assert abs(estimates[-1][1][2] - 0.7) <= 0.1
        # the residual SVMs: the aileron's alarm after the fault, the elevator's none
        svm = g.first_error(DIAG_AILERON)
        assert svm is not None, [(r.t_s, r.level, r.message) for r in g.records(DIAG_AILERON)][-9:]
        assert FAULT_AT_S <= svm.t_s <= FAULT_AT_S + RESIDUAL_SVM_DELAY_BOUND_S, svm
        assert g.first_error(DIAG_ELEVATOR) is None, g.first_error(DIAG_ELEVATOR)
        assert 'innovation' in g.launched.log()  # the detectors read /swift/fdi/innovation
        # each runs the alarm rule its model's manifest was calibrated to (parameters at 0)
        for diag, surface in ((DIAG_AILERON, 'aileron'), (DIAG_ELEVATOR, 'elevator')):
            v = g.observer.latest(diag).values
            rule = load_posterior(SHIPPED_MODEL_DIRS['innovation'], surface).alarm_rule('light')
            assert (float(v['threshold']), int(v['persistence'])) == rule, v
        # the isolator hears the estimator and names what it found
        iso = g.observer.latest(DIAG_ISOLATION)
        assert iso.values['isolated_surface'] == 'aileron', iso
        assert iso.values['isolated_by'] == 'estimator' and iso.values['fault_kind'] == 'loe'
        print(
            f'estimator alarm {hit.t_s - FAULT_AT_S:.2f} s, aileron residual SVM '
            f'{svm.t_s - FAULT_AT_S:.2f} s after the fault'
        )
    finally:
        assert g.close() == 0
