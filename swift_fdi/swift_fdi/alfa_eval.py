"""``swift-fdi alfa-eval``: the health monitors on real ALFA flights, scored as the
published detector was (Keipour, Mousaei, Scherer, ICRA 2019, arXiv:1907.00511).

Two monitors, each the class a node or replay runs, and the two together (an alarm from
either):

* the control-response monitor (:class:`swift_fdi.residual.ResponseMonitor`) on the
  autopilot's commanded vs measured roll, pitch and yaw, what the anchor reads;
* the servo-output monitor (:class:`swift_fdi.servo_output.ServoOutputMonitor`) on the
  surface outputs in ``/mavros/rc/out``. ALFA emulates its surface failures by overriding
  those outputs, so they show the held surface; on a real aircraft this is what servo
  position feedback would give, and a surface jammed behind a working servo would not show.

Leave one flight out: for each flight, scales, thresholds and hyperparameters are chosen on
the other flights only, then the monitors run over the held-out flight sample by sample. A
fault flight is correct when the first alarm comes after the onset; a fault-free flight when
it raises none. Surface failures (elevator, aileron, rudder) and fault-free flights make the
headline figures, as in the anchor; engine failures are scored as their own group.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import itertools
import math
from pathlib import Path

import numpy as np

from swift_fdi.alfa import CITATION, AlfaFlight, flight_folders, load_flight
from swift_fdi.residual import (
    ResponseChannel,
    ResponseMonitor,
    ResponseParams,
    cusum,
    first_alarm,
    held_peak,
    residual_series,
    statistic,
)
from swift_fdi.servo_output import ServoChannel, ServoOutputMonitor, servo_scores

#: The anchor's figures (ICRA 2019, 22 flights): accuracy, precision = recall, delays (s).
ANCHOR = {'accuracy': 0.8636, 'precision': 0.8823, 'recall': 0.8823, 'mean_delay_s': 2.02,
          'max_delay_s': 5.6}  # fmt: skip
#: The grid the monitor works on (the autopilot's nav_info topics come at about 20 Hz, their
#: measured values change at about 5 Hz).
RATE_HZ = 10.0
#: Command/response pairs of the ALFA autopilot (ArduPlane's nav_info), ARX orders at 10 Hz.
CHANNELS = [
    ResponseChannel('roll', na=2, nb=2, delay=1, rate_limited=True),
    ResponseChannel('pitch', na=2, nb=2, delay=1),
    ResponseChannel('yaw', na=2, nb=2, delay=1),
]
#: The surface outputs in ``/mavros/rc/out`` (0-based): ArduPlane's default map puts the
#: elevator on 1 (throttle 2, rudder 3); this airframe drives its ailerons on 4 and 5 as one
#: function (0 unused). Which aileron is which is read off ALFA's single-aileron flights.
#: The rudder moves with the ailerons (ArduPlane mixes it from the aileron demand); the
#: elevator's drive is the pitch error (nav_info's commanded minus measured pitch).
SERVO_TOPIC = '/mavros/rc/out'
SERVO_CHANNELS = [
    ServoChannel('elevator', 1, demand='pitch_error_rad'),
    ServoChannel('rudder', 3, moves_with=('aileron_left', 'aileron_right')),
    ServoChannel('aileron_left', 4, moves_with=('aileron_right',)),
    ServoChannel('aileron_right', 5, moves_with=('aileron_left',)),
]
#: The throttle output, watched by the same held-output rule for engine failures (ALFA cuts
#: the throttle output to idle). Its healthy idle stretches are long (gliding), so it gets
#: its own threshold margin and its own monitor: shared with the surfaces it slowed them.
ENGINE_CHANNELS = [ServoChannel('throttle', 2)]
#: What the monitor reads: the command/response pairs (what the anchor reads), the surface
#: servo outputs, both (an alarm from either: the headline), and the throttle output.
MONITORS = ('response', 'servo', 'both', 'engine')
SURFACE_KINDS = ('elevator', 'aileron', 'rudder')
#: The flights each monitor's headline totals are over (the engine monitor: engine failures
#: and fault-free flights; the others: surface failures and fault-free flights).
HEADLINE_KINDS = (*SURFACE_KINDS, 'none')
MONITOR_KINDS = {'engine': ('engines', 'none')}


def watched_kinds(monitor: str) -> tuple[str, ...]:
    """The flight kinds a monitor is judged on (its headline kinds; engine failures too,
    reported apart, for the surface monitors)."""
    return MONITOR_KINDS.get(monitor, (*HEADLINE_KINDS, 'engines'))


#: Hyperparameters searched on the training flights: RLS forgetting, simulation horizon
#: (samples), CUSUM drift, persistence (samples).
GRID = {
    'forgetting': (0.99, 0.995),
    'horizon': (10, 20),
    'drift': (2.0, 3.0, 4.0),
    'persistence': (1, 3),
    'statistic': ('error', 'gain', 'both'),
}
#: The first seconds only train the models; the error scale is a running RMS over this long.
WARMUP_S = 30.0
SCALE_WINDOW_S = 30.0
#: The servo-output monitor's warm-up: the response monitor's, fixed before it existed
#: (README: its sensitivity).
SERVO_WARMUP_S = WARMUP_S
#: Margins over the largest fault-free training score that a threshold may take (see fit).
MARGINS = (1.0, 1.1, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0)


@dataclass
class FlightSignals:
    """One flight on the uniform grid: time since the first message (s), (command, response)
    per channel (NaN where a stream is missing or its sensor dead), the failure."""

    name: str
    t_s: np.ndarray
    pairs: dict[str, tuple[np.ndarray, np.ndarray]]
    kind: str  # 'none' or the failure kind
    onset_s: float | None
    servo_t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    servo: dict[str, np.ndarray] = field(default_factory=dict)  # output (us) per channel
    servo_demand: dict[str, np.ndarray] = field(default_factory=dict)  # at each servo message
    missing: tuple[str, ...] = ()  # the monitors' topics this flight did not record

    def servo_healthy(self) -> np.ndarray:
        """Servo messages after the warm-up and before any onset."""
        onset = math.inf if self.onset_s is None else self.onset_s
        return (self.servo_t_s >= SERVO_WARMUP_S) & (self.servo_t_s < onset)


def _zoh(t_src: np.ndarray, v: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """The latest value at or before each grid time (causal), NaN before the first (and
    everywhere when there is no source sample: a topic the flight did not record)."""
    if len(t_src) == 0:
        return np.full(len(grid), np.nan)
    i = np.searchsorted(t_src, grid, side='right') - 1
    out = np.where(i >= 0, v[np.clip(i, 0, None)], np.nan)
    return out


def flight_signals(flight: AlfaFlight) -> FlightSignals:
    """The command/response pairs of ``flight`` on the :data:`RATE_HZ` grid."""
    t0 = flight.start_s
    ref = flight.topics.get('/mavros/nav_info/roll') or flight.topics['/mavros/imu/data_raw']
    end = ref.t_ns[-1] * 1e-9 - t0
    grid = np.arange(0.0, end, 1.0 / RATE_HZ)
    pairs, errors, missing = {}, {}, []
    for ch in CHANNELS:
        topic = flight.topics.get(f'/mavros/nav_info/{ch.name}')
        if topic is None or not len(topic):
            pairs[ch.name] = (np.full(len(grid), np.nan),) * 2
            missing.append(f'/mavros/nav_info/{ch.name}')
            continue
        unit = 'mps' if ch.name == 'airspeed' else 'rad'
        t = topic.t_ns * 1e-9 - t0
        u, y = topic.columns[f'commanded_{unit}'], topic.columns[f'measured_{unit}']
        if ch.name == 'yaw':  # continuous heading: the command relative to the measurement
            y = np.unwrap(y)
            u = y + (u - y + np.pi) % (2 * np.pi) - np.pi
        if np.ptp(y) < 1e-6:  # a dead sensor (ALFA's airspeed reads 0 in most flights)
            y = np.full(len(y), np.nan)
        pairs[ch.name] = (_zoh(t, u, grid), _zoh(t, y, grid))
        errors[f'{ch.name}_error_rad'] = (t, u - y)
    failures = flight.failures
    kind = next(iter(failures), 'none')
    onset = failures[kind] - t0 if failures else None
    servo_t, servo, demand = np.zeros(0), {}, {}
    rc = flight.topics.get(SERVO_TOPIC)
    if rc is not None and len(rc):
        servo_t = rc.t_ns * 1e-9 - t0
        servo = {
            c.name: rc.columns[f'channel{c.index}_us'] for c in SERVO_CHANNELS + ENGINE_CHANNELS
        }
        wanted = {c.demand for c in SERVO_CHANNELS if c.demand in errors}
        demand = {d: _zoh(*errors[d], servo_t) for d in wanted}
    else:
        missing.append(SERVO_TOPIC)
    return FlightSignals(
        flight.name, grid, pairs, kind, onset, servo_t, servo, demand, tuple(missing)
    )


@dataclass
class Prepared:
    """A flight's CUSUM scores for every grid point: they do not depend on the training
    flights, so leave-one-out computes them once."""

    signals: FlightSignals
    scores: dict[tuple[float, int, float], dict[str, np.ndarray]] = field(default_factory=dict)
    servo_scores: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def fault_free(self) -> np.ndarray:
        """Grid samples before the onset (all of a fault-free flight)."""
        s = self.signals
        return np.ones(len(s.t_s), bool) if s.onset_s is None else s.t_s < s.onset_s

    def peak(self, key: tuple, persistence: int) -> dict[str, float]:
        """Per channel, the largest score held for ``persistence`` samples while fault-free."""
        free = self.fault_free
        return {n: held_peak(score[free], persistence) for n, score in self.scores[key].items()}

    def servo_peak(self) -> dict[str, float]:
        """Per servo channel, the largest score after the warm-up while fault-free."""
        free = self.signals.servo_healthy()
        return {n: float(v[free].max(initial=0.0)) for n, v in self.servo_scores.items()}


def prepare(signals: FlightSignals) -> Prepared:
    """Every grid point's CUSUM scores of one flight."""
    prep = Prepared(signals)
    warm = int(WARMUP_S * RATE_HZ)
    for lam, horizon in itertools.product(GRID['forgetting'], GRID['horizon']):
        series = {}
        for ch in CHANNELS:
            u, y = signals.pairs[ch.name]
            series[ch.name] = residual_series(
                ch, u, y, lam, horizon, int(SCALE_WINDOW_S * RATE_HZ)
            )
        for stat, drift in itertools.product(GRID['statistic'], GRID['drift']):
            scores = {}
            for n, (ze, zg) in series.items():
                z = statistic(ze, zg, stat)
                z[:warm] = np.nan
                scores[n] = cusum(z, drift)
            prep.scores[(lam, horizon, stat, drift)] = scores
    if signals.servo:
        prep.servo_scores = servo_scores(
            SERVO_CHANNELS + ENGINE_CHANNELS, signals.servo, signals.servo_demand
        )
    return prep


