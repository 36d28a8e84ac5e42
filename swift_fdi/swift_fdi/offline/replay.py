"""``swift-fdi replay``: a recorded bag through the monitors, offline and as fast as it goes.

Reads the bag's Imu stream (:mod:`swift_fdi.offline.bag_reader`), checks its rate against the
models' (a stream at another rate is refused, or resampled on request), runs the monitor
graph offline (:mod:`swift_fdi.offline.pipeline`: the nodes' own classes, no DDS) and writes what a
user looks at: each monitor's detection time, the posterior plot, a per-sample CSV, and a
rosbag2 of the DiagnosticArrays the nodes would have published.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from swift_msgs_py.bags import BagWriter
from swift_msgs_py.levels import LEVEL_NAMES
from swift_msgs_py.names import (
    ACTUATOR_DEMAND_TOPIC,
    DETECTOR_DIAG,
    DIAG_CONTROL_RESPONSE,
    DIAG_EFFECTIVENESS,
    DIAGNOSTICS_TOPIC,
)

from swift_fdi.core.control_response import PARAMS_FILE, load_params
from swift_fdi.core.hysteresis import LATCH
from swift_fdi.core.monitor import GAP_PERIODS
from swift_fdi.core.posterior import SHIPPED_MODEL_DIR, load_posterior
from swift_fdi.core.stream_filter import MONITOR_WINDOW
from swift_fdi.offline.bag_reader import BagError, ImuStream, read_imu
from swift_fdi.offline.pipeline import OfflineResult, run_offline

#: A stream whose median rate is within this fraction of the models' is taken as it is.
RATE_TOLERANCE = 0.05
#: When resampling, a step longer than this many input periods is a gap, not interpolated.
RESAMPLE_GAP_PERIODS = 3.0


@dataclass
class Replay:
    """A replayed bag: the stream as read, the stream the monitors saw, and the result."""

    stream: ImuStream
    t_s: np.ndarray
    imu_frd: np.ndarray
    result: OfflineResult
    resampled_from_hz: float | None

    def summary_lines(self) -> list[str]:
        """One line per monitor: when it raised its fault, and the isolation."""
        r, s = self.result, self.stream
        lines = [
            f'{s.bag}: {s.topic}, {len(s)} samples at {s.rate_hz:.3g} Hz'
            + (
                f' (resampled to {1 / np.median(np.diff(self.t_s)):.3g} Hz, {len(self.t_s)} '
                'samples)'
                if self.resampled_from_hz
                else ''
            )
            + f', {self.t_s[0]:.3f} to {self.t_s[-1]:.3f} s, frame {s.frame_id!r}'
        ]
        lines += [f'  bag: {note}' for note in s.notes]
        if r.dropped:
            lines.append(f'  imu filter: {r.dropped} samples dropped (NaN/Inf)')
        for surface, mon in r.detectors.items():
            at = mon.fault_detected_at_s
            t0 = self.t_s[0]
            found = (
                f'fault detected at {at:.2f} s ({at - t0:.2f} s into the bag)'
                if at is not None
                else 'no fault detected'
            )
            lines.append(
                f'  {DETECTOR_DIAG[surface]}: {found}; {mon.alarms} alarm(s); now '
                f'{LEVEL_NAMES[mon.level]} (p_fault {mon.p_fault:.3f})'
            )
        resp = r.response
        if resp is not None:
            at = resp.fault_detected_at_s
            lines.append(
                f'  {DIAG_CONTROL_RESPONSE}: '
                + (
                    f'fault detected at {at:.2f} s ({resp.worst})'
                    if at is not None
                    else 'no fault detected'
                )
                + f'; now {LEVEL_NAMES[resp.level]}'
            )
        est = r.estimator
        if est is not None:
            at = est.fault_detected_at_s
            lines.append(
                f'  {DIAG_EFFECTIVENESS}: '
                + (f'fault detected at {at:.2f} s' if at is not None else 'no fault detected')
                + f'; now {LEVEL_NAMES[est.level]} ({est.message})'
            )
        iso = r.isolator
        if iso.surface:
            lines.append(
                f'  isolation: {iso.surface} (p_aileron {iso.p_aileron:.3f} over '
                f'{iso.samples} samples, from {iso.isolated_at_s:.2f} s)'
            )
        else:
            lines.append('  isolation: nothing to isolate')
        return lines


def check_rate(stream: ImuStream, model_rate_hz: float, resample: bool):
    """(t_s, imu_frd, rate resampled from or None): the stream at the models' rate."""
    rate = stream.rate_hz
    if len(stream) < 2:
        raise BagError(f'{stream.bag}: {stream.topic} has {len(stream)} message: not a stream')
    if abs(rate / model_rate_hz - 1.0) <= RATE_TOLERANCE:
        return stream.t_s, stream.imu_frd, None
    if not resample:
        raise BagError(
            f'{stream.bag}: {stream.topic} runs at {rate:.3g} Hz but the models were trained at '
            f'{model_rate_hz:g} Hz: pass --resample to interpolate it (the detectors were not '
            'trained on interpolated data)'
        )
    t, X = resample_stream(stream.t_s, stream.imu_frd, model_rate_hz, rate)
    return t, X, rate


