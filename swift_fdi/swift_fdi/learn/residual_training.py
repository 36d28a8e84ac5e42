"""The residual SVMs: the paper's three models (elevator, aileron, isolator) on residual features.

The paper's SVMs classify the moving mean of the IMU. With both loops closed the controller
hides a fault from that within a second, and turbulence moves the IMU more than a fault does
(their false alarms, docs/scorecard.md). The residual models classify what the aircraft did
against what its model says it should have done under the same surface demands: the
effectiveness estimator's no-fault innovations over their standard deviations
(:mod:`swift_fdi.estimation.residuals`), filtered as the IMU is (the causal mean over
:data:`~swift_fdi.core.stream_filter.MONITOR_WINDOW` samples). Same SVM, same Bayesian tuning
(by grouped, whole-flight cross-validation), same Platt posteriors, same node rule.

Flights (:func:`residual_plan`): the scorecard's conditions with the pilot's excitation (calm,
light and moderate turbulence at 15 and 17 m/s), per condition two nominal flights and, on the
elevator and the aileron, LOE 30 and 60 %, stuck and hard-over; the fault at a time drawn in
[40, 80] s, the flight 40 s longer. Training seeds from :data:`TRAINING_SEED`, evaluation seeds
from :data:`EVALUATION_SEED`: development seeds, apart from the scorecard's (>= 1,000,000).
The plan and the features were chosen on development flights of seeds 606,000-606,999 before
any scoring flight was flown with these models.
"""

from __future__ import annotations

from collections.abc import Callable
import math

import numpy as np
from swift_sim.flight import simulate
from threadpoolctl import threadpool_limits

from swift_fdi.core.posterior import alarm_rule_of
from swift_fdi.core.stream_filter import MONITOR_RATE_HZ, MONITOR_WINDOW, RESET_AFTER_S
from swift_fdi.learn.alarm_rule import alarm_outcome, posterior_trace
from swift_fdi.learn.features import Dataset, concatenate
from swift_fdi.learn.svm import SVMClassifier
from swift_fdi.learn.training import AILERON, ELEVATOR, TrainedMonitors, tune_and_fit
from swift_fdi.learn.tuning import N_EVALUATIONS
from swift_fdi.scorecard.protocol import Condition, FaultCell, FlightSpec

#: First seed of the training and of the evaluation flights (development seeds).
TRAINING_SEED = 606000
EVALUATION_SEED = 606500
CONDITIONS: tuple[Condition, ...] = tuple(
    Condition(turbulence, 'pilot', v)
    for turbulence in ('none', 'light', 'moderate')
    for v in (15.0, 17.0)
)
CELLS: tuple[FaultCell | None, ...] = (
    None,
    None,
    *(
        FaultCell(s, kind, level)
        for s in ('elevator', 'aileron')
        for kind, level in (('loe', 0.3), ('loe', 0.6), ('stuck', None), ('hard_over', None))
    ),
)
#: The fault's time is drawn in this range (s); the flight goes on this long after it.
FAULT_TIME_RANGE_S = (40.0, 80.0)
AFTER_FAULT_S = 40.0
#: Every STRIDE-th filtered sample trains (1 Hz): 60 flights give some 7,000 per detector.
RESIDUAL_STRIDE = 50
#: Folds of the grouped cross-validation (whole flights).
N_SPLITS = 5


def residual_plan(seed: int = TRAINING_SEED, repeats: int = 1) -> list[FlightSpec]:
    """Every condition x cell, ``repeats`` times, seeds from ``seed`` on."""
    out = []
    for _ in range(repeats):
        for cond in CONDITIONS:
            for cell in CELLS:
                s = seed + len(out)
                rng = np.random.default_rng(s)
                t_f = float(rng.uniform(*FAULT_TIME_RANGE_S))
                sign = 1.0 if rng.random() < 0.5 else -1.0
                out.append(FlightSpec(len(out), cond, cell, s, t_f, sign, t_f + AFTER_FAULT_S))
    return out