def margin_thresholds(peaks: np.ndarray) -> np.ndarray:
    """Thresholds per channel from ``peaks`` (training flights x channels, each the
    largest score a flight held while fault-free): ``margin`` times the largest peak plus a
    floor of 1, with the smallest ``margin`` of :data:`MARGINS` at which leaving each
    training flight out of that maximum would not have made it raise a false alarm (flights
    differ: the margin is what the training flights say the next flight may need). With one
    training flight there is nothing to check against and the largest margin is taken."""
    margin = MARGINS[-1]
    for m in MARGINS if len(peaks) > 1 else ():
        others = [np.delete(peaks, j, axis=0).max(axis=0) for j in range(len(peaks))]
        if all((peaks[j] <= m * others[j] + 1.0).all() for j in range(len(peaks))):
            margin = m
            break
    return margin * peaks.max(axis=0) + 1.0


@dataclass
class MonitorParams:
    """What :func:`fit` chooses on the training flights: the response monitor's parameters,
    the surface outputs' and the throttle's thresholds (nats; empty when the flights have no
    servo outputs)."""

    response: ResponseParams
    servo_threshold: dict[str, float]
    engine_threshold: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            **self.response.to_dict(),
            'servo_threshold': self.servo_threshold,
            'engine_threshold': self.engine_threshold,
        }


