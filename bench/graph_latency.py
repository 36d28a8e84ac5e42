"""Graph latency: from an Imu message's publication to the monitor's status for that sample.

The monitor graph (``fdi.launch.xml``, wall clock) runs twice in the same run: as a process per
monitor (``composed:=false``) and as one process (``composed:=true``, ``monitor_container``;
figures with the suffix ``_composed``). Imu samples go
to ``/swift/imu`` at 100 Hz and at 1 kHz and the elevator detector's status for each sample
comes back on ``/diagnostics`` (the detector runs with ``status_every_sample``, so each sample
has its status, stamped with the sample's stamp): Imu -> imu_filter -> /swift/imu/filtered ->
svm_detector -> /diagnostics, two hops through two processes. The samples come from
``bench/imu_source.py`` (its own process), stamped with the wall clock at publication (after
a second of warm-up samples); a status's latency is its receipt minus that stamp. The floor,
measured in the same run: two bare rclpy relays in two processes (Imu -> Imu ->
DiagnosticArray, same QoS, same executor), the same hops with no work.

Prints readable lines, then, as its last line, one JSON object:

* ``p50_ms``, ``p99_ms`` (at 100 Hz) and ``p50_ms_1khz``, ``p99_ms_1khz``;
* ``floor_p99_ms`` (the relays at 1 kHz) and ``ratio_p99_vs_floor`` (1 kHz; target <= 2);
  ``floor_p99_ms_100hz`` and ``ratio_p99_vs_floor_100hz`` beside them;
* ``dropped_1khz``: samples of the 1 kHz phase (``--seconds``, 60 by default) without a status
  (target 0);
* ``cpu_percent_per_monitor`` (each monitor process during the 1 kHz phase: filter, two
  detectors, isolator, control response, estimator; or the container), ``cpu_percent_total``,
  ``rss_mb_per_monitor`` (the largest) and ``rss_mb_total`` (target <= 150 composed), and
  that total's anonymous and file-backed parts, ``rss_anon_mb_total``, ``rss_file_mb_total``;
* ``sil_rtf``, ``sil_rtf_composed``, ``sil_rtf_composed_in_process``: the real-time factor
  the whole SIL graph sustains (``sil.launch.xml``, ``real_time_factor:=100`` as an upper
  bound, 50 Hz IMU, lockstep loop): a process per node; the monitors composed; and the
  monitors composed with the controller in the simulator's process
  (``controller_in_simulator:=true``, ``sil_container``);
* ``..._kept`` beside each: the share of the IMU samples flown in that time that reached the
  IMU filter (its status's ``samples`` against the sim time between two of its statuses, at
  the simulator's 50 Hz). The SIL's lockstep loop holds the simulator and the controller to
  each other, not to the monitors: a rate the monitors cannot keep up with loses samples in
  DDS, and a real-time factor is only worth what the monitors kept of it.

``--sil-only`` measures the SIL figures alone, ``--no-sil`` the monitor graph alone.

``--repeats N`` measures the composed graph and the floor N times, alternately (the floor just
after each composed run), and reports each run's figures (``runs_composed``: p99 at 100 Hz and
1 kHz, drops, CPU, the floor's p99 and the ratio) and, as ``ratio_p99_vs_floor_composed``
(and ``_100hz``), the median of the runs' ratios (the floor's figures: their medians): on a
shared 2-core virtual machine one run's p99 is not a measurement of the tail
(docs/benchmarks.md).

``--aggregate false`` runs the monitor graph without the diagnostic_aggregator (a subscriber
of every status besides the probe): it separates the monitors' own latency from what a second
subscriber of ``/diagnostics`` does to it.

Run: ``.venv/bin/python bench/graph_latency.py [--seconds 60] [--repeats 1] [--aggregate
true]``. Uses ROS_DOMAIN_ID 90-92.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import re
import subprocess
import sys
import tempfile
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from swift_fdi.live.graph import GraphObserver, LaunchedGraph, fdi_launch_file, sil_launch_file
from swift_msgs_py.discovery import discovery_defaults
from swift_msgs_py.names import (
    DIAG_ELEVATOR,
    DIAG_IMU_FILTER,
    DIAG_SIMULATOR,
    IMU_TOPIC,
    status_task,
)
from swift_msgs_py.qos import DIAGNOSTICS_QOS
from swift_sim.scenario import OUTPUT_RATE_HZ

HERE = Path(__file__).resolve().parent
#: The monitor processes of each form of the graph (composed:=false / true).
MONITOR_LABELS = {
    False: (
        'imu_filter',
        'elevator_detector',
        'aileron_detector',
        'fault_isolator',
        'control_response',
        'effectiveness_estimator',
    ),
    True: ('monitor_container',),
}


class Probe:
    """Receives the statuses; the latency of each is its receipt (wall clock) minus its
    stamp, which is the wall-clock time the Imu sample was published (bench/imu_source.py,
    another process: the publisher must not share this process's interpreter)."""

    def __init__(self, context, status_name: str) -> None:
        self.node = Node('latency_probe', context=context)
        self.node.create_subscription(
            DiagnosticArray, '/diagnostics', self.callback, DIAGNOSTICS_QOS
        )
        self.status_name = status_name
        self.latency_ms: dict[int, float] = {}
        self.executor = EventsExecutor(context=context)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def callback(self, msg: DiagnosticArray) -> None:
        now = time.time_ns()
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        mine = any(status_task(s.name) == self.status_name for s in msg.status)
        if stamp >= 1_000_000_000 and mine:
            # the stamp went through float seconds in the node (about 0.2 us of rounding)
            self.latency_ms.setdefault(stamp // 10_000, (now - stamp) * 1e-6)

    def run(self, rate_hz: float, seconds: float, env: dict) -> tuple[list[float], int]:
        """Publish for ``seconds`` at ``rate_hz``; latencies (ms) and the samples without a
        status."""
        self.latency_ms.clear()
        src = subprocess.run(
            [sys.executable, str(HERE / 'imu_source.py'), str(rate_hz), str(seconds)],
            env=env,
            capture_output=True,
            text=True,
            timeout=seconds + 120,
            check=True,
        )
        time.sleep(1.0)  # the last statuses
        sent = int(src.stdout.split()[-1])
        return list(self.latency_ms.values()), max(0, sent - len(self.latency_ms))

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        self.node.destroy_node()


def _cpu_s(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


RSS_FIELDS = {'total': 'VmRSS', 'anon': 'RssAnon', 'file': 'RssFile'}


def _rss_mb(pid: int) -> dict[str, float]:
    """A process's resident memory (MB), from one read of its status: all of it
    (``total``), its anonymous part (``anon``: heap, arrays, compiled code) and its
    file-backed part (``file``: the mapped libraries' pages, clean and reclaimable)."""
    text = Path(f'/proc/{pid}/status').read_text()
    return {
        part: int(re.search(rf'{field}:\s+(\d+)', text).group(1)) / 1024.0
        for part, field in RSS_FIELDS.items()
    }


def _pct(lat: list[float], q: float) -> float:
    return float(np.percentile(lat, q)) if lat else float('nan')


def _context(domain: int):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    return ctx


def measure_graph(
    seconds_1khz: float, log_dir: Path, composed: bool, aggregate: bool = True
) -> dict:
    """The monitor graph at 100 Hz and 1 kHz, a process per monitor or composed (with the
    diagnostic_aggregator, or without it)."""
    domain = 90
    ctx = _context(domain)
    params = log_dir / 'latency.yaml'
    params.write_text('/elevator_detector:\n  ros__parameters:\n    status_every_sample: true\n')
    labels = MONITOR_LABELS[composed]
    graph = LaunchedGraph(
        fdi_launch_file(),
        {
            'use_sim_time': 'false',
            'params_file': params,
            'composed': str(composed).lower(),
            'aggregate': str(aggregate).lower(),
        },
        log_path=log_dir / f'fdi_composed_{composed}_{time.monotonic_ns()}.log',
        env={'ROS_DOMAIN_ID': str(domain)},
    ).start()
    probe = Probe(ctx, DIAG_ELEVATOR)
    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
    out: dict = {}
    try:
        lat, dropped = probe.run(100.0, 10.0, env)
        out['p50_ms'], out['p99_ms'] = _pct(lat, 50), _pct(lat, 99)
        out['dropped_100hz'] = dropped
        pids = graph.pids()
        cpu0 = {k: _cpu_s(pids[k]) for k in labels}
        w0 = time.perf_counter()
        lat, dropped = probe.run(1000.0, seconds_1khz, env)
        wall = time.perf_counter() - w0
        cpu = {k: 100.0 * (_cpu_s(pids[k]) - cpu0[k]) / wall for k in labels}
        out['p50_ms_1khz'], out['p99_ms_1khz'] = _pct(lat, 50), _pct(lat, 99)
        out['dropped_1khz'] = dropped
        out['cpu_percent_per_monitor'] = {k: round(v, 1) for k, v in cpu.items()}
        out['cpu_percent_total'] = round(sum(cpu.values()), 1)
        rss = [_rss_mb(pids[k]) for k in labels]
        out['rss_mb_per_monitor'] = round(max(r['total'] for r in rss), 1)
        out['rss_mb_total'] = round(sum(r['total'] for r in rss), 1)
        for part in ('anon', 'file'):
            out[f'rss_{part}_mb_total'] = round(sum(r[part] for r in rss), 1)
    finally:
        probe.close()
        rclpy.try_shutdown(context=ctx)
        graph.stop()
    return out


def measure_floor(seconds: float) -> dict:
    """Two bare relays, the same hops."""
    domain = 91
    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
    relays = [
        subprocess.Popen(
            [sys.executable, str(HERE / 'relay.py'), IMU_TOPIC, '/relay/imu', 'imu'], env=env
        ),
        subprocess.Popen(
            [sys.executable, str(HERE / 'relay.py'), '/relay/imu', '/diagnostics', 'diagnostics'],
            env=env,
        ),
    ]
    ctx = _context(domain)
    probe = Probe(ctx, 'relay')
    try:
        lat100, _ = probe.run(100.0, 10.0, env)
        lat, dropped = probe.run(1000.0, seconds, env)
    finally:
        probe.close()
        rclpy.try_shutdown(context=ctx)
        for r in relays:
            r.send_signal(2)
            r.wait(10)
    return {
        'floor_p50_ms': _pct(lat, 50),
        'floor_p99_ms': _pct(lat, 99),
        'floor_p99_ms_100hz': _pct(lat100, 99),
        'floor_dropped_1khz': dropped,
    }


#: The SIL graphs measured: (figure, launch arguments).
SIL_FORMS = (
    ('sil_rtf', {}),
    ('sil_rtf_composed', {'composed': 'true'}),
    ('sil_rtf_composed_in_process', {'composed': 'true', 'controller_in_simulator': 'true'}),
)


def measure_sil(seconds: float, log_dir: Path, label: str, args: dict) -> tuple[float, float]:
    """The real-time factor the SIL graph sustains, and the share of the IMU samples flown
    meanwhile that the IMU filter received."""
    domain = 92
    ctx = _context(domain)
    obs = GraphObserver(context=ctx, name='rtf_probe')
    graph = LaunchedGraph(
        sil_launch_file(),
        {'real_time_factor': 100, **args},
        log_path=log_dir / f'{label}.log',
        env={'ROS_DOMAIN_ID': str(domain)},
    ).start()
    try:
        flying = lambda: obs.sim_time_s > 5.0 and obs.latest(DIAG_IMU_FILTER) is not None  # noqa: E731
        if not obs.spin_until(flying, 60):
            raise RuntimeError(f'the SIL graph did not fly; see {log_dir / "sil.log"}')
        filt0 = obs.latest(DIAG_IMU_FILTER)
        w0, s0 = time.monotonic(), obs.sim_time_s
        obs.spin_for(seconds)
        rtf = (obs.sim_time_s - s0) / (time.monotonic() - w0)
        filt1 = obs.latest(DIAG_IMU_FILTER)
        if filt0 is None or filt1 is None or filt1.t_s <= filt0.t_s:
            raise RuntimeError(f'no IMU filter statuses to count samples by: {filt0}, {filt1}')
        got = int(filt1.values['samples']) - int(filt0.values['samples'])
        kept = got / ((filt1.t_s - filt0.t_s) * OUTPUT_RATE_HZ)
        status = obs.latest(DIAG_SIMULATOR)
        if status is None or status.message != 'flying':
            raise RuntimeError(f'simulator: {status}')
    finally:
        obs.destroy_node()
        rclpy.try_shutdown(context=ctx)
        graph.stop()
    return rtf, kept


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=60.0, help='length of the 1 kHz phase')
    parser.add_argument('--sil-only', action='store_true', help='the SIL figures alone')
    parser.add_argument('--no-sil', action='store_true', help='the monitor graph alone')
    parser.add_argument(
        '--repeats', type=int, default=1, help='runs of the composed graph and the floor'
    )
    parser.add_argument(
        '--aggregate',
        choices=('true', 'false'),
        default='true',
        help='run the diagnostic_aggregator in the monitor graph',
    )
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error(f'--repeats must be at least 1, got {args.repeats}')
    discovery_defaults(os.environ)
    log_dir = Path(tempfile.mkdtemp(prefix='graph_latency_'))
    figures: dict = {'aggregate': args.aggregate == 'true'}
    if not args.sil_only:
        measure_monitors(args.seconds, log_dir, figures, args.repeats, args.aggregate == 'true')
    for label, sil_args in () if args.no_sil else SIL_FORMS:
        rtf, kept = measure_sil(20.0, log_dir, label, sil_args)
        figures[label], figures[f'{label}_kept'] = rtf, kept
        print(
            f'SIL graph {sil_args or "(defaults)"} sustains {rtf:.1f}x real time; the IMU '
            f'filter received {kept:.1%} of the samples flown'
        )
    print(f'logs in {log_dir}')
    print(
        json.dumps({k: (round(v, 4) if isinstance(v, float) else v) for k, v in figures.items()})
    )


def measure_monitors(
    seconds: float, log_dir: Path, figures: dict, repeats: int = 1, aggregate: bool = True
) -> None:
    """The monitor graph's latency, drops, CPU and memory, a process each and composed, and
    the floor of two bare relays, into ``figures``; the composed graph and the floor
    ``repeats`` times, alternately (the composed graph's figures: its median run by the 1 kHz
    ratio; the ratios and the floor: medians over the runs)."""

    def show(got: dict, what: str) -> None:
        print(
            f'monitor graph, {what}: p50 {got["p50_ms"]:.3f} ms, p99 {got["p99_ms"]:.3f} ms at '
            f'100 Hz; p50 {got["p50_ms_1khz"]:.3f} ms, p99 {got["p99_ms_1khz"]:.3f} ms at '
            f'1 kHz, {got["dropped_1khz"]} dropped'
        )
        print(
            f'  CPU at 1 kHz (%): {got["cpu_percent_per_monitor"]}, total '
            f'{got["cpu_percent_total"]}; RSS total {got["rss_mb_total"]} MB (anonymous '
            f'{got["rss_anon_mb_total"]}, file-backed {got["rss_file_mb_total"]})'
        )

    separate = measure_graph(seconds, log_dir, False, aggregate)
    show(separate, 'a process per monitor')
    runs = []
    for k in range(repeats):
        got = measure_graph(seconds, log_dir, True, aggregate)
        floor = measure_floor(min(seconds, 20.0))
        got.update(floor)
        got['ratio_p99_vs_floor'] = got['p99_ms_1khz'] / floor['floor_p99_ms']
        got['ratio_p99_vs_floor_100hz'] = got['p99_ms'] / floor['floor_p99_ms_100hz']
        show(got, f'composed (one process), run {k + 1} of {repeats}')
        print(
            f'  floor (two bare relays): p99 {floor["floor_p99_ms"]:.3f} ms at 1 kHz, '
            f'{floor["floor_p99_ms_100hz"]:.3f} ms at 100 Hz; ratio p99 '
            f'{got["ratio_p99_vs_floor"]:.2f} at 1 kHz, {got["ratio_p99_vs_floor_100hz"]:.2f} '
            'at 100 Hz (target <= 2)'
        )
        runs.append(got)
    # the composed graph's figures from its median run by the 1 kHz ratio; each ratio and
    # each floor figure the median over the runs (a run's floor can hold a stall of its own)
    median = sorted(runs, key=lambda r: r['ratio_p99_vs_floor'])[(len(runs) - 1) // 2]
    floor_keys = [k for k in median if k.startswith('floor_')]
    floors = {k: float(np.median([r[k] for r in runs])) for k in floor_keys}
    figures.update(separate)
    figures.update(floors)
    figures.update({f'{k}_composed': v for k, v in median.items() if k not in floor_keys})
    for ratio in ('ratio_p99_vs_floor', 'ratio_p99_vs_floor_100hz'):
        figures[f'{ratio}_composed'] = float(np.median([r[ratio] for r in runs]))
    figures['ratio_p99_vs_floor'] = separate['p99_ms_1khz'] / floors['floor_p99_ms']
    figures['ratio_p99_vs_floor_100hz'] = separate['p99_ms'] / floors['floor_p99_ms_100hz']
    if repeats > 1:
        keep = ('p99_ms', 'p99_ms_1khz', 'dropped_1khz', 'cpu_percent_total', 'floor_p99_ms',
                'ratio_p99_vs_floor')  # fmt: skip
        figures['runs_composed'] = [{k: r[k] for k in keep} for r in runs]
    print(
        f'ratio p99 at 1 kHz: {figures["ratio_p99_vs_floor"]:.2f} separate, '
        f'{figures["ratio_p99_vs_floor_composed"]:.2f} composed'
        + (f' (the median of {repeats} runs)' if repeats > 1 else '')
        + ' (target <= 2)'
    )


if __name__ == '__main__':
    main()
