"""Robustness: bad requests to a live graph, and bad sensor data through the monitors.

Prints a line per case that went wrong (none, when all is well), then, as its last line, one
JSON object:

* ``bad_requests_tried``, ``bad_requests_refused``: malformed ``/swift/inject_fault``
  requests sent to a running SIL graph (``swift-launch swift_sim sil.launch.xml fdi:=false``,
  its own DDS domain): unknown, empty, huge and mistyped surfaces and kinds, LOE, start times
  and values out of range or not finite, missing, repeated and unknown fields (target: all
  refused); ``faults_after_bad_requests``: the simulator's active faults after them (target
  none: a refused request changes nothing);
* ``false_alarms_bad_data``: actuator alarms (detector, isolator or control-response ERROR
  onsets) raised by the offline graph (``run_offline``, the nodes' rules) on four fault-free
  simulated flights in calm air (seeds 620-626, even: the monitors raise no alarm of their
  own there, so every alarm is the bad data's) into which 10 s of bad data is
  written: values beyond the sensor's range, a dead (all-zero) or frozen sensor, NaN, every
  other sample stamped twice or 0.5 s back, one sample stamped 1e6 s ahead (target 0);
  an alarm made by bad data is an ERROR episode where the same flight without bad data has
  none; ``false_alarms_clean``: the monitors' own false alarms on the clean flights (0
  expected). In light turbulence the elevator SVM's own false alarms move in time after a
  stretch of refused samples, which this measure would count: that is why the flights are calm.

* ``recorder_kill_lost_s``: ``swift-fdi record`` of a 50 Hz IMU stream in real time,
  SIGKILLed at a random point of its third 10 s piece, then ``swift-fdi recover-bag``: the
  sim seconds of samples sent before the kill that the bag lacks, the worst of
  ``recorder_kill_runs`` (target <= 1 s); ``recorder_kill_lost_s_unrecovered``: the same
  before the recovery (the open piece lost).

* ``recorder_lost_samples``: ``swift-fdi demo`` (150 s of flight, its recorder in its own
  process) while a second SIL graph in another DDS domain flies at up to 50x real time on the
  same machine: the IMU samples the bag lacks between its first and last, the worst of
  ``recorder_load_runs`` (target 0); ``recorder_lost_samples_counted``: what the recorder
  counted of them itself, in the bag's ``swift.gaps``.

* ``live_false_alarms``: actuator alarms (ERROR onsets of the isolator, the aileron detector,
  the control-response monitor and the estimator; the elevator detector's own status is the
  spoof's name, and it is killed) in one calm SIL flight of the full graph (seed 2, 5x real
  time, no fault) in which, in turn, a third party publishes an ERROR status named as the
  elevator detector's on /diagnostics for 5 s (``spoof``, from 20 s), the elevator detector
  is SIGKILLed (30 s), the controller is SIGKILLed (45 s) and the IMU filter is SIGKILLed
  (75 s); by cause, target 0 each. ``stale_reported_s``: wall seconds from a kill to its
  consumers saying STALE: the aggregator's ``/swift/actuators/elevator`` after the elevator
  detector (its ``stale_after``, 1.5 s by default: three heartbeats), the aileron
  detector's own status after the IMU filter (its ``stale_after``, 1 s) (target <= 2 s).

Run: ``.venv/bin/python bench/robustness.py``.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
import tempfile
import time

import numpy as np

DOMAIN = 90 + os.getpid() % 9


def bad_requests() -> list[list[tuple[str, object]]]:
    """Requests the inject_fault schema refuses (swift_msgs_py/inject_fault.py)."""
    loe = ('loss_of_effectiveness', 0.5)
    out: list[list[tuple[str, object]]] = []
    # (a NUL inside a string is cut by the transport: 'aileron\0' arrives as 'aileron')
    for surface in (
        'flap',
        '',
        'ELEVATOR',
        'Aileron',
        'throttle',
        'elevator ',
        ' rudder',
        'rudder2',
        'x' * 100_000,
    ):
        out.append([('surface', surface), loe])
    for bad in (
        -0.1,
        -1e-9,
        1.0000001,
        1.5,
        math.nan,
        math.inf,
        -math.inf,
        1e300,
        'half',
        True,
        3,
    ):
        out.append([('surface', 'elevator'), ('loss_of_effectiveness', bad)])
    for bad in (1.0, 7, True, ['elevator']):
        out.append([('surface', bad), loe])
    for start in (-5.0, math.nan, math.inf, 1e300, 1e9, 'now'):
        out.append([('surface', 'aileron'), loe, ('start_time', start)])
    for kind in ('jam', '', 'LOE', 'hard-over', 3, 'x' * 10_000):
        out.append([('surface', 'elevator'), ('kind', kind), ('value', 0.1)])
    for kind, value in (
        ('stuck', 1e6),
        ('stuck', -1.0),
        ('stuck', math.inf),
        ('stuck', 'middle'),
        ('bias', 1e300),
        ('bias', math.nan),
        ('bias', 10.0),
        ('bias', -math.inf),
        ('hard_over', 0.0),
        ('hard_over', 2.0),
        ('hard_over', math.nan),
        ('hard_over', -0.5),
    ):
        out.append([('surface', 'rudder'), ('kind', kind), ('value', value)])
    out += [
        [],
        [loe],
        [('surface', 'elevator')],
        [('surface', 'elevator'), ('kind', 'loe')],
        [('surface', 'elevator'), ('kind', 'stuck')],
        [('surface', 'elevator'), loe, ('priority', 1)],
        [('surface', 'elevator'), ('surface', 'aileron'), loe],
        [('surface', 'elevator'), loe, loe],
        [('surface', 'elevator'), loe, ('value', 0.1)],
        [('surface', 'elevator'), ('kind', 'bias'), ('value', 0.1), loe],
        [('surface', 'elevator'), ('kind', 'bias')],
        [('surface', 'aileron'), ('kind', 'hard_over')],
        [('surface', 'elevator'), ('', 0.5)],
        [('surface', 'elevator'), ('Loss_Of_Effectiveness', 0.5)],
    ]
    return out


def _parameter(name: str, value: object):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue

    pv = ParameterValue()
    if isinstance(value, bool):
        pv.type, pv.bool_value = ParameterType.PARAMETER_BOOL, value
    elif isinstance(value, int):
        pv.type, pv.integer_value = ParameterType.PARAMETER_INTEGER, value
    elif isinstance(value, float):
        pv.type, pv.double_value = ParameterType.PARAMETER_DOUBLE, value
    elif isinstance(value, str):
        pv.type, pv.string_value = ParameterType.PARAMETER_STRING, value
    else:
        pv.type, pv.string_array_value = ParameterType.PARAMETER_STRING_ARRAY, list(value)
    return Parameter(name=name, value=pv)


def live_requests() -> dict:
    """Send every bad request to a running SIL graph; count the refusals."""
    import rclpy
    from swift_fdi.live.graph import GraphObserver, LaunchedGraph, sil_launch_file
    from swift_msgs_py.discovery import discovery_defaults
    from swift_msgs_py.names import DIAG_SIMULATOR

    discovery_defaults(os.environ)
    env = {'ROS_DOMAIN_ID': str(DOMAIN)}
    log = Path(tempfile.mkdtemp(prefix='robustness_')) / 'graph.log'
    args = {'fdi': 'false', 'real_time_factor': '1', 'duration_s': '300'}
    requests = bad_requests()
    refused, accepted = 0, []
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN)
    with LaunchedGraph(sil_launch_file(), args, log, env):
        obs = GraphObserver(name='robustness', context=ctx)
        try:
            for params in requests:
                results = obs.inject(None, parameters=[_parameter(n, v) for n, v in params])
                if any(ok for ok, _ in results) or not results:
                    accepted.append(params)
                else:
                    refused += 1
            obs.spin_until(lambda: obs.latest(DIAG_SIMULATOR) is not None, 10)
            obs.spin_for(1.5)
            sim = obs.latest(DIAG_SIMULATOR)
            active = sim.values.get('active_faults', '?') if sim else '?'
        finally:
            obs.destroy_node()
            rclpy.try_shutdown(context=ctx)
    for params in accepted:
        print(f'accepted: {[(n, str(v)[:40]) for n, v in params]}')
    return {
        'bad_requests_tried': len(requests),
        'bad_requests_refused': refused,
        'faults_after_bad_requests': active,
    }


def _corruptions(t: np.ndarray, imu: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    seg = (t >= 40.0) & (t < 50.0)
    out = {}
    for name, fn in (
        ('beyond range', lambda x: x * 1e6),
        ('dead sensor', lambda x: np.zeros_like(x)),
        ('frozen sensor', lambda x: np.tile(x[:1], (len(x), 1))),
        ('gyro beyond range', lambda x: x + [0, 0, 0, 1e3, 0, 0]),
        ('NaN', lambda x: np.full_like(x, np.nan)),
    ):
        bad = imu.copy()
        bad[seg] = fn(bad[seg])
        out[name] = (t, bad)
    idx = np.flatnonzero(seg)
    dup = t.copy()
    dup[idx[1::2]] = dup[idx[0::2]][: len(idx[1::2])]
    out['duplicate stamps'] = (dup, imu)
    back = t.copy()
    back[idx[1::2]] -= 0.5
    out['stamps 0.5 s back'] = (back, imu)
    future = t.copy()
    future[idx[0]] += 1e6
    out['one stamp 1e6 s ahead'] = (future, imu)
    return out


def _held(level: np.ndarray) -> np.ndarray:
    """Per-sample levels with a dropped sample's -1 holding the level before it: a monitor
    that was in ERROR stays in it over a sample the filter refused (one episode, not one per
    refused sample)."""
    idx = np.where(level >= 0, np.arange(len(level)), 0)
    return level[np.maximum.accumulate(idx)]


def offline_bad_data() -> dict:
    """Actuator alarms raised by bad data on fault-free flights (offline graph)."""
    from swift_fdi.core.control_response import PARAMS_FILE, load_params
    from swift_fdi.core.posterior import SHIPPED_MODEL_DIR, load_posterior
    from swift_fdi.learn.calibrate_response import simulated_flights
    from swift_fdi.offline.pipeline import run_offline
    from swift_msgs_py.levels import ERROR

    detectors = {s: load_posterior(SHIPPED_MODEL_DIR, s) for s in ('elevator', 'aileron')}
    isolator = load_posterior(SHIPPED_MODEL_DIR, 'isolator')
    params = load_params(SHIPPED_MODEL_DIR / PARAMS_FILE)
    monitors = ('elevator', 'aileron', 'isolation', 'control_response')

    def alarm(t, imu, f) -> dict[str, np.ndarray]:
        r = run_offline(
            t, imu, detectors, isolator, demand=(f.t_s, f.command), response_params=params
        )
        return {m: _held(r.level[m]) == ERROR for m in monitors}

    def episodes(on: np.ndarray) -> int:
        return int((on & ~np.r_[False, on[:-1]]).sum())

    clean = bad = 0
    for f in simulated_flights([620, 622, 624, 626], duration_s=90.0):
        base = alarm(f.t_s, f.imu, f)
        clean += sum(episodes(v) for v in base.values())
        for name, (t, imu) in _corruptions(f.t_s, f.imu).items():
            dirty = alarm(t, imu, f)
            # alarms the bad data made: ERROR where the clean flight had none
            by = {m: episodes(dirty[m] & ~base[m]) for m in monitors}
            extra = sum(by.values())
            if extra > 0:
                who = ', '.join(f'{m} {n}' for m, n in by.items() if n)
                print(f'{f.scenario.name}: {name} raised {extra} actuator alarm(s): {who}')
            bad += extra
    return {'false_alarms_bad_data': bad, 'false_alarms_clean': clean}


def recorder_kill(runs: int = 3) -> dict:
    """``swift-fdi record`` of a 50 Hz IMU stream (real time, default 10 s pieces) SIGKILLed
    at a random point in its third piece: the sim seconds of samples sent before the kill
    that the bag lacks, as it is and after ``swift-fdi recover-bag`` (the worst of ``runs``)."""
    import random
    import signal
    import subprocess
    import sys

    import rclpy
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu
    from swift_fdi.offline.bag_reader import read_imu
    from swift_msgs_py.bags import recover_bag
    from swift_msgs_py.names import CLOCK_TOPIC, IMU_TOPIC
    from swift_msgs_py.qos import CLOCK_QOS, SENSOR_QOS

    from swift_msgs_py import conversions as cv

    bin_dir = Path(sys.executable).parent
    rng = random.Random(18)
    lost_before, lost_after = [], []
    for run in range(runs):
        domain = DOMAIN + 10 + run
        bag = Path(tempfile.mkdtemp(prefix='robustness_rec_')) / 'flight'
        env = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
        rec = subprocess.Popen(
            [str(bin_dir / 'swift-fdi'), 'record', str(bag), '--topics', IMU_TOPIC,
             CLOCK_TOPIC, '--use-sim-time'],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=domain)
        node = Node('robustness_imu', context=ctx)
        imu = node.create_publisher(Imu, IMU_TOPIC, SENSOR_QOS)
        clock = node.create_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS)
        try:
            deadline = time.monotonic() + 30
            while imu.get_subscription_count() < 1 or clock.get_subscription_count() < 1:
                if time.monotonic() > deadline:
                    raise RuntimeError('the recorder did not subscribe')
                time.sleep(0.05)
            time.sleep(2.5)  # its readers match this writer a little later
            kill_at = 20.0 + rng.uniform(0.5, 9.5)
            t, start = 0.0, time.monotonic()
            while t < kill_at:
                clock.publish(cv.clock(t))
                imu.publish(cv.imu_msg(t, np.array([0.5, 0.0, -9.8, 0.0, 0.0, 0.0])))
                last_sent = t
                t += 0.02
                time.sleep(max(0.0, start + t - time.monotonic()))
            rec.send_signal(signal.SIGKILL)
            rec.wait(timeout=20)
        finally:
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
            if rec.poll() is None:
                rec.kill()
        lost_before.append(last_sent - float(read_imu(bag).t_s[-1]))
        recover_bag(bag)
        lost_after.append(last_sent - float(read_imu(bag).t_s[-1]))
    return {
        'recorder_kill_lost_s': round(max(lost_after), 3),
        'recorder_kill_lost_s_unrecovered': round(max(lost_before), 3),
        'recorder_kill_runs': runs,
    }


def recorder_under_load(runs: int = 2) -> dict:
    """``swift-fdi demo`` (its SIL graph and its recorder, 150 s of flight at its default
    real-time factor) while a second SIL graph, in another DDS domain, flies as fast as it can
    on the same machine: the IMU samples the simulator published (one every 0.02 s between
    the bag's first and last) that the bag lacks, the worst of ``runs``; and what the
    recorder counted of them itself (``swift.gaps``)."""
    import subprocess
    import sys

    from swift_fdi.live.demo import DEMO_DRAIN_MARGIN_S, DemoConfig
    from swift_fdi.live.graph import LaunchedGraph, sil_launch_file
    from swift_fdi.offline.bag_reader import read_imu
    from swift_msgs_py.bags import read_metadata
    from swift_msgs_py.names import IMU_TOPIC

    bin_dir = Path(sys.executable).parent
    DEMO_END_S = DemoConfig().until_s  # noqa: N806
    lost, counted, walls = [], [], []
    for run in range(runs):
        tmp = Path(tempfile.mkdtemp(prefix='robustness_load_'))
        load_args = {'real_time_factor': '50', 'duration_s': '3000', 'seed': str(run)}
        load_env = {'ROS_DOMAIN_ID': str(DOMAIN + 20 + run)}
        with LaunchedGraph(sil_launch_file(), load_args, tmp / 'load.log', load_env):
            time.sleep(15.0)  # the load is flying before the demo starts
            t0 = time.monotonic()
            r = subprocess.run(
                [str(bin_dir / 'swift-fdi'), 'demo', '--out', str(tmp / 'demo'), '--bag',
                 str(tmp / 'bag')],
                env={**os.environ, 'ROS_DOMAIN_ID': str(DOMAIN + 30 + run)},
                capture_output=True, text=True, timeout=1200,
            )  # fmt: skip
            walls.append(time.monotonic() - t0)
        if r.returncode != 0:
            raise RuntimeError(f'swift-fdi demo failed: {r.stderr.strip()[-500:]}')
        t = read_imu(tmp / 'bag').t_s
        end_s = DEMO_END_S - DEMO_DRAIN_MARGIN_S  # what the demo waits for before it stops
        expected = round((end_s - t[0]) / 0.02) + 1
        lost.append(expected - int(np.sum(t <= end_s + 1e-6)))
        gaps = json.loads(read_metadata(tmp / 'bag')['custom_data'].get('swift.gaps', '{}'))
        counted.append(gaps.get(IMU_TOPIC, [0, 0, 0.0])[1])
    return {
        'recorder_lost_samples': max(lost),
        'recorder_lost_samples_counted': counted[lost.index(max(lost))],
        'recorder_load_runs': runs,
        'recorder_load_demo_wall_s': round(max(walls), 1),
    }


def live_dead_nodes() -> dict:
    """A spoofed status and three killed nodes in one live SIL flight (the module docstring)."""
    import signal

    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    import rclpy
    from swift_fdi.live.graph import GraphObserver, LaunchedGraph, sil_launch_file
    from swift_msgs_py.discovery import discovery_defaults
    from swift_msgs_py.levels import ERROR, STALE
    from swift_msgs_py.names import (
        DIAG_AILERON,
        DIAG_CONTROL_RESPONSE,
        DIAG_EFFECTIVENESS,
        DIAG_ISOLATION,
        DIAGNOSTICS_AGG_TOPIC,
        DIAGNOSTICS_TOPIC,
        status_task,
    )
    from swift_msgs_py.qos import DIAGNOSTICS_QOS

    from swift_msgs_py import conversions as cv

    discovery_defaults(os.environ)
    domain = DOMAIN + 10
    log = Path(tempfile.mkdtemp(prefix='robustness_live_')) / 'graph.log'
    args = {'real_time_factor': '5', 'seed': '2', 'wait_for_imu_subscribers': '2'}
    watched = (DIAG_ISOLATION, DIAG_AILERON, DIAG_CONTROL_RESPONSE, DIAG_EFFECTIVENESS)
    heard: list[tuple[float, float, str, int]] = []  # wall s, sim s, task, level
    trees: list[tuple[float, dict[str, int]]] = []  # wall s, the aggregated tree's levels
    events: dict[str, tuple[float, float]] = {}  # cause -> (wall s, sim s) it began
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    obs = GraphObserver(name='robustness_live', follow_clock=True, context=ctx)

    def on_diagnostics(msg: DiagnosticArray) -> None:
        now = time.monotonic()
        for st in msg.status:
            heard.append((now, obs.sim_time_s, status_task(st.name), cv.status_level(st)))

    def on_tree(msg: DiagnosticArray) -> None:
        trees.append((time.monotonic(), {st.name: cv.status_level(st) for st in msg.status}))

    obs.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_diagnostics, DIAGNOSTICS_QOS)
    obs.create_subscription(DiagnosticArray, DIAGNOSTICS_AGG_TOPIC, on_tree, DIAGNOSTICS_QOS)
    spoof = obs.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS)
    g = LaunchedGraph(sil_launch_file(), args, log, {'ROS_DOMAIN_ID': str(domain)}).start()

    def kill(label: str) -> None:
        os.kill(g.pids()[label], signal.SIGKILL)
        events[label] = (time.monotonic(), obs.sim_time_s)

    try:
        for at_s, cause in (
            (20.0, 'spoof'),
            (30.0, 'elevator_detector'),
            (45.0, 'lqr_controller'),
        ):
            if not obs.fly_until(at_s, alive=g.alive):
                raise RuntimeError(f'the SIL flight stopped before {at_s} s: {log}')
            if cause == 'spoof':
                events[cause] = (time.monotonic(), obs.sim_time_s)
                fake = DiagnosticStatus(
                    level=DiagnosticStatus.ERROR,
                    name='elevator_detector: elevator actuator',
                    message='elevator fault',
                    hardware_id='swift/elevator',
                    values=[KeyValue(key='p_fault', value='0.99')],
                )
                end = time.monotonic() + 5.0
                while time.monotonic() < end:
                    spoof.publish(DiagnosticArray(status=[fake]))
                    obs.spin_for(0.1)
            else:
                kill(cause)
        # the simulator waits for the dead controller (lockstep_timeout, wall), then holds trim
        if not obs.fly_until(75.0, alive=g.alive):
            raise RuntimeError(f'the SIL flight stopped before 75 s: {log}')
        kill('imu_filter')
        obs.spin_for(5.0)
    finally:
        g.stop()
        obs.destroy_node()
        rclpy.try_shutdown(context=ctx)

    # wall times at which each watched status turned ERROR
    rises: dict[str, list[float]] = {}
    for task in watched:
        mine = [(w, lv) for w, _, name, lv in heard if name == task]
        before = [None] + [lv for _, lv in mine[:-1]]
        rises[task] = [
            w for (w, lv), b in zip(mine, before, strict=True) if lv == ERROR and b != ERROR
        ]
    starts = sorted(events.items(), key=lambda kv: kv[1][0])
    out: dict = {'live_flight_s': round(obs.sim_time_s, 1)}
    alarms = {}
    for i, (cause, (w0, _)) in enumerate(starts):
        w1 = starts[i + 1][1][0] if i + 1 < len(starts) else math.inf
        alarms[cause] = 0
        for task, ws in rises.items():
            n = sum(w0 <= w < w1 for w in ws)
            alarms[cause] += n
            if n:
                print(f'{cause}: {task} raised ERROR')
    out['live_false_alarms'] = alarms

    def stale_after_kill(cause: str, seen) -> float | None:
        w0 = events[cause][0]
        return next((round(w - w0, 2) for w, levels in seen if w > w0 and levels), None)

    agg = [(w, t.get('/swift/actuators/elevator') == STALE) for w, t in trees]
    det = [(w, lv == STALE) for w, _, name, lv in heard if name == DIAG_AILERON]
    out['stale_reported_s'] = {
        'aggregator_after_elevator_detector': stale_after_kill('elevator_detector', agg),
        'aileron_detector_after_imu_filter': stale_after_kill('imu_filter', det),
    }
    return out


def main() -> None:
    t0 = time.perf_counter()
    figures = {
        **offline_bad_data(),
        **live_requests(),
        **live_dead_nodes(),
        **recorder_kill(),
        **recorder_under_load(),
    }
    figures['wall_s'] = round(time.perf_counter() - t0, 1)
    print(json.dumps(figures))


if __name__ == '__main__':
    main()
