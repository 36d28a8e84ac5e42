"""Fly a campaign and score every flight through the monitors as the nodes run them.

Each flight is simulated, then replayed through :func:`swift_fdi.offline.pipeline.run_offline`
(the nodes' classes; its batch posteriors are tested equal to the per-sample ones), and the
statuses it would have published are read back as a user reads ``/diagnostics``: an alarm is
a status turning ERROR, the surface a monitor names is the one in that status. Beside the
monitors, the oracle (:mod:`swift_fdi.scorecard.oracle`) tests the same IMU and commands.
A flight's score is small (counts, times, histograms), so a campaign of thousands of flights
runs through joblib on one machine or a Dask cluster and is reduced in :mod:`.scoring`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math
from pathlib import Path

import joblib
import numpy as np
from swift_msgs_py.levels import ERROR
from swift_msgs_py.names import (
    DETECTOR_DIAG,
    DIAG_CONTROL_RESPONSE,
    DIAG_EFFECTIVENESS,
    DIAG_ISOLATION,
    FEATURE_SETS,
    KEY_ISOLATED_SURFACE,
)
from swift_sim.airframe import SURFACES, SWIFT
from swift_sim.dynamics import PD, PE, PHI, THETA
from swift_sim.flight import simulate
from swift_sim.scenario import OUTPUT_RATE_HZ
from threadpoolctl import threadpool_limits
from tqdm.auto import tqdm

from swift_fdi.core.control_response import PAIRS, PARAMS_FILE, load_params
from swift_fdi.core.hysteresis import set_indices
from swift_fdi.core.posterior import SHIPPED_MODEL_DIR, SHIPPED_MODEL_DIRS, load_posterior
from swift_fdi.core.residual import cusum_scores
from swift_fdi.core.stream_filter import MONITOR_WINDOW
from swift_fdi.estimation.bank import EffectivenessEstimator, alarm_threshold
from swift_fdi.estimation.model_filter import Hypothesis, threshold_for
from swift_fdi.offline.pipeline import run_offline
from swift_fdi.scorecard.oracle import Oracle, lost_at
from swift_fdi.scorecard.protocol import FlightSpec, Protocol

#: The monitors scored, with the diagnostic status each publishes. The residual rows are the
#: same three SVM nodes with ``features:=innovation`` (the residual models, beside the
#: estimator), replayed as a second graph on the same flight.
MONITORS: dict[str, str] = {
    'elevator_svm': DETECTOR_DIAG['elevator'],
    'aileron_svm': DETECTOR_DIAG['aileron'],
    'isolator': DIAG_ISOLATION,
    'control_response': DIAG_CONTROL_RESPONSE,
    'estimator': DIAG_EFFECTIVENESS,
    'elevator_residual_svm': DETECTOR_DIAG['elevator'],
    'aileron_residual_svm': DETECTOR_DIAG['aileron'],
    'residual_isolator': DIAG_ISOLATION,
}
#: The monitors of the residual graph, and the SVM monitors of each graph by surface.
RESIDUAL_MONITORS = ('elevator_residual_svm', 'aileron_residual_svm', 'residual_isolator')
SVM_MONITORS: dict[str, dict[str, str]] = {
    'imu': {s: f'{s}_svm' for s in DETECTOR_DIAG},
    'innovation': {s: f'{s}_residual_svm' for s in DETECTOR_DIAG},
}
ESTIMATOR = 'estimator'
ORACLE = 'oracle'
#: Threshold sweeps of the delay/false-alarm curves: the detectors' posterior threshold, and
#: the oracle's false-alarm budget (per hour) through Lorden's bound.
SVM_THRESHOLDS: tuple[float, ...] = (0.5, 0.7, 0.9, 0.95, 0.99, 0.995, 0.999, 0.9999)
ORACLE_BUDGETS: tuple[float, ...] = (1000.0, 100.0, 10.0, 1.0, 0.1, 0.01, 0.001)
#: ... and the control-response monitor's thresholds, times these factors.
RESPONSE_SCALES: tuple[float, ...] = (0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 5.0)
#: Reliability bins of the posteriors, and every how many samples one is taken.
CALIBRATION_BINS = 10
CALIBRATION_STRIDE = 10
#: The LOE estimate is scored this long after the detection (issue 16's target).
MAGNITUDE_AFTER_S = 5.0


@dataclass(frozen=True)
class Models:
    """The monitors' models, loaded once per worker (digest-checked by load_posterior)."""

    model_dir: str

    def load(self):
        d = Path(self.model_dir)
        detectors = {s: load_posterior(d, s) for s in DETECTOR_DIAG}
        isolator = load_posterior(d, 'isolator')
        params = load_params(d / PARAMS_FILE) if (d / PARAMS_FILE).exists() else None
        return detectors, isolator, params


