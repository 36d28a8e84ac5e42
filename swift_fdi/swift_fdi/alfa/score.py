"""Held-out flights through the monitors, scored as the published detector was: per flight,
totals, by kind, and the leave-one-flight-out evaluation (:func:`evaluate`)."""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from pathlib import Path

import numpy as np

from swift_fdi.alfa.fit import MonitorParams, Prepared, alarm_onsets, fit_nested, prepare
from swift_fdi.alfa.flights import CITATION, flight_folders, load_flight
from swift_fdi.alfa.signals import (
    CHANNELS,
    ENGINE_CHANNELS,
    HEADLINE_KINDS,
    MONITOR_KINDS,
    MONITORS,
    SERVO_CHANNELS,
    SERVO_WARMUP_S,
    SURFACE_KINDS,
    UNLABELLED,
    FlightSignals,
    flight_signals,
    judged_right,
    zoh,
)
from swift_fdi.core.residual import ResponseMonitor
from swift_fdi.core.servo_output import ServoChannel, ServoOutputMonitor

#: The anchor's figures (ICRA 2019, 22 flights): accuracy, precision = recall, delays (s).
ANCHOR = {
    'accuracy': 0.8636,
    'precision': 0.8823,
    'recall': 0.8823,
    'mean_delay_s': 2.02,
    'max_delay_s': 5.6,
}


@dataclass
class FlightResult:
    name: str
    kind: str
    onset_s: float | None
    first_alarm_s: float | None
    false_alarms: int  # alarm episodes before the onset (the whole flight if fault-free)
    fault_free_s: float
    correct: bool
    scores: dict[str, np.ndarray]  # response score / threshold on ``t_s``
    t_s: np.ndarray
    params: MonitorParams | None
    signals: FlightSignals | None = None
    monitor: str = 'response'
    servo_scores: dict[str, np.ndarray] = field(default_factory=dict)  # / threshold
    #: False when the flight lacks every input of this monitor: it is listed, not scored
    monitored: bool = True

    @property
    def delay_s(self) -> float | None:
        if self.onset_s is None or self.first_alarm_s is None:
            return None
        return self.first_alarm_s - self.onset_s if self.first_alarm_s >= self.onset_s else None


def _outcome(t_s: np.ndarray, alarm: np.ndarray, onset_s: float | None) -> tuple:
    """(first alarm time or None, alarm episodes starting before the onset)."""
    rises = np.flatnonzero(alarm & ~np.r_[False, alarm[:-1]])
    first = float(t_s[rises[0]]) if len(rises) else None
    before = rises if onset_s is None else rises[t_s[rises] < onset_s]
    return first, len(before)


def run_flight(signals: FlightSignals, params: MonitorParams) -> dict[str, FlightResult]:
    """The monitors over a held-out flight, sample by sample as a node runs them: the
    response monitor on the grid, the servo-output monitor on each output message; the
    result of each, by :data:`MONITORS`."""
    p = params.response
    # each confirmation is an alarm; the channels rate-limited as the fit's design says
    mon = ResponseMonitor(params.design.channels(), p, latch=False)
    n = len(signals.t_s)
    scores = {c.name: np.zeros(n) for c in CHANNELS}
    resp_alarm = np.zeros(n, bool)
    for k, t in enumerate(signals.t_s.tolist()):
        mon.update(t, {name: (u[k], y[k]) for name, (u, y) in signals.pairs.items()})
        for name in scores:
            scores[name][k] = mon.score[name] / p.threshold[name]
        resp_alarm[k] = mon.alarm
    st = signals.servo_t_s
    servo_alarm, servo_norm = _held_outputs(signals, SERVO_CHANNELS, params.servo_threshold)
    engine_alarm, _ = _held_outputs(signals, ENGINE_CHANNELS, params.engine_threshold)
    t_all = np.union1d(signals.t_s, st)

    def on(t_src: np.ndarray, alarm: np.ndarray) -> np.ndarray:
        return np.nan_to_num(zoh(t_src, alarm.astype(float), t_all)) > 0.5

    timelines = {
        'response': on(signals.t_s, resp_alarm),
        'output_hold': on(st, servo_alarm),
        'throttle_hold': on(st, engine_alarm),
    }
    has_response = any(
        np.isfinite(u).any() and np.isfinite(y).any() for u, y in signals.pairs.values()
    )
    has_servo = bool(signals.servo) and bool(params.servo_threshold)
    monitored = {
        'response': has_response,
        'output_hold': has_servo,
        'throttle_hold': bool(signals.servo) and bool(params.engine_threshold),
    }
    onset = signals.onset_s
    free = float(signals.t_s[-1]) if onset is None else float(onset)
    out = {}
    for name, alarm in timelines.items():
        first, before = _outcome(t_all, alarm, onset)
        correct = judged_right(first, onset)
        out[name] = FlightResult(
            signals.name,
            signals.kind,
            onset,
            first,
            before,
            free,
            correct,
            scores,
            signals.t_s,
            params,
            signals,
            name,
            servo_norm,
            monitored[name],
        )
    return out