def fit(train: list[Prepared]) -> MonitorParams:
    """Thresholds and hyperparameters from training flights only.

    For each grid point, the response channels' thresholds come from the training flights'
    fault-free peaks (:func:`margin_thresholds`); the grid point detecting most training
    surface faults after their onset, then with the least mean delay, wins. The servo
    thresholds come from the same rule on the servo scores, the surfaces' and the
    throttle's each with their own margin.
    """
    best = None
    names = [c.name for c in CHANNELS]
    for key, persistence in itertools.product(train[0].scores, GRID['persistence']):
        peaks = np.array([[p.peak(key, persistence)[n] for n in names] for p in train])
        threshold = dict(zip(names, margin_thresholds(peaks).tolist(), strict=True))
        found, delays = 0, []
        for p in train:
            if p.signals.kind not in SURFACE_KINDS:
                continue
            k = first_alarm(p.scores[key], threshold, persistence)
            if k is not None and p.signals.t_s[k] >= p.signals.onset_s:
                found += 1
                delays.append(p.signals.t_s[k] - p.signals.onset_s)
        rank = (found, -np.mean(delays) if delays else -math.inf)
        if best is None or rank > best[0]:
            lam, horizon, stat, drift = key
            params = ResponseParams(
                threshold, drift, persistence, int(WARMUP_S * RATE_HZ), lam, horizon,
                int(SCALE_WINDOW_S * RATE_HZ), stat,
            )  # fmt: skip
            best = (rank, params)
    servo_peaks = [p.servo_peak() for p in train if p.servo_scores]  # each flight's, once

    def output_thresholds(channels: list[ServoChannel]) -> dict[str, float]:
        if not servo_peaks:
            return {}
        names = [c.name for c in channels]
        peaks = np.array([[flight[n] for n in names] for flight in servo_peaks])
        return dict(zip(names, margin_thresholds(peaks).tolist(), strict=True))

    return MonitorParams(
        best[1], output_thresholds(SERVO_CHANNELS), output_thresholds(ENGINE_CHANNELS)
    )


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
    monitor: str = 'both'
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
    result of each and of both together (an alarm from either), by :data:`MONITORS`."""
    p = params.response
    mon = ResponseMonitor(CHANNELS, p)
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
        return np.nan_to_num(_zoh(t_src, alarm.astype(float), t_all)) > 0.5

    timelines = {
        'response': on(signals.t_s, resp_alarm),
        'servo': on(st, servo_alarm),
        'engine': on(st, engine_alarm),
    }
    timelines['both'] = timelines['response'] | timelines['servo']
    has_response = any(
        np.isfinite(u).any() and np.isfinite(y).any() for u, y in signals.pairs.values()
    )
    has_servo = bool(signals.servo) and bool(params.servo_threshold)
    monitored = {
        'response': has_response,
        'servo': has_servo,
        'both': has_response or has_servo,
        'engine': bool(signals.servo) and bool(params.engine_threshold),
    }
    onset = signals.onset_s
    free = float(signals.t_s[-1]) if onset is None else float(onset)
    out = {}
    for name, alarm in timelines.items():
        first, before = _outcome(t_all, alarm, onset)
        correct = first is None if onset is None else first is not None and first >= onset
        out[name] = FlightResult(signals.name, signals.kind, onset, first, before, free,
                                 correct, scores, signals.t_s, params, signals, name,
                                 servo_norm, monitored[name])  # fmt: skip
    return out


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
            out[c.name] = {'longest_unchanged_s': best[0], 'flight': best[1],
                           'rate_hz': float(np.median(rates))}  # fmt: skip
    return out


#: The monitor whose figures are the headline (``totals``); the others are reported beside it.
HEADLINE = 'both'


def _flight_rows(results: list[FlightResult]) -> list[dict]:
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
        for r in results
    ]


def evaluate(path: str | Path) -> tuple[dict, dict[str, list[FlightResult]]]:
    """Leave-one-flight-out over the flights in ``path``: the report (per flight, totals,
    for each of :data:`MONITORS`) and the per-flight results by monitor."""
    from tqdm import tqdm

    flights = [load_flight(p) for p in flight_folders(path, alfa_only=True)]
    if len(flights) < 2:
        raise ValueError(
            f'{path}: leave one flight out needs at least 2 ALFA flights, found {len(flights)}'
        )
    prepared = [prepare(flight_signals(f)) for f in tqdm(flights, desc='innovations')]
    results: dict[str, list[FlightResult]] = {m: [] for m in MONITORS}
    for i, held in enumerate(tqdm(prepared, desc='leave one flight out')):
        params = fit([p for j, p in enumerate(prepared) if j != i])
        for m, r in run_flight(held.signals, params).items():
            results[m].append(r)
    report = {
        'dataset': f'ALFA ({CITATION})',
        'path': str(path),
        'headline': HEADLINE,
        **summarise(results[HEADLINE]),
        'monitors': {
            m: summarise(rs, MONITOR_KINDS.get(m, HEADLINE_KINDS)) | {'flights': _flight_rows(rs)}
            for m, rs in results.items()
        },
        'servo_quiet_runs': quiet_runs([p.signals for p in prepared]),
        'anchor': ANCHOR,
        'params': {r.name: r.params.to_dict() for r in results[HEADLINE]},
    }
    return report, results


# --- the paper's pipeline as the baseline --------------------------------------------------
#: The baseline's moving mean (the paper's 10 samples) and its alarm rule (the nodes' 0.5 s).
BASELINE_WINDOW = 10
BASELINE_PERSISTENCE = 5
BASELINE_MAX_TRAIN = 6000


def svm_baseline(flights: list[AlfaFlight], seed: int = 0) -> list[FlightResult]:
    """The paper's method on the same flights, leave one flight out: an RBF SVM (scaled
    features, balanced classes) on the six raw IMU signals (10 Hz, FRD) after a causal
    moving mean, labelled faulty from a surface failure's onset on; an alarm is the SVM
    saying fault for :data:`BASELINE_PERSISTENCE` consecutive samples."""
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    from swift_fdi.features import moving_mean

    data = []
    for f in flights:
        t, X = f.imu()
        t = t - t[0]
        X = moving_mean(X, BASELINE_WINDOW, 'causal')
        fails = f.failures
        kind = next(iter(fails), 'none')
        onset = fails[kind] - f.imu()[0][0] if fails else None
        y = np.zeros(len(t), int) if onset is None else (t >= onset).astype(int)
        data.append((f.name, kind, onset, t, X, y))
    rng = np.random.default_rng(seed)
    results = []
    for i, (name, kind, onset, t, X, _) in enumerate(data):
        train = [d for j, d in enumerate(data) if j != i and d[1] in HEADLINE_KINDS]
        Xt = np.concatenate([d[4] for d in train])
        yt = np.concatenate([d[5] for d in train])
        if len(Xt) > BASELINE_MAX_TRAIN:
            keep = rng.choice(len(Xt), BASELINE_MAX_TRAIN, replace=False)
            Xt, yt = Xt[keep], yt[keep]
        if len(np.unique(yt)) < 2:  # one class to learn (few flights): it says that class
            flagged = np.full(len(X), bool(yt[0]))
        else:
            model = make_pipeline(StandardScaler(), SVC(kernel='rbf', class_weight='balanced'))
            model.fit(Xt, yt)
            flagged = model.predict(X) == 1
        run, first, episodes, was = 0, None, 0, False
        for k, on in enumerate(flagged.tolist()):
            run = run + 1 if on else 0
            alarm = run >= BASELINE_PERSISTENCE
            if alarm and first is None:
                first = float(t[k])
            if alarm and not was and (onset is None or t[k] < onset):
                episodes += 1
            was = alarm if alarm or run == 0 else was
        correct = first is None if onset is None else first is not None and first >= onset
        free = float(t[-1]) if onset is None else float(onset)
        results.append(FlightResult(name, kind, onset, first, episodes, free, correct, {},
                                    t, None))  # fmt: skip
    return results


# --- the report ------------------------------------------------------------------------------
def _clean(x):
    """JSON-safe: NaN -> None, numpy scalars -> float."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _fmt(x, spec: str = '.2f') -> str:
    return '' if x is None or (isinstance(x, float) and not math.isfinite(x)) else f'{x:{spec}}'


