"""The monitors' parameters from training flights only: every grid point's scores once per
flight (:func:`prepare`), then thresholds by the leave-one-out margin rule and the grid point
that finds most training faults (:func:`fit`)."""

from __future__ import annotations

from dataclasses import dataclass, field
import itertools
import math

import numpy as np

from swift_fdi.alfa.signals import (
    CHANNELS,
    ENGINE_CHANNELS,
    RATE_HZ,
    SCALE_WINDOW_S,
    SERVO_CHANNELS,
    SURFACE_KINDS,
    WARMUP_S,
    FlightSignals,
)
from swift_fdi.core.hysteresis import held_peak
from swift_fdi.core.residual import (
    ResponseParams,
    cusum,
    first_alarm,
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
                threshold,
                drift,
                persistence,
                int(WARMUP_S * RATE_HZ),
                lam,
                horizon,
                int(SCALE_WINDOW_S * RATE_HZ),
                stat,
            )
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