def flight_innovations(spec: FlightSpec) -> dict | None:
    """Fly ``spec`` and return its filtered normalised innovations (``X`` (n, 6), NaN rows
    where there is none), stamps, the faulty surface (or None) and the fault time; None for
    a flight that ended early (its last samples are a crash)."""
    from swift_fdi.estimation.bank import EffectivenessEstimator
    from swift_fdi.estimation.residuals import evidence_innovations

    with threadpool_limits(limits=1):  # the same sums on every engine (campaign.score_flight)
        scenario = spec.scenario()
        flight = simulate(scenario)
        if not flight.ok:
            return None
        cond = spec.condition
        est = EffectivenessEstimator.for_flight(
            cond.airspeed_mps,
            cond.turbulence,
            scenario.imu.noise_std,
            scenario.output_rate_hz,
            identify=False,  # the no-fault filter's innovations do not depend on it
        )
        _, rec = est.update(flight.command, flight.imu, record=True)
        z = evidence_innovations(rec[0], rec[2], est.stalled)
    return _feature_flight(spec, scenario.name, flight.t_s, z)


def flight_filtered_imu(spec: FlightSpec) -> dict | None:
    """:func:`flight_innovations`' record of ``spec`` with the filtered IMU as ``X``: what
    the paper's models classify, as the imu_filter node gives it to them."""
    with threadpool_limits(limits=1):
        scenario = spec.scenario()
        flight = simulate(scenario)
    if not flight.ok:
        return None
    return _feature_flight(spec, scenario.name, flight.t_s, flight.imu)


def _feature_flight(spec: FlightSpec, name: str, t_s: np.ndarray, z: np.ndarray) -> dict:
    """The record of one flown ``spec``: the causal moving mean of its finite feature rows
    ``z`` (NaN rows stay NaN: no sample reaches the node there), stamps and its fault."""
    from swift_fdi.offline.batch import stream_filter_batch

    t_s = np.asarray(t_s, dtype=float)
    ok = np.isfinite(z).all(axis=1)
    X = np.full(z.shape, np.nan)
    if ok.any():
        X[ok], _ = stream_filter_batch(
            t_s[ok], z[ok], MONITOR_WINDOW, RESET_AFTER_S, MONITOR_RATE_HZ
        )
    cell = spec.cell
    return {
        'name': name,
        'seed': spec.seed,
        'condition': spec.condition.name,
        'turbulence': spec.condition.turbulence,
        'cell': None if cell is None else cell.name,
        'surface': None if cell is None else cell.surface,
        'fault_time_s': spec.fault_time_s if cell is not None else math.inf,
        't_s': t_s,
        'X': X,
    }


#: How each feature set's flights are flown: what its models classify.
FEATURE_FLIGHTS: dict[str, Callable[[FlightSpec], dict | None]] = {
    'imu': flight_filtered_imu,
    'innovation': flight_innovations,
}


def fly_features(
    specs: list[FlightSpec], features: str = 'innovation', n_jobs: int = 2, progress: bool = True
) -> list[dict]:
    """The flights of ``specs`` in parallel (joblib) with the ``features`` their models
    classify (:data:`FEATURE_FLIGHTS`), the flights that ended early left out."""
    from joblib import Parallel, delayed
    from tqdm.auto import tqdm

    fly = FEATURE_FLIGHTS[features]
    out = Parallel(n_jobs=n_jobs, return_as='generator')(delayed(fly)(s) for s in specs)
    bar = tqdm(out, total=len(specs), desc='flights', disable=not progress, leave=False)
    return [f for f in bar if f is not None]


def residual_datasets(flights: list[dict], stride: int = RESIDUAL_STRIDE) -> dict[str, Dataset]:
    """The three training sets: each detector learns every flight, label 1 where its own
    surface's fault is active (the other surface's fault is a 0: what it must not call its
    own); the isolator the faulty samples (0 = elevator, 1 = aileron). Groups = flight."""
    per = []
    for g, f in enumerate(flights):
        rows = np.flatnonzero(np.isfinite(f['X']).all(axis=1))[::stride]
        faulty = f['t_s'][rows] >= f['fault_time_s']
        per.append((f, rows, faulty, g))
    out: dict[str, Dataset] = {}
    for surface in ('elevator', 'aileron'):
        parts = []
        for f, rows, faulty, g in per:
            y = (faulty & (f['surface'] == surface)).astype(int)
            parts.append(Dataset(f['X'][rows], y, f['t_s'][rows], np.full(len(rows), g)))
        out[surface] = concatenate(parts)
    parts = []
    for f, rows, faulty, g in per:
        if f['surface'] is None or not faulty.any():
            continue
        r = rows[faulty]
        label = ELEVATOR if f['surface'] == 'elevator' else AILERON
        parts.append(Dataset(f['X'][r], np.full(len(r), label), f['t_s'][r], np.full(len(r), g)))
    out['isolator'] = concatenate(parts)
    return out