#: How the report names each monitor.
MONITOR_LABELS = {
    'response': 'RLS response monitor, command/response pairs (what the anchor reads)',
    'servo': 'servo-output monitor (rc/out)',
    'both': 'both (an alarm from either)',
    'engine': 'engine monitor: throttle output held (rc/out; engine failures, fault-free)',
}


def _row(label: str, t: dict) -> str:
    flights = f'{t["flights"]}' + (
        f' (+{t["unmonitored"]} no input)' if t.get('unmonitored') else ''
    )
    return (
        f'| {label} | {flights} | {_fmt(t["accuracy"])} | {_fmt(t["precision"])} | '
        f'{_fmt(t["recall"])} | {_fmt(t["mean_delay_s"])} | {_fmt(t["max_delay_s"])} | '
        f'{t["false_alarm_flights"]} | {_fmt(t["false_alarms_per_hour"], ".1f")} |'
    )


def write_report(
    report: dict,
    results: dict[str, list[FlightResult]],
    baseline: list[FlightResult] | None,
    out: Path,
) -> dict[str, Path]:
    """``report.json``, ``report.md`` and a plot per flight in ``out``; their paths."""
    import json

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if baseline is not None:
        report['baseline_svm'] = summarise(baseline)
    (out / 'report.json').write_text(json.dumps(_clean(report), indent=1) + '\n')
    lines = [
        '# Health monitors on ALFA flights, leave one flight out',
        '',
        f'Data: {report["dataset"]}, `{report["path"]}`. Command: `swift-fdi alfa-eval`.',
        '',
        '| method | flights | accuracy | precision | recall | mean delay (s) | max delay (s) '
        '| fault-free flights with a false alarm | false alarms per flight-hour |',
        '|---|---|---|---|---|---|---|---|---|',
    ]
    for m, label in MONITOR_LABELS.items():
        lines.append(_row(label, report['monitors'][m]['totals']))
    if 'baseline_svm' in report:
        b = report['baseline_svm']['totals']
        lines.append(_row("the paper's SVM on the IMU (baseline)", b))
    a = ANCHOR
    lines += [
        f'| Keipour et al. 2019 (anchor, 22 flights) | 22 | {a["accuracy"]} | {a["precision"]} '
        f'| {a["recall"]} | {a["mean_delay_s"]} | {a["max_delay_s"]} | | |',
        '',
        'Headline rows: surface failures (elevator, aileron, rudder) and fault-free flights. '
        'A fault flight is correct when the first alarm follows the onset; a fault-free one '
        'when it raises none. ALFA emulates its surface failures by overriding the servo '
        'outputs, so rc/out shows the held surface: the servo-output monitor has what a real '
        'aircraft has only from servo position feedback, and would not see a surface jammed '
        'downstream of a working servo. The response monitor reads what the anchor reads.',
        '',
        '| group | flights | '
        + ' | '.join(f'{m}: accuracy, mean delay (s)' for m in MONITORS)
        + ' |',
        '|---|---|' + '---|' * len(MONITORS),
    ]
    for kind in report['monitors'][HEADLINE]['by_kind']:
        cells = []
        for m in MONITORS:
            g = report['monitors'][m]['by_kind'][kind]
            watched = kind in watched_kinds(m)
            cells.append(f'{_fmt(g["accuracy"])}, {_fmt(g["mean_delay_s"])}' if watched else '-')
        n = report['monitors'][HEADLINE]['by_kind'][kind]['flights']
        lines.append(f'| {kind} | {n} | ' + ' | '.join(cells) + ' |')
    runs = report.get('servo_quiet_runs', {})
    if runs:
        lines += [
            '',
            'How long a healthy output (the surfaces, the throttle) stays exactly unchanged '
            '(fault-free parts of all the flights, after the warm-up), whatever its drive: a '
            'held output cannot be told from it sooner unless it is driven hard.',
            '',
            '| output | longest unchanged (s) | in flight | output rate (Hz) |',
            '|---|---|---|---|',
        ]
        for name, r in runs.items():
            lines.append(f'| {name} | {r["longest_unchanged_s"]:.2f} | {r["flight"]} | '
                         f'{r["rate_hz"]:.1f} |')  # fmt: skip
    lines += [
        '',
        '| flight | failure | onset (s) | '
        + ' | '.join(f'{m}: first alarm (s), false alarms' for m in MONITORS)
        + ' | response monitor chosen on the other flights | topics not recorded |',
        '|---|---|---|' + '---|' * (len(MONITORS) + 2),
    ]
    for i, r in enumerate(results[HEADLINE]):
        p = r.params.response
        cells = []
        for m in MONITORS:
            x = results[m][i]
            if not x.monitored:
                cells.append('no input')
                continue
            # an alarm before the onset is wrong for any monitor; a miss only where it watches
            wrong = x.false_alarms > 0 or (not x.correct and x.kind in watched_kinds(m))
            cells.append(f'{_fmt(x.first_alarm_s, ".1f")}, {x.false_alarms}'
                         f'{" (wrong)" if wrong else ""}')  # fmt: skip
        lines.append(
            f'| {r.name} | {r.kind} | {_fmt(r.onset_s, ".1f")} | ' + ' | '.join(cells) + ' | '
            f'drift {p.drift:g}, forgetting {p.forgetting:g}, horizon {p.horizon}, '
            f'persistence {p.persistence}, statistic {p.statistic} | '
            f'{", ".join(r.signals.missing) if r.signals else ""} |'
        )
    (out / 'report.md').write_text('\n'.join(lines) + '\n')
    plots = out / 'flights'
    plots.mkdir(exist_ok=True)
    return {'json': out / 'report.json', 'markdown': out / 'report.md',
            'plots': plot_flights(results[HEADLINE], plots)}  # fmt: skip