def check_models(model_dir: str | Path, sample_rate_hz: float, feature_set: str = 'imu') -> str:
    """The model folder of ``feature_set``'s models, checked to fit the campaign (digests,
    features, rate); ValueError if not."""
    d = Path(model_dir) if model_dir else SHIPPED_MODEL_DIRS[feature_set]
    detectors, isolator, _ = Models(str(d)).load()
    want = list(FEATURE_SETS[feature_set])
    for name, loaded in (*detectors.items(), ('isolator', isolator)):
        features = loaded.manifest.get('features')
        if features is not None and list(features) != want:
            raise ValueError(
                f'model {name} in {d} reads features {features}, the {feature_set} monitors '
                f'give {want}'
            )
        rate = float(loaded.manifest['sample_rate_hz'])
        if abs(rate - sample_rate_hz) > 1e-9:
            raise ValueError(
                f'model {name} in {d} is trained at {rate:g} Hz, the campaign flies at '
                f'{sample_rate_hz:g} Hz'
            )
    return str(d)


_CACHE: dict[str, tuple] = {}


def _models(model_dir: str) -> tuple:
    if model_dir not in _CACHE:
        _CACHE[model_dir] = Models(model_dir).load()
    return _CACHE[model_dir]


def _onsets(events, task: str) -> list[tuple[float, dict]]:
    """(time, values) of every status about ``task`` that turned ERROR."""
    out, level = [], None
    for e in events:
        if e.task != task:
            continue
        if e.status.level == ERROR and level != ERROR:
            out.append((e.t_s, e.status.values))
        level = e.status.level
    return out


def _named_surface(monitor: str, values: dict) -> str:
    if monitor.endswith('_svm'):
        return monitor.split('_')[0]
    if monitor in ('isolator', 'residual_isolator', ESTIMATOR):
        return values.get(KEY_ISOLATED_SURFACE, '')
    channel = values.get('worst_channel', '')
    return SURFACES[PAIRS[channel][0]] if channel in PAIRS else ''


def _reliability(p: np.ndarray, label: np.ndarray) -> np.ndarray:
    """(3, bins): samples, sum of posteriors, sum of labels per posterior bin."""
    ok = np.isfinite(p)
    p, label = p[ok][::CALIBRATION_STRIDE], label[ok][::CALIBRATION_STRIDE]
    b = np.clip((p * CALIBRATION_BINS).astype(int), 0, CALIBRATION_BINS - 1)
    out = np.zeros((3, CALIBRATION_BINS))
    np.add.at(out[0], b, 1.0)
    np.add.at(out[1], b, p)
    np.add.at(out[2], b, label.astype(float))
    return out


def _excursion_peaks(g: np.ndarray) -> np.ndarray:
    """Peak of every excursion of a CUSUM above 0 (one false alarm each when above h)."""
    pos = g > 0
    if not pos.any():
        return np.zeros(0)
    starts = np.flatnonzero(pos & ~np.r_[False, pos[:-1]])
    ends = np.flatnonzero(pos & ~np.r_[pos[1:], False])
    return np.array([g[a : b + 1].max() for a, b in zip(starts, ends, strict=True)])


def _first_at_or_after(t: np.ndarray, hit: np.ndarray, t0: float) -> float | None:
    idx = np.flatnonzero(hit & (t >= t0))
    return float(t[idx[0]] - t0) if len(idx) else None


def _rises_before(on: np.ndarray, t: np.ndarray, t_f: float) -> int:
    """How many times ``on`` turned true before ``t_f`` (a status turning ERROR)."""
    rise = on & ~np.r_[False, on[:-1]]
    return int((rise & (t < t_f - 1e-9)).sum())