def headline_result(prep: Prepared, params: MonitorParams) -> FlightResult:
    """The headline monitor's result on a flight from its whole-record scores: what
    :func:`run_flight` gives it sample by sample (tests/alfa/test_evaluate.py), at a fraction
    of the cost, for the learning curve's many fits."""
    s = prep.signals
    t_on = s.t_s[alarm_onsets(prep, params)]
    first = float(t_on[0]) if len(t_on) else None
    before = len(t_on) if s.onset_s is None else int(np.count_nonzero(t_on < s.onset_s))
    correct = judged_right(first, s.onset_s)
    free = float(s.t_s[-1]) if s.onset_s is None else float(s.onset_s)
    return FlightResult(
        s.name, s.kind, s.onset_s, first, before, free, correct, {}, s.t_s, params, s, HEADLINE
    )


def _held_outputs(
    signals: FlightSignals, channels: list[ServoChannel], threshold: dict[str, float]
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """A :class:`ServoOutputMonitor` on ``channels`` over every output message of the flight:
    its alarm and each channel's score over its threshold (no alarm without outputs)."""
    st = signals.servo_t_s
    alarm = np.zeros(len(st), bool)
    if not signals.servo or not threshold:
        return alarm, {}
    mon = ServoOutputMonitor(channels, threshold, SERVO_WARMUP_S)
    norm = {c.name: np.zeros(len(st)) for c in channels}
    for k, t in enumerate(st.tolist()):
        mon.update(
            t,
            {name: v[k] for name, v in signals.servo.items()},
            {name: v[k] for name, v in signals.servo_demand.items()},
        )
        for name in norm:
            norm[name][k] = mon.score[name] / threshold[name]
        alarm[k] = mon.alarm
    return alarm, norm


def totals(results: list[FlightResult]) -> dict:
    """Accuracy, precision, recall, delays, false alarms per hour. A fault flight detected
    after its onset with no alarm before is a true positive; a flight with an alarm before
    its onset (or any, if fault-free) a false positive; recall is TP over the fault flights.
    Flights without the monitor's inputs are counted apart (``unmonitored``), not scored."""
    unmonitored = sum(1 for r in results if not r.monitored)
    results = [r for r in results if r.monitored]
    n = len(results)
    tp = sum(1 for r in results if r.onset_s is not None and r.correct)
    fp = sum(1 for r in results if r.false_alarms > 0)
    faults = sum(1 for r in results if r.onset_s is not None)
    delays = [r.delay_s for r in results if r.correct and r.delay_s is not None]
    hours = sum(r.fault_free_s for r in results) / 3600.0
    return {
        'flights': n,
        'accuracy': float(sum(r.correct for r in results) / n) if n else math.nan,
        'precision': tp / (tp + fp) if tp + fp else math.nan,
        'recall': tp / faults if faults else math.nan,
        'mean_delay_s': float(np.mean(delays)) if delays else math.nan,
        'max_delay_s': float(np.max(delays)) if delays else math.nan,
        'false_alarm_flights': sum(1 for r in results if r.false_alarms and r.onset_s is None),
        'false_alarms_per_hour': sum(r.false_alarms for r in results) / hours if hours else 0.0,
        'unmonitored': unmonitored,
    }


def summarise(results: list[FlightResult], headline: tuple[str, ...] = HEADLINE_KINDS) -> dict:
    """The headline totals (over the ``headline`` kinds: surface failures and fault-free
    flights unless told) and the figures by kind."""
    kinds = [k for k in (*SURFACE_KINDS, 'none', 'engines') if any(r.kind == k for r in results)]
    return {
        'totals': totals([r for r in results if r.kind in headline]),
        'by_kind': {k: totals([r for r in results if r.kind == k]) for k in kinds},
    }


def quiet_runs(signals: list[FlightSignals]) -> dict[str, dict]:
    """Per servo channel, the longest time a healthy output stayed exactly unchanged (after
    the warm-up, before any onset) and in which flight, beside the output rate: a held
    output cannot be told from that in less time, which bounds the servo monitor's delay."""
    out = {}
    for c in SERVO_CHANNELS + ENGINE_CHANNELS:
        best = (0.0, '')
        rates = []
        for s in signals:
            if c.name not in s.servo or len(s.servo_t_s) < 2:
                continue
            rates.append(1.0 / np.median(np.diff(s.servo_t_s)))
            keep = s.servo_healthy()
            t, v = s.servo_t_s[keep], s.servo[c.name][keep]
            if len(t) < 2:
                continue
            change = np.flatnonzero(np.r_[True, v[1:] != v[:-1], True])
            # a run spans from its first sample to the next change (or the last sample)
            ends = np.minimum(change[1:], len(t) - 1)
            longest = float((t[ends] - t[change[:-1]]).max())
            if longest > best[0]:
                best = (longest, s.name)
        if rates:
            out[c.name] = {
                'longest_unchanged_s': best[0],
                'flight': best[1],
                'rate_hz': float(np.median(rates)),
            }
    return out


#: The monitor whose figures are the headline (``totals``): the physics-based one, which reads
#: what the aircraft did in answer to its commands; the others are reported beside it.
HEADLINE = 'response'


def response_evidence(r: FlightResult) -> dict:
    """What the response monitor's scores (each channel's over its threshold) did on a
    flight, to say why it was right, late, early or silent: the channel over its threshold
    at the first alarm (``alarm_channel``), the largest score of each channel before the
    onset (the whole flight if fault-free) and after it, the channel of the largest after
    it and how long after the onset that was; ``why`` puts these in a line."""
    t = np.asarray(r.t_s, float)
    scores = {c: np.nan_to_num(np.asarray(v, float), nan=0.0) for c, v in r.scores.items()}
    names = list(scores)
    cut = len(t) if r.onset_s is None else int(np.searchsorted(t, r.onset_s))
    before = {c: float(np.max(scores[c][:cut], initial=0.0)) for c in names}
    after = {c: float(np.max(scores[c][cut:], initial=0.0)) for c in names}
    out: dict = {'peak_before_onset': before, 'peak_after_onset': after}
    alarm_channel = None
    if r.first_alarm_s is not None:
        k = max(int(np.searchsorted(t, r.first_alarm_s, side='right')) - 1, 0)
        alarm_channel = max(names, key=lambda c: scores[c][k])
    out['alarm_channel'] = alarm_channel
    if r.onset_s is not None and cut < len(t):
        top = max(names, key=lambda c: after[c])
        k = cut + int(np.argmax(scores[top][cut:]))
        out['peak_after_onset_channel'] = top
        out['peak_after_onset_at_s'] = float(t[k] - r.onset_s)
    else:
        top = None
    if r.onset_s is None:
        worst = max(names, key=lambda c: before[c])
        out['why'] = (
            f'no alarm: the highest score, {worst}, reached {before[worst]:.2f} of its threshold'
            if r.first_alarm_s is None
            else f'false alarm at {r.first_alarm_s:.1f} s on {alarm_channel} '
            f'({before[alarm_channel]:.2f} of its threshold at most)'
        )
    elif r.first_alarm_s is not None and r.first_alarm_s < r.onset_s:
        out['why'] = (
            f'alarm {r.onset_s - r.first_alarm_s:.1f} s before the onset on {alarm_channel} '
            f'({before[alarm_channel]:.2f} of its threshold before the onset)'
        )
    elif r.first_alarm_s is not None:
        out['why'] = f'{alarm_channel} over its threshold, {r.delay_s:.2f} s after the onset'
    elif top is None:
        out['why'] = 'the record ends at the onset'
    else:
        out['why'] = (
            f'no channel reached its threshold after the onset: the highest, {top}, '
            f'{after[top]:.2f} of it, {out["peak_after_onset_at_s"]:.1f} s after'
        )
    return out


def flight_rows(results: list[FlightResult]) -> list[dict]:
    """Per flight, what ``report.json`` lists: outcome, delay, and for the response monitor
    the evidence of its scores (:func:`response_evidence`)."""
    return [
        {
            'name': r.name,
            'kind': r.kind,
            'onset_s': r.onset_s,
            'first_alarm_s': r.first_alarm_s,
            'delay_s': r.delay_s,
            'false_alarms': r.false_alarms,
            'correct': r.correct,
            'monitored': r.monitored,
            'missing_topics': list(r.signals.missing) if r.signals else [],
        }
        | (
            {'evidence': response_evidence(r)}
            if r.monitor == 'response' and r.monitored and r.scores
            else {}
        )
        for r in results
    ]


def _load(path: str | Path, what: str) -> list:
    flights = [load_flight(p) for p in flight_folders(path, alfa_only=True)]
    if not flights:
        raise ValueError(f'{path}: no ALFA flights to {what}')
    return flights


def _prepare(flights: list, desc: str) -> tuple[list, list[str]]:
    """The flights' signals and scores, a flight per core (joblib), and the names of those
    without ground truth (listed apart)."""
    from joblib import Parallel, delayed
    from tqdm import tqdm

    jobs = Parallel(n_jobs=-1, return_as='generator')(
        delayed(prepare)(flight_signals(f)) for f in flights
    )
    prepared = list(tqdm(jobs, desc=desc, total=len(flights)))
    unscored = [p.signals.name for p in prepared if p.signals.kind == UNLABELLED]
    return [p for p in prepared if p.signals.kind != UNLABELLED], unscored


def _report(path, results, prepared, unscored, protocol: str) -> dict:
    return {
        'dataset': f'ALFA ({CITATION})',
        'path': str(path),
        'protocol': protocol,
        'headline': HEADLINE,
        **summarise(results[HEADLINE]),
        'monitors': {
            m: summarise(rs, MONITOR_KINDS.get(m, HEADLINE_KINDS)) | {'flights': flight_rows(rs)}
            for m, rs in results.items()
        },
        'unscored': unscored,
        'servo_quiet_runs': quiet_runs([p.signals for p in prepared]),
        'anchor': ANCHOR,
        'params': {r.name: r.params.to_dict() for r in results[HEADLINE]},
    }


def evaluate(path: str | Path) -> tuple[dict, dict[str, list[FlightResult]]]:
    """Leave-one-flight-out over the flights in ``path``: the report (per flight, totals,
    for each of :data:`MONITORS`) and the per-flight results by monitor. A flight without
    ground truth is listed in ``unscored``, never scored nor fitted on."""
    from tqdm import tqdm

    prepared, unscored = _prepare(_load(path, 'evaluate'), 'innovations')
    if len(prepared) < 2:
        raise ValueError(
            f'{path}: leave one flight out needs at least 2 ALFA flights, found {len(prepared)}'
        )
    results: dict[str, list[FlightResult]] = {m: [] for m in MONITORS}
    for i, held in enumerate(tqdm(prepared, desc='leave one flight out')):
        params = fit_nested([p for j, p in enumerate(prepared) if j != i])
        for m, r in run_flight(held.signals, params).items():
            results[m].append(r)
    protocol = 'leave one flight out (nested: the design chosen by one within the training set)'
    return _report(path, results, prepared, unscored, protocol), results


def evaluate_split(
    train: str | Path, test: str | Path
) -> tuple[dict, dict[str, list[FlightResult]]]:
    """Fit once on the flights in ``train``, score the flights in ``test`` with that fit (no
    refitting): the report of :func:`evaluate` for the test flights. A flight in both is
    refused (it would be scored on its own fit)."""
    train_flights, test_flights = _load(train, 'fit on'), _load(test, 'score')
    both = {f.name for f in train_flights} & {f.name for f in test_flights}
    if both:
        raise ValueError(f'flights in both --train and --test: {sorted(both)}')
    fitted, _ = _prepare(train_flights, 'innovations (train)')
    scored, unscored = _prepare(test_flights, 'innovations (test)')
    if not fitted:
        raise ValueError(f'{train}: no labelled ALFA flight to fit on')
    params = fit_nested(fitted)
    results: dict[str, list[FlightResult]] = {m: [] for m in MONITORS}
    for held in scored:
        for m, r in run_flight(held.signals, params).items():
            results[m].append(r)
    report = _report(test, results, scored, unscored, f'fitted on {train}, no refitting')
    report['train'] = {'path': str(train), 'flights': [p.signals.name for p in fitted]}
    return report, results


#: The learning curve's training-set sizes and random draws per size (seeded).
LEARNING_SIZES: tuple[int, ...] = (5, 10, 15, 19)
LEARNING_DRAWS = 10


def learning_curve(
    path: str | Path,
    sizes: tuple[int, ...] = LEARNING_SIZES,
    draws: int = LEARNING_DRAWS,
    seed: int = 0,
) -> dict:
    """Fit the headline monitor on ``draws`` random sets of each size of the labelled
    flights in ``path``, score the flights left out: whether more flights make it better.
    Sizes that leave no flight out are skipped."""
    from tqdm import tqdm

    prepared, unscored = _prepare(_load(path, 'evaluate'), 'innovations')
    n = len(prepared)
    usable = [k for k in sizes if 1 <= k < n]
    if not usable:
        raise ValueError(f'{path}: {n} labelled flights leave none out at sizes {list(sizes)}')
    rng = np.random.default_rng(seed)
    rows = []
    for size in usable:
        for draw in tqdm(range(draws), desc=f'learning curve, {size} flights'):
            chosen = set(rng.choice(n, size, replace=False).tolist())
            params = fit_nested([p for i, p in enumerate(prepared) if i in chosen])
            scored = [
                headline_result(p, params) for i, p in enumerate(prepared) if i not in chosen
            ]
            t = totals([r for r in scored if r.kind in HEADLINE_KINDS])
            rows.append({'train_flights': size, 'draw': draw, **t})
    summary = []
    for size in usable:
        rs = [r for r in rows if r['train_flights'] == size]
        summary.append(
            {
                'train_flights': size,
                'draws': len(rs),
                **{
                    f'{k}_mean': float(np.nanmean([r[k] for r in rs]))
                    if any(np.isfinite(r[k]) for r in rs)
                    else None
                    for k in ('accuracy', 'recall', 'precision', 'mean_delay_s')
                },
                'false_alarm_flights_mean': float(np.mean([r['false_alarm_flights'] for r in rs])),
                'scored_flights_mean': float(np.mean([r['flights'] for r in rs])),
            }
        )
    return {
        'path': str(path),
        'headline': HEADLINE,
        'flights': n,
        'unscored': unscored,
        'seed': seed,
        'rows': rows,
        'summary': summary,
    }
