"""The monitors' parameters from training flights only: every grid point's scores once per
flight (:func:`prepare`), then thresholds by the leave-one-out margin rule and the grid point
that finds most training faults (:func:`fit`), and the design choices the grid does not make
(which channels are rate-limited, the warm-up) by a leave-one-flight-out inside the training
flights (:func:`fit_nested`): nothing is chosen on a flight that is then scored."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import itertools
import math
from typing import NamedTuple

import numpy as np

from swift_fdi.alfa.signals import (
    CHANNELS,
    ENGINE_CHANNELS,
    HEADLINE_KINDS,
    RATE_HZ,
    SCALE_WINDOW_S,
    SERVO_CHANNELS,
    SURFACE_KINDS,
    WARMUP_S,
    FlightSignals,
    judged_right,
)
from swift_fdi.core.hysteresis import first_set, held_peak, set_indices
from swift_fdi.core.residual import (
    ResponseChannel,
    ResponseParams,
    cusum,
    residual_series,
    statistic,
)
from swift_fdi.core.servo_output import ServoChannel, servo_scores

#: Hyperparameters searched on the training flights: RLS forgetting, simulation horizon
#: (samples), CUSUM drift, persistence (samples).
GRID = {
    'forgetting': (0.99, 0.995),
    'horizon': (10, 20),
    'drift': (2.0, 3.0, 4.0),
    'persistence': (1, 3),
    'statistic': ('error', 'gain', 'both'),
}
#: Margins over the largest fault-free training score that a threshold may take (see fit).
MARGINS = (1.0, 1.1, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0)


class Design(NamedTuple):
    """The response monitor's choices that the grid search does not make: the channels whose
    model is driven through the rate limit (:class:`ResponseChannel`), the warm-up (s)."""

    rate_limited: tuple[str, ...]
    warmup_s: float

    def channels(self) -> list[ResponseChannel]:
        """:data:`CHANNELS` with this design's rate limits."""
        return [replace(c, rate_limited=c.name in self.rate_limited) for c in CHANNELS]

    def to_dict(self) -> dict:
        return {'rate_limited': list(self.rate_limited), 'warmup_s': self.warmup_s}


#: What :func:`fit_nested` chooses among inside each training fold: no channel, the roll
#: channel (the choice made after looking at the 20 shared flights) or all three
#: rate-limited; a warm-up of 20, 30 (the one fixed before any fit) or 45 s.
DESIGNS = tuple(
    Design(rl, w) for rl in ((), ('roll',), ('roll', 'pitch', 'yaw')) for w in (20.0, 30.0, 45.0)
)
#: The design :func:`fit` uses when not told: the one shipped before the nested selection.
DEFAULT_DESIGN = Design(('roll',), WARMUP_S)