def _response_sweep(rs: dict, params, t: np.ndarray, t_f: float) -> list[tuple]:
    """(alarms before the fault, delay) at each of :data:`RESPONSE_SCALES` times the
    monitor's thresholds, from its own scores (the hysteresis over the whole record)."""
    scores = cusum_scores(rs['stats'], rs['breaks'], params)
    times = t[rs['index']]
    rows = []
    for scale in RESPONSE_SCALES:
        above = np.zeros(len(times), dtype=bool)
        for name, sc in scores.items():
            above |= sc > scale * params.threshold[name]
        on_t = times[set_indices(above, params.persistence)]
        after = on_t[on_t >= t_f - 1e-9]
        rows.append(
            (int((on_t < t_f - 1e-9).sum()), float(after[0] - t_f) if len(after) else None)
        )
    return rows


def hypotheses(protocol_cells, stuck_at: dict[str, float]) -> list[tuple[object, Hypothesis]]:
    """The oracle's hypothesis for each fault cell: a stuck surface at ``stuck_at`` (by
    surface), a hard-over to the upper stop and a +2 degree bias (a fault flight's own
    direction and sign replace these: the oracle knows its fault)."""
    out = []
    for cell in protocol_cells:
        value = {
            'loe': cell.level,
            'stuck': stuck_at[cell.surface],
            'hard_over': 1.0,
            'bias': math.radians(2.0),
        }[cell.kind]
        out.append((cell, Hypothesis(cell.surface, cell.kind, value)))
    return out


def score_flight(
    spec: FlightSpec, model_dir: str, cells: Sequence, residual_dir: str | None = None
) -> dict:
    """Fly one campaign flight and score every monitor and the oracle on it, on one BLAS
    thread: Dask's and loky's workers run one, and a BLAS on two threads sums in another
    order (the estimator's LOE 1e-10 apart), so every engine gives the same figures.
    ``residual_dir``: the residual models (default: the shipped ones)."""
    with threadpool_limits(limits=1):
        return _score_flight(spec, model_dir, cells, residual_dir)


def flight_cost(flight, before_s: float = math.inf) -> dict[str, float]:
    """What the surfaces' motion costs a flight, before ``before_s`` (a fault): RMS of the
    pitch and roll attitude off their start (rad), of the altitude off its start and of the
    cross-track position (east of the start: the trim heads north) (m), and the servo
    activity, the RMS rate of the elevator's and the aileron's actual deflection (rad/s)."""
    keep = flight.t_s < before_s
    x, act = flight.state[keep], flight.actual[keep]
    dt = float(flight.t_s[1] - flight.t_s[0])

    def rms(v) -> float:
        return float(np.sqrt(np.mean(np.square(v)))) if len(v) else math.nan

    cost = {
        'pitch_rms_rad': rms(x[:, THETA] - x[0, THETA]),
        'roll_rms_rad': rms(x[:, PHI] - x[0, PHI]),
        'altitude_rms_m': rms(x[:, PD] - x[0, PD]),
        'cross_track_rms_m': rms(x[:, PE] - x[0, PE]),
    }
    for s in ('elevator', 'aileron'):
        cost[f'{s}_rate_rms_radps'] = rms(np.diff(act[:, SURFACES.index(s)]) / dt)
    return cost