def resample_stream(
    t_s: np.ndarray, imu: np.ndarray, rate_hz: float, input_rate_hz: float
) -> tuple[np.ndarray, np.ndarray]:
    """Linear interpolation onto a ``rate_hz`` grid within each stretch without a gap
    (longer than :data:`RESAMPLE_GAP_PERIODS` input periods); NaN samples are left out."""
    good = np.isfinite(imu).all(axis=1)
    t, X = t_s[good], imu[good]
    cuts = np.flatnonzero(np.diff(t) > RESAMPLE_GAP_PERIODS / input_rate_hz) + 1
    ts, Xs = [], []
    for seg_t, seg_x in zip(np.split(t, cuts), np.split(X, cuts), strict=True):
        grid = np.arange(seg_t[0], seg_t[-1] + 0.5 / rate_hz, 1.0 / rate_hz)
        grid = grid[grid <= seg_t[-1]]
        ts.append(grid)
        Xs.append(np.column_stack([np.interp(grid, seg_t, seg_x[:, j]) for j in range(6)]))
    return np.concatenate(ts), np.concatenate(Xs)


def replay_bag(
    bag: str | Path,
    topic: str | None = None,
    model_dir: str | Path | None = None,
    frame: str | None = None,
    resample: bool = False,
    turbulence: str = 'light',
    airspeed_mps: float = 15.0,
    latch: bool = LATCH,
) -> Replay:
    """Read ``bag`` and run the monitors over its Imu stream (nothing written); the
    effectiveness estimator too when the bag has the demands (expecting ``turbulence`` about
    ``airspeed_mps``), as the node would with those parameters; ``latch`` as the nodes'
    parameter (a bag of a graph run with ``latch:=false`` replays to its decisions with it
    off)."""
    model_dir = Path(model_dir) if model_dir else SHIPPED_MODEL_DIR
    detectors = {s: load_posterior(model_dir, s) for s in DETECTOR_DIAG}
    isolator = load_posterior(model_dir, 'isolator')
    manifest = isolator.manifest
    stream = read_imu(bag, topic, frame, demand_topic=ACTUATOR_DEMAND_TOPIC)
    t, X, from_hz = check_rate(stream, float(manifest['sample_rate_hz']), resample)
    window = int(manifest.get('filter', {}).get('window', MONITOR_WINDOW))
    # the control-response monitor, when the bag has the demands and the folder its file
    demand, params = stream.demand, None
    if demand is not None and from_hz is None and (model_dir / PARAMS_FILE).exists():
        params = load_params(model_dir / PARAMS_FILE)
    estimator = None
    if demand is not None and from_hz is None:
        estimator = _estimator(turbulence, airspeed_mps, float(manifest['sample_rate_hz']))
    result = run_offline(
        t,
        X,
        detectors,
        isolator,
        window=window,
        demand=demand,
        response_params=params,
        estimator=estimator,
        latch=latch,
        turbulence=turbulence,
    )
    return Replay(stream, t, X, result, from_hz)


def _estimator(turbulence: str, airspeed_mps: float, rate_hz: float):
    """The effectiveness estimator with the node's defaults for what it is not told."""
    from swift_sim.imu import SMALL_UAV_NOISE_STD

    from swift_fdi.estimation.bank import EffectivenessEstimator

    if not 12.0 <= airspeed_mps <= 25.0:
        raise ValueError(f'--airspeed must be 12-25 m/s, got {airspeed_mps:g}')
    return EffectivenessEstimator.for_flight(
        airspeed_mps, turbulence, SMALL_UAV_NOISE_STD, rate_hz
    )


def write_outputs(replay: Replay, out: Path) -> dict[str, Path]:
    """The CSV, the plot and the diagnostics bag of ``replay`` in ``out`` (a new folder, or
    an empty one); their paths."""
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        raise ValueError(f'{out} exists and is not empty: give a new --out folder')
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        'csv': write_csv(replay, out / 'replay.csv'),
        'plot': plot_replay(replay, out / 'replay.png'),
        'diagnostics_bag': write_diagnostics_bag(replay.result, out / 'diagnostics'),
    }
    (out / 'summary.txt').write_text('\n'.join(replay.summary_lines()) + '\n')
    return paths