def train_residual_monitors(
    flights: list[dict],
    n_evaluations: int = N_EVALUATIONS,
    seed: int = 0,
    n_jobs: int = 2,
    progress: bool = True,
    log: Callable[[str], None] = print,
) -> TrainedMonitors:
    """Tune each model by grouped CV on the training flights, then fit it on all of them."""
    data = residual_datasets(flights)
    models, tuning = tune_and_fit(data, n_evaluations, N_SPLITS, seed, n_jobs, progress, log)
    return TrainedMonitors(
        models,
        tuning,
        data,
        [{k: f[k] for k in ('name', 'seed', 'condition', 'cell')} for f in flights],
        {
            'sample_rate_hz': MONITOR_RATE_HZ,
            'filter': {'kind': 'causal', 'window': MONITOR_WINDOW, 'of': 'innovation'},
            'train_stride': RESIDUAL_STRIDE,
            'n_evaluations': n_evaluations,
            'seed': seed,
        },
    )


def evaluate_residual(
    models: dict[str, SVMClassifier],
    flights: list[dict],
    rules: dict[str, dict] | None = None,
) -> dict:
    """The node's rule (P(fault) above the threshold for the persistence: each detector's
    ``alarm`` entry in ``rules``, for the flight's turbulence level; the paper's 0.7 and
    25 samples for one without) on unseen flights: per
    detector its own surface's faults found, their median delay, false alarms per
    flight-hour before any fault, and alarms on the other surface's faults; the isolator's
    accuracy on the faulty samples."""
    out: dict = {}
    iso_right = iso_n = 0
    for surface in ('elevator', 'aileron'):
        entry = {'alarm': rules[surface]} if rules and surface in rules else {}
        model = models[surface]
        used: dict[str, list] = {}
        found, delays, other, own, nominal_s, fa = 0, [], 0, 0, 0.0, 0
        for f in flights:
            thr, k = alarm_rule_of(entry, f['turbulence'])
            used[f['turbulence']] = [thr, k]
            p = posterior_trace(lambda X, m=model: m.predict_proba(X)[:, 1], f)
            t, t_f = f['t_s'], f['fault_time_s']
            before, delay = alarm_outcome(t, p, t_f, thr, k)
            fa += before
            nominal_s += min(t_f, t[-1]) - t[0]
            if f['surface'] == surface:
                own += 1
                if delay is not None:
                    found += 1
                    delays.append(delay)
            elif f['surface'] is not None:
                other += delay is not None
        out[surface] = {
            'alarm_rule': used,  # turbulence level -> [threshold, persistence samples]
            'faults': own,
            'found': found,
            'delay_median_s': float(np.median(delays)) if delays else None,
            'false_alarms': fa,
            'nominal_hours': nominal_s / 3600.0,
            'false_alarms_per_hour': fa / (nominal_s / 3600.0),
            'other_surface_alarms': other,
        }
    for f in flights:
        if f['surface'] is None:
            continue
        rows = np.flatnonzero(np.isfinite(f['X']).all(axis=1) & (f['t_s'] >= f['fault_time_s']))
        if not len(rows):
            continue
        pred = models['isolator'].predict(f['X'][rows])
        iso_right += int((pred == (AILERON if f['surface'] == 'aileron' else ELEVATOR)).sum())
        iso_n += len(rows)
    out['isolator'] = {'accuracy': iso_right / iso_n if iso_n else None, 'samples': iso_n}
    out['flights'] = len(flights)
    return out