def plot_flights(results: list[FlightResult], folder: Path) -> Path:
    """One PNG per flight: commanded vs measured attitude, each response channel's score
    over its threshold, each servo output's score over its threshold, the onset and the
    first alarm."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    for r in results:
        fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
        sig = r.signals
        for name, (u, y) in sig.pairs.items():
            (line,) = axes[0].plot(sig.t_s, y, lw=0.8, label=f'{name} measured')
            axes[0].plot(sig.t_s, u, lw=0.6, ls='--', color=line.get_color())
        axes[0].set_ylabel('rad (dashed: commanded)')
        for name, score in r.scores.items():
            axes[1].plot(r.t_s, score, lw=0.8, label=f'{name} score / threshold')
        axes[1].set_ylabel('response CUSUM / thr.')
        for name, score in r.servo_scores.items():
            axes[2].plot(sig.servo_t_s, score, lw=0.8, label=f'{name} output')
        axes[2].set_ylabel('servo held evidence / thr.')
        axes[2].set_xlabel('time since the first message, s')
        for ax in axes[1:]:
            ax.axhline(1.0, color='k', ls=':', lw=0.8, label='threshold')
        for ax in axes:
            ax.legend(loc='upper left', fontsize=7)
            if r.onset_s is not None:
                ax.axvline(r.onset_s, color='r', lw=1.0)
            if r.first_alarm_s is not None:
                ax.axvline(r.first_alarm_s, color='m', ls='--', lw=1.0)
        axes[0].set_title(f'{r.name}: {r.kind} (red onset, magenta first alarm of '
                          f'{r.monitor})', fontsize=9)  # fmt: skip
        fig.tight_layout()
        fig.savefig(folder / f'{r.name}.png', dpi=90)
        plt.close(fig)
    return folder