def write_csv(replay: Replay, path: Path) -> Path:
    """One row per sample: time, the filtered features, each monitor's posterior and level."""
    r = replay.result
    names = list(r.detectors)
    est_cols = _estimator_columns(r)
    with path.open('w', newline='') as f:
        w = csv.writer(f)
        w.writerow(
            ['t_s', 'ax_mps2', 'ay_mps2', 'az_mps2', 'p_radps', 'q_radps', 'r_radps']
            + [f'{s}_p_fault' for s in names]
            + [f'{s}_level' for s in names]
            + ['isolation_p_aileron', 'isolation_level']
            + (['control_response_level'] if r.response is not None else [])
            + est_cols
        )
        for i in range(len(r.t_s)):
            w.writerow(
                [f'{r.t_s[i]:.9f}', *(f'{v:.9g}' for v in r.filtered[i])]
                + [f'{r.p_fault[s][i]:.6g}' for s in names]
                + [LEVEL_NAMES.get(int(r.level[s][i]), 'dropped') for s in names]
                + [f'{r.p_aileron[i]:.6g}', LEVEL_NAMES.get(int(r.level['isolation'][i]), '')]
                + (
                    [LEVEL_NAMES.get(int(r.level['control_response'][i]), '')]
                    if r.response is not None
                    else []
                )
                + [_cell(r, c, i) for c in est_cols]
            )
    return path


def _estimator_columns(r: OfflineResult) -> list[str]:
    """The estimator's CSV columns (none when it did not run)."""
    if r.estimator is None:
        return []
    keys = [k for k in r.estimator_trace if k.startswith('effectiveness')]
    return ['estimator_level', *keys]


def _cell(r: OfflineResult, column: str, i: int) -> str:
    if column == 'estimator_level':
        return LEVEL_NAMES.get(int(r.level['estimator'][i]), '')
    return f'{r.estimator_trace[column][i]:.6g}'


def write_diagnostics_bag(result: OfflineResult, path: Path) -> Path:
    """The statuses the nodes would have published, as /diagnostics DiagnosticArrays."""
    from rclpy.serialization import serialize_message

    from swift_msgs_py import conversions as cv

    with BagWriter(path, [DIAGNOSTICS_TOPIC]) as writer:
        for e in result.events:
            msg = cv.status_array(
                e.t_s, e.name, e.hardware_id, e.status.level, e.status.message, e.status.values
            )
            writer.write(DIAGNOSTICS_TOPIC, int(round(e.t_s * 1e9)), serialize_message(msg))
    return path


def break_at_gaps(t_s: np.ndarray, *series: np.ndarray) -> tuple:
    """(t, each series, the gaps as (start, end) s) with a NaN row inserted in every gap of
    the stamps longer than the monitors' (GAP_PERIODS median steps): a plotted line then breaks
    there instead of drawing across what was not recorded."""
    t = np.asarray(t_s, dtype=float)
    dt = np.diff(t)
    if not len(dt):
        return (t, *series, [])
    k = np.flatnonzero(dt > GAP_PERIODS * np.median(dt)) + 1
    gaps = [(float(t[i - 1]), float(t[i])) for i in k]
    mid = t[k - 1] + 0.5 * dt[k - 1]
    out = [np.insert(np.asarray(y, dtype=float), k, np.nan, axis=0) for y in series]
    return (np.insert(t, k, mid), *out, gaps)


def shade_gaps(axes, gaps: list[tuple[float, float]]) -> None:
    """Grey bands where the recording has no samples (one legend entry)."""
    for ax in axes:
        for j, (a, b) in enumerate(gaps):
            ax.axvspan(a, b, color='0.85', lw=0, label='no samples' if j == 0 else None)


def plot_replay(replay: Replay, path: Path) -> Path:
    """Posteriors over time, thresholds and the alarms, under the filtered rates; the
    recording's gaps as gaps."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    r = replay.result
    names = list(r.detectors)
    t, filtered, p_aileron, *p_fault, gaps = break_at_gaps(
        r.t_s - r.t_s[0], r.filtered, r.p_aileron, *(r.p_fault[s] for s in names)
    )
    p_fault = dict(zip(names, p_fault, strict=True))
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True)
    shade_gaps(axes, gaps)
    ax = axes[0]
    for j, name in zip((3, 4, 5), ('p', 'q', 'r'), strict=True):
        ax.plot(t, filtered[:, j], lw=0.8, label=f'{name} (filtered)')
    ax.set_ylabel('body rate, rad/s (FRD)')
    ax.legend(loc='upper left', fontsize=8)
    ax.set_title(f'{replay.stream.bag.name}: {replay.stream.topic}')
    ax = axes[1]
    for s, mon in r.detectors.items():
        (line,) = ax.plot(t, p_fault[s], lw=0.8, label=f'P({s} fault)')
        if mon.fault_detected_at_s is not None:
            ax.axvline(mon.fault_detected_at_s - r.t_s[0], color=line.get_color(), ls='--')
    thr = next(iter(r.detectors.values())).threshold
    ax.axhline(thr, color='k', lw=0.8, ls=':', label=f'threshold {thr:g}')
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel('posterior')
    ax.legend(loc='upper left', fontsize=8)
    ax = axes[2]
    ax.plot(t, p_aileron, lw=1.0, label='P(aileron), episode mean')
    ax.axhline(0.5, color='k', lw=0.8, ls=':')
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel('isolator')
    ax.set_xlabel(f'time since {r.t_s[0]:.2f} s, s')
    ax.legend(loc='upper left', fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