def _score_flight(spec: FlightSpec, model_dir: str, cells: Sequence, residual_dir=None) -> dict:
    scenario = spec.scenario()  # designs the flight's LQR: once
    flight = simulate(scenario)
    out: dict = {'index': spec.index, 'status': flight.status, 'end_time_s': flight.end_time_s}
    if not flight.ok:
        return out
    detectors, isolator, params = _models(model_dir)
    rate = scenario.output_rate_hz
    window = int(isolator.manifest.get('filter', {}).get('window', MONITOR_WINDOW))
    cond = spec.condition
    est = EffectivenessEstimator.for_flight(
        cond.airspeed_mps, cond.turbulence, scenario.imu.noise_std, rate
    )
    model = est.model  # the oracle's too
    result = run_offline(
        flight.t_s,
        flight.imu,
        detectors,
        isolator,
        window=window,
        demand=(flight.t_s, flight.command),
        response_params=params,
        estimator=est,
        record_no_fault_run=True,
        latch=False,  # every confirmation counts as an alarm (an operator resets each)
        estimator_innovations=True,  # for the residual graph
        turbulence=cond.turbulence,
    )
    # the residual graph: the SVM nodes with features:=innovation beside the estimator, whose
    # statuses and innovations are the first graph's (the same samples through the same
    # deterministic estimator; replaying it again gave the same, at twice the time)
    res_det, res_iso, _ = _models(residual_dir or str(SHIPPED_MODEL_DIRS['innovation']))
    residual = run_offline(
        flight.t_s,
        flight.imu,
        res_det,
        res_iso,
        window=window,
        demand=(flight.t_s, flight.command),
        latch=False,
        estimator_of=result,
        turbulence=cond.turbulence,  # the detectors' alarm rule, as the launch gives it
    )
    t = flight.t_s
    t_f = spec.fault_time_s if spec.cell is not None else math.inf
    monitors = {}
    for mon, diag in MONITORS.items():
        onsets = _onsets((residual if mon in RESIDUAL_MONITORS else result).events, diag)
        after = [(ts, v) for ts, v in onsets if ts >= t_f - 1e-9]
        monitors[mon] = {
            'alarms_before_fault': sum(ts < t_f - 1e-9 for ts, _ in onsets),
            'delay_s': after[0][0] - t_f if after else None,
            'named': _named_surface(mon, after[0][1]) if after else None,
        }
    # threshold sweeps of the detectors (the node's hysteresis rule at each threshold, with
    # each model's own persistence)
    sweep = {}
    for (s, mon), res, dets in (
        *((x, result, detectors) for x in SVM_MONITORS['imu'].items()),
        *((x, residual, res_det) for x in SVM_MONITORS['innovation'].items()),
    ):
        p = res.p_fault[s]
        persistence = dets[s].alarm_rule(cond.turbulence)[1]
        rows = []
        for thr in SVM_THRESHOLDS:
            on = set_indices(p > thr, persistence)
            on_t = t[on]
            rows.append(
                (
                    int((on_t < t_f - 1e-9).sum()),
                    float(on_t[on_t >= t_f - 1e-9][0] - t_f)
                    if (on_t >= t_f - 1e-9).any()
                    else None,
                )
            )
        sweep[mon] = rows
    if result.response_stats is not None and params is not None:
        sweep['control_response'] = _response_sweep(
            result.response_stats, params.for_turbulence(cond.turbulence), t, t_f
        )
    # the effectiveness estimator: the kind and LOE it names 5 s after its alarm, and its
    # threshold swept over the false-alarm budgets (its bank's margin over the threshold)
    tr = result.estimator_trace
    d = monitors[ESTIMATOR]['delay_s']
    monitors[ESTIMATOR].update(kind=None, loe=None)
    if d is not None:
        k = min(
            int(np.searchsorted(t, t_f + d - 1e-9)) + round(MAGNITUDE_AFTER_S * rate), len(t) - 1
        )
        loe = tr['loe'][k]
        monitors[ESTIMATOR].update(
            kind=tr['kind'][k] or None, loe=float(loe) if np.isfinite(loe) else None
        )
    g_max = np.nan_to_num(tr['margin_nats'], nan=-np.inf) + est.threshold
    budgets = [alarm_threshold(est.n_detect, b, rate) for b in ORACLE_BUDGETS]
    sweep[ESTIMATOR] = [
        (_rises_before(g_max >= h, t, t_f), _first_at_or_after(t, g_max >= h, t_f))
        for h in budgets
    ]
    # the oracle (its no-fault filter is the estimator's: run once for both when it could be)
    orc = Oracle(model, SWIFT.limits())
    run = tr.get('no_fault_run') or orc.run(flight.command, flight.imu)
    lost = lost_at(run[0])
    hs = [threshold_for(b, rate) for b in ORACLE_BUDGETS]
    oracle = {'lost_at_s': None if lost is None else float(t[lost])}
    if spec.cell is None:
        stuck_at = {s: float(model.u0[SURFACES.index(s)]) for s in DETECTOR_DIAG}
        for cell, hyp in hypotheses(cells, stuck_at):
            peaks = _excursion_peaks(orc.statistic(hyp, flight.command, flight.imu, run))
            oracle[cell.name] = [int((peaks >= h).sum()) for h in hs]
    else:
        # the oracle knows the fault: a stuck surface's position at onset, a sign
        k0 = min(int(np.searchsorted(t, t_f - 1e-9)), len(t) - 1)
        surface = spec.cell.surface
        stuck_at = {surface: float(flight.actual[k0, SURFACES.index(surface)])}
        hyp = dict((c.name, h) for c, h in hypotheses([spec.cell], stuck_at))[spec.cell.name]
        if spec.cell.kind in ('hard_over', 'bias'):
            hyp = Hypothesis(hyp.surface, hyp.kind, spec.fault().value)
        g = orc.statistic(hyp, flight.command, flight.imu, run)
        oracle['delays'] = [_first_at_or_after(t, g >= h, t_f) for h in hs]
    # posterior calibration: each detector against its surface's fault, the isolator's
    # P(aileron) against an aileron fault while it is isolating
    active = flight.fault_active
    calib = {
        f'{s}_svm': _reliability(result.p_fault[s], active[:, SURFACES.index(s)])
        for s in DETECTOR_DIAG
    }
    calib['isolator'] = _reliability(result.p_aileron, active[:, SURFACES.index('aileron')])
    for s, mon in SVM_MONITORS['innovation'].items():
        calib[mon] = _reliability(residual.p_fault[s], active[:, SURFACES.index(s)])
    calib['residual_isolator'] = _reliability(
        residual.p_aileron, active[:, SURFACES.index('aileron')]
    )
    calib[ESTIMATOR] = np.sum(
        [_reliability(tr[f'p_{s}'], active[:, SURFACES.index(s)]) for s in est.surfaces],
        axis=0,
    )
    out.update(
        monitors=monitors,
        sweep=sweep,
        oracle=oracle,
        calibration={k: v.tolist() for k, v in calib.items()},
        flight_s=float(t[-1] - t[0] + 1.0 / rate),
        samples=len(t),
        cost=flight_cost(flight, t_f),
    )
    return out


