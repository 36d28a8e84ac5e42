"""Honest evaluation: models trained on some flights, tested on flights they never saw.

The paper's random 80/20 split puts neighbouring, nearly identical samples of one flight on
both sides, so a small kernel scale scores by memorising. Here the test flights have other
seeds, other fault times and LOE levels not trained on (elevator 35% and 60%, aileron 50% and
70%), calm and light turbulence, and nominal flights with manoeuvres. Per detector we report
the per-sample figures (paper layout), the detection delay per fault flight (median, 95th
percentile), missed flights, and false alarms per hour of nominal flight (alarm onsets before
the fault or on nominal flights), each for a single-sample alarm and a k-sample confirmation.
Beside them, the paper's protocol (random split of the pooled training flights), so the
difference shows.
"""

from __future__ import annotations

import math

import numpy as np
from sklearn.model_selection import train_test_split

from swift_fdi.core.monitor import PERSISTENCE, THRESHOLD
from swift_fdi.learn.features import flight_dataset
from swift_fdi.learn.metrics import (
    alarm_onsets,
    detection_delay_s,
    f1_score,
    false_alarm_rate,
    missed_detection_rate,
    paper_confusion,
)
from swift_fdi.learn.svm import SVMClassifier
from swift_fdi.learn.training import (
    MONITOR_WINDOW,
    TRAINING_PLAN,
    FlightPlan,
    TrainedMonitors,
    fault_surface,
    fly,
    train_monitors,
)

#: Unseen flights: seeds 201-212, LOE levels and fault times not trained on.
EVALUATION_PLAN = FlightPlan(
    (
        (None, 0.0, 201, 'light', 120.0),
        (None, 0.0, 202, 'none', 120.0),
        (None, 0.0, 203, 'light', 120.0),
        (None, 0.0, 204, 'none', 120.0),
        ('elevator', 0.35, 205, 'light', 90.0),
        ('elevator', 0.60, 206, 'none', 120.0),
        ('elevator', 0.35, 207, 'none', 110.0),
        ('elevator', 0.60, 208, 'light', 130.0),
        ('aileron', 0.50, 209, 'light', 90.0),
        ('aileron', 0.70, 210, 'none', 120.0),
        ('aileron', 0.50, 211, 'none', 110.0),
        ('aileron', 0.70, 212, 'light', 130.0),
    )
)


def _quantile(values: list[float], q: float) -> float | None:
    v = [x for x in values if not math.isnan(x)]
    return float(np.quantile(v, q)) if v else None


def evaluate_detector(name: str, model: SVMClassifier, flights: list, window: int) -> dict:
    """Figures of the ``name`` detector on unseen flights: nominal flights and its own
    surface's fault flights (the other surface's flights are reported as cross-detections)."""
    fp = model.predict_proba
    own, cross = [], []
    y_all, pred_all = [], []
    delays = {1: [], PERSISTENCE: []}
    false_alarms = {1: 0, PERSISTENCE: 0}
    nominal_s = 0.0
    by_turbulence: dict[str, list[float]] = {}  # level -> [nominal s, confirmed false alarms]
    for f in flights:
        d = flight_dataset(f, 'causal', window)
        p = fp(d.X)[:, 1]
        surface = fault_surface(f)
        fault_t = f.scenario.faults[0].start_s if surface else math.inf
        dt = 1.0 / f.scenario.output_rate_hz
        if surface not in (None, name):
            cross.append(
                {
                    'flight': f.scenario.name,
                    'alarmed': bool(alarm_onsets(d.t_s, p, THRESHOLD, PERSISTENCE)),
                }
            )
            continue
        y_all.append(d.y)
        pred_all.append((p > THRESHOLD).astype(int))
        nominal_s += float(np.sum(d.t_s < fault_t)) * dt
        level = by_turbulence.setdefault(f.scenario.turbulence, [0.0, 0])
        level[0] += float(np.sum(d.t_s < fault_t)) * dt
        level[1] += alarm_onsets(d.t_s, p, THRESHOLD, PERSISTENCE, before_s=fault_t)
        for k in delays:
            false_alarms[k] += alarm_onsets(d.t_s, p, THRESHOLD, k, before_s=fault_t)
            if surface:
                delays[k].append(detection_delay_s(d.t_s, p, fault_t, THRESHOLD, k))
        if surface:
            own.append(
                {
                    'flight': f.scenario.name,
                    'loe': f.scenario.faults[0].value,
                    'delay_s': _nan_none(delays[PERSISTENCE][-1]),
                }
            )
    cm = paper_confusion(np.concatenate(y_all), np.concatenate(pred_all))
    hours = nominal_s / 3600.0
    out = {
        'cm': cm,
        'f1': f1_score(cm),
        'missed_detection_rate': missed_detection_rate(cm),
        'false_alarm_rate': false_alarm_rate(cm),
        'nominal_hours': hours,
        'fault_flights': own,
        'cross_flights_alarmed': sum(c['alarmed'] for c in cross),
        'cross_flights': len(cross),
        f'false_alarms_per_hour_k{PERSISTENCE}_by_turbulence': {
            level: n / (sec / 3600.0) for level, (sec, n) in by_turbulence.items() if sec
        },
    }
    for k in delays:
        tag = 'k1' if k == 1 else f'k{k}'
        out[f'delay_median_s_{tag}'] = _quantile(delays[k], 0.5)
        out[f'delay_p95_s_{tag}'] = _quantile(delays[k], 0.95)
        out[f'missed_flights_{tag}'] = int(sum(math.isnan(x) for x in delays[k]))
        out[f'false_alarms_per_hour_{tag}'] = false_alarms[k] / hours if hours else None
    return out