@dataclass
class Prepared:
    """A flight's CUSUM scores for every design and grid point: they do not depend on the
    training flights, so leave-one-out computes them once."""

    signals: FlightSignals
    #: (design, (forgetting, horizon, statistic, drift)) -> per channel, the CUSUM score
    scores: dict[tuple[Design, tuple], dict[str, np.ndarray]] = field(default_factory=dict)
    servo_scores: dict[str, np.ndarray] = field(default_factory=dict)
    _peaks: dict[tuple, np.ndarray] = field(default_factory=dict, repr=False)
    _stacked: dict[tuple, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def fault_free(self) -> np.ndarray:
        """Grid samples before the onset (all of a fault-free flight)."""
        s = self.signals
        return np.ones(len(s.t_s), bool) if s.onset_s is None else s.t_s < s.onset_s

    def peak(self, design: Design, key: tuple, persistence: int) -> np.ndarray:
        """Per channel of :data:`CHANNELS`, the largest score held for ``persistence``
        samples while fault-free (computed once: a nested fit asks again and again)."""
        memo = (design, key, persistence)
        if memo not in self._peaks:
            free = self.fault_free
            scores = self.scores[(design, key)]
            self._peaks[memo] = np.array(
                [held_peak(scores[c.name][free], persistence) for c in CHANNELS]
            )
        return self._peaks[memo]

    def stacked(self, design: Design, key: tuple) -> np.ndarray:
        """The scores of :data:`CHANNELS` as rows of one array (kept: see :meth:`peak`)."""
        memo = (design, key)
        if memo not in self._stacked:
            scores = self.scores[memo]
            self._stacked[memo] = np.vstack([scores[c.name] for c in CHANNELS])
        return self._stacked[memo]

    def above(self, design: Design, key: tuple, threshold: np.ndarray) -> np.ndarray:
        """Per grid sample, whether any channel's score is over its threshold (thresholds in
        the order of :data:`CHANNELS`): what the monitor's one persistence rule counts, as
        :func:`swift_fdi.core.residual.first_alarm` does on the score dicts."""
        return (self.stacked(design, key) > threshold[:, None]).any(axis=0)

    def servo_peak(self) -> dict[str, float]:
        """Per servo channel, the largest score after the warm-up while fault-free."""
        free = self.signals.servo_healthy()
        return {n: float(v[free].max(initial=0.0)) for n, v in self.servo_scores.items()}


def prepare(signals: FlightSignals, designs: tuple[Design, ...] = DESIGNS) -> Prepared:
    """Every design's and grid point's CUSUM scores of one flight."""
    prep = Prepared(signals)
    for lam, horizon in itertools.product(GRID['forgetting'], GRID['horizon']):
        series = {}  # (channel, rate-limited) -> (z_error, z_gain)
        for ch in CHANNELS:
            u, y = signals.pairs[ch.name]
            for limited in sorted({ch.name in d.rate_limited for d in designs}):
                series[(ch.name, limited)] = residual_series(
                    replace(ch, rate_limited=limited),
                    u,
                    y,
                    lam,
                    horizon,
                    int(SCALE_WINDOW_S * RATE_HZ),
                )
        for design in designs:
            warm = int(design.warmup_s * RATE_HZ)
            for stat, drift in itertools.product(GRID['statistic'], GRID['drift']):
                scores = {}
                for ch in CHANNELS:
                    ze, zg = series[(ch.name, ch.name in design.rate_limited)]
                    z = statistic(ze, zg, stat)
                    z[:warm] = np.nan
                    scores[ch.name] = cusum(z, drift)
                prep.scores[(design, (lam, horizon, stat, drift))] = scores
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
    peaks = np.asarray(peaks, dtype=float)
    margin = MARGINS[-1]
    if len(peaks) > 1:
        # per flight and channel, the largest peak of the other flights: the largest of all,
        # or the second largest for the flight that holds it (a tie leaves the largest)
        ranked = np.sort(peaks, axis=0)
        others = np.where(peaks == ranked[-1], ranked[-2], ranked[-1])
        for m in MARGINS:
            if (peaks <= m * others + 1.0).all():
                margin = m
                break
    return margin * peaks.max(axis=0) + 1.0


@dataclass
class MonitorParams:
    """What :func:`fit` chooses on the training flights: the response monitor's parameters
    and design, the surface outputs' and the throttle's thresholds (nats; empty when the
    flights have no servo outputs); with :func:`fit_nested`, how each design scored."""

    response: ResponseParams
    servo_threshold: dict[str, float]
    engine_threshold: dict[str, float] = field(default_factory=dict)
    design: Design = DEFAULT_DESIGN
    selection: list[dict] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {
            **self.response.to_dict(),
            'design': self.design.to_dict(),
            'servo_threshold': self.servo_threshold,
            'engine_threshold': self.engine_threshold,
            **({'selection': self.selection} if self.selection else {}),
        }


def _response_fit(train: list[Prepared], design: Design) -> ResponseParams:
    """The grid point and thresholds of ``design`` from ``train`` (see :func:`fit`)."""
    best = None
    names = [c.name for c in CHANNELS]
    keys = [key for d, key in train[0].scores if d == design]
    if not keys:
        raise ValueError(f'design {design} was not prepared')
    faulty = [p for p in train if p.signals.kind in SURFACE_KINDS]
    for key, persistence in itertools.product(keys, GRID['persistence']):
        thresholds = margin_thresholds(np.stack([p.peak(design, key, persistence) for p in train]))
        found, delays = 0, []
        for p in faulty:
            k = first_set(p.above(design, key, thresholds), persistence)
            if k is not None and p.signals.t_s[k] >= p.signals.onset_s:
                found += 1
                delays.append(p.signals.t_s[k] - p.signals.onset_s)
        rank = (found, -np.mean(delays) if delays else -math.inf)
        if best is None or rank > best[0]:
            lam, horizon, stat, drift = key
            params = ResponseParams(
                dict(zip(names, thresholds.tolist(), strict=True)),
                drift,
                persistence,
                int(design.warmup_s * RATE_HZ),
                lam,
                horizon,
                int(SCALE_WINDOW_S * RATE_HZ),
                stat,
            )
            best = (rank, params)
    return best[1]


def fit(train: list[Prepared], design: Design = DEFAULT_DESIGN) -> MonitorParams:
    """Thresholds and hyperparameters from training flights only, for one ``design``.

    For each grid point, the response channels' thresholds come from the training flights'
    fault-free peaks (:func:`margin_thresholds`); the grid point detecting most training
    surface faults after their onset, then with the least mean delay, wins. The servo
    thresholds come from the same rule on the servo scores, the surfaces' and the
    throttle's each with their own margin.
    """
    servo_peaks = [p.servo_peak() for p in train if p.servo_scores]  # each flight's, once

    def output_thresholds(channels: list[ServoChannel]) -> dict[str, float]:
        if not servo_peaks:
            return {}
        names = [c.name for c in channels]
        peaks = np.array([[flight[n] for n in names] for flight in servo_peaks])
        return dict(zip(names, margin_thresholds(peaks).tolist(), strict=True))

    return MonitorParams(
        _response_fit(train, design),
        output_thresholds(SERVO_CHANNELS),
        output_thresholds(ENGINE_CHANNELS),
        design,
    )


def _above(prep: Prepared, design: Design, params: ResponseParams) -> np.ndarray:
    key = (params.forgetting, params.horizon, params.statistic, params.drift)
    threshold = np.array([params.threshold[c.name] for c in CHANNELS])
    return prep.above(design, key, threshold)


def alarm_onsets(prep: Prepared, params: MonitorParams) -> np.ndarray:
    """Grid indices at which the response monitor fitted as ``params`` raises each alarm on
    ``prep``'s flight, from its whole-record scores: the rule of
    :class:`swift_fdi.core.residual.ResponseMonitor` (one persistence on any channel above
    its threshold), which the sample-by-sample run reaches too (tests/alfa/)."""
    above = _above(prep, params.design, params.response)
    return set_indices(above, params.response.persistence)


def fit_nested(train: list[Prepared], designs: tuple[Design, ...] = DESIGNS) -> MonitorParams:
    """:func:`fit` with the design chosen inside ``train``: each design is fitted on all but
    one training flight and judged on that one, for every training flight in turn (a
    leave-one-flight-out within the training flights); the design judging most of them
    right wins, ties to the smaller mean delay, then to the order of ``designs``. With fewer
    than two training flights there is nothing to judge on: the first design."""
    rows = []
    # the headline flights, each judged by a fit on the others (none with one flight)
    judged_on = [j for j, p in enumerate(train) if p.signals.kind in HEADLINE_KINDS]
    judged_on = judged_on if len(train) > 1 else []
    for design in designs:
        right = 0
        delays = []
        for j in judged_on:
            held = train[j].signals
            params = _response_fit([p for i, p in enumerate(train) if i != j], design)
            k = first_set(_above(train[j], design, params), params.persistence)
            first = None if k is None else float(held.t_s[k])
            if judged_right(first, held.onset_s):
                right += 1
                if held.onset_s is not None:
                    delays.append(first - held.onset_s)
        rows.append(
            {
                **design.to_dict(),
                'judged': len(judged_on),
                'right': right,
                'mean_delay_s': float(np.mean(delays)) if delays else None,
            }
        )
    ranks = [(r['right'], -(r['mean_delay_s'] or 0.0) if r['right'] else 0.0) for r in rows]
    best = max(range(len(designs)), key=lambda i: (ranks[i], -i))
    params = fit(train, designs[best])
    params.selection = rows
    return params