def run_campaign(
    protocol: Protocol,
    model_dir: str | Path | None = None,
    workers: int = 1,
    dask: str | None = None,
    progress: bool = True,
    residual_dir: str | Path | None = None,
) -> list[dict]:
    """Score every flight of ``protocol``; in index order whatever the engine. ``dask`` is
    a scheduler address (or ``'local'`` for a LocalCluster of ``workers`` processes);
    ``residual_dir`` the residual models (default: the shipped ones)."""
    model_dir = check_models(model_dir or SHIPPED_MODEL_DIR, OUTPUT_RATE_HZ)
    residual_dir = check_models(residual_dir or '', OUTPUT_RATE_HZ, 'innovation')
    specs = protocol.flights()
    cells = protocol.cells()
    jobs = (joblib.delayed(score_flight)(s, model_dir, cells, residual_dir) for s in specs)
    bar = dict(total=len(specs), desc='scorecard flights', unit='flight', disable=not progress)
    if dask is None:
        parallel = joblib.Parallel(n_jobs=workers, return_as='generator', batch_size=4)
        results = list(tqdm(parallel(jobs), **bar))
    else:
        results = _run_dask(dask, workers, specs, model_dir, cells, bar, residual_dir)
    return sorted(results, key=lambda r: r['index'])


def _run_dask(
    address: str, workers: int, specs, model_dir, cells, bar, residual_dir=None
) -> list[dict]:
    """The same flights on a Dask distributed cluster (client.map, results as they come)."""
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    try:
        if address == 'local':
            cluster = LocalCluster(
                n_workers=max(1, workers),
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
            )
            client = Client(cluster)
        else:
            client = Client(address, timeout='10s')
    except (OSError, TimeoutError) as exc:
        if cluster is not None:
            cluster.close()
        raise ConnectionError(f'no Dask scheduler answers at {address!r} ({exc})') from exc
    try:
        futures = client.map(
            score_flight,
            specs,
            model_dir=model_dir,
            cells=cells,
            residual_dir=residual_dir,
            pure=False,
        )
        results = []
        for fut in tqdm(as_completed(futures), **bar):
            results.append(fut.result())
        return results
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