def evaluate_isolator(model: SVMClassifier, flights: list, window: int) -> dict:
    """The isolator on the faulty segments of unseen fault flights (positive = elevator)."""
    y_all, pred_all = [], []
    for f in flights:
        surface = fault_surface(f)
        if surface is None:
            continue
        d = flight_dataset(f, 'causal', window, segment='faulty')
        y_all.append(np.full(len(d), 0 if surface == 'elevator' else 1))
        pred_all.append(model.predict(d.X))
    cm = paper_confusion(np.concatenate(y_all), np.concatenate(pred_all))
    return {'cm': cm, 'f1': f1_score(cm), 'accuracy': (cm[0][0] + cm[1][1]) / np.sum(cm)}


def paper_protocol(trained: TrainedMonitors, seed: int = 0) -> dict:
    """The paper's protocol on the same training flights: random 80/20 split of their pooled
    samples, the same hyperparameters; the test F1 this protocol reports."""
    out = {}
    for name, d in trained.datasets.items():
        tr, te = train_test_split(np.arange(len(d)), test_size=0.2, random_state=seed)
        m = SVMClassifier(
            trained.models[name].sigma, trained.models[name].C, random_state=seed
        ).fit(d.X[tr], d.y[tr])
        cm = paper_confusion(d.y[te], m.predict(d.X[te]))
        out[name] = {'cm': cm, 'f1': f1_score(cm), 'n_test': len(te)}
    return out


def evaluate(trained: TrainedMonitors, flights: list) -> dict:
    """Everything above, JSON-ready."""
    window = trained.settings.get('filter', {}).get('window', MONITOR_WINDOW)
    return {
        'threshold': THRESHOLD,
        'persistence_samples': PERSISTENCE,
        'flights': [f.scenario.name for f in flights],
        'elevator': evaluate_detector('elevator', trained.models['elevator'], flights, window),
        'aileron': evaluate_detector('aileron', trained.models['aileron'], flights, window),
        'isolator': evaluate_isolator(trained.models['isolator'], flights, window),
        'paper_protocol': paper_protocol(trained),
    }


def _nan_none(x: float) -> float | None:
    return None if math.isnan(x) else float(x)


def run_flight_level(
    duration_s: float = TRAINING_PLAN.duration_s,
    n_evaluations: int = 30,
    seed: int = 0,
    n_jobs: int = 2,
    progress: bool = True,
    log=print,
) -> tuple[TrainedMonitors, dict]:
    """Fly the training and the unseen flights, train the monitors, evaluate them."""
    train_plan = FlightPlan(TRAINING_PLAN.flights, duration_s)
    test_plan = FlightPlan(EVALUATION_PLAN.flights, duration_s)
    training_flights = fly(train_plan, n_jobs, progress)
    test_flights = fly(test_plan, n_jobs, progress)
    trained = train_monitors(training_flights, n_evaluations, seed, n_jobs, progress, log)
    return trained, evaluate(trained, test_flights)
