"""Can the ALFA response monitor's thresholds come from a false-alarm budget? (issue 17)

The shipped rule (``swift_fdi/alfa/fit.py``) sets each channel's CUSUM threshold at a margin
over the largest fault-free score of the training flights, so it rises with every flight
added. This study replaces it with a threshold from a budget of ``--budget`` false alarms per
flight-hour (0.1, shared by the three channels): the CUSUM's excursions above zero (held for
the persistence) on the training flights' fault-free parts after the warm-up, pooled over
channels, their top ``--tail`` fraction fitted by a generalised Pareto tail (shape at least
0: no bounded tail assumed), and the threshold the level whose fitted rate of excursions
meets the budget. The grid point (forgetting, horizon, statistic, drift, persistence) is
chosen on the training flights as the shipped fit chooses it (most training faults found less
training false alarms, then the least mean delay). Scored leave one flight out as
``swift-fdi alfa-eval`` scores (a fault flight is right when its first alarm follows the
onset; a fault-free one when it raises none), over the surface failures and fault-free
flights; engine failures apart.

Labelled: this study was written after the shipped monitor's scores on these flights were
known; it changes nothing that is shipped. Prints one line per flight, then, as its last line,
one JSON object (``accuracy``, ``recall``, ``false_alarm_flights``, ``mean_delay_s``,
``median_threshold``, ``flights``).

Run: ``.venv/bin/python studies/alfa_budget_thresholds.py --path ../shared/data/alfa``
(about 3 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math

import numpy as np
from scipy import stats
from swift_fdi.alfa.fit import GRID
from swift_fdi.alfa.flights import flight_folders, load_flight
from swift_fdi.alfa.signals import (
    CHANNELS,
    RATE_HZ,
    SCALE_WINDOW_S,
    SURFACE_KINDS,
    UNLABELLED,
    WARMUP_S,
    flight_signals,
)
from swift_fdi.core.residual import cusum, first_alarm, residual_series, statistic

DRIFTS = (0.5, 1.0, 1.5, 2.0)
NAMES = [c.name for c in CHANNELS]
WARM = int(WARMUP_S * RATE_HZ)


def excursion_peaks(score: np.ndarray, persistence: int) -> np.ndarray:
    """The peak of each excursion above 0 of ``score`` held for ``persistence`` samples."""
    if len(score) < persistence:
        return np.zeros(0)
    held = np.lib.stride_tricks.sliding_window_view(score, persistence).min(axis=1)
    edges = np.diff(np.r_[False, held > 0, False].astype(np.int8))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return np.array([held[a:b].max() for a, b in zip(starts, ends, strict=True)])


def budget_threshold(
    peaks: np.ndarray, channel_hours: float, budget: float, tail: float, channels: int = len(NAMES)
):
    """The level whose fitted excursion rate (per channel-hour) is ``budget`` / ``channels``
    (the budget shared by the channels the peaks are pooled over)."""
    if len(peaks) < 20:
        return None
    u0 = float(np.quantile(peaks, 1.0 - tail))
    excess = peaks[peaks > u0] - u0
    rate, target = len(excess) / channel_hours, budget / channels
    if rate <= target:
        return u0
    shape, _, scale = stats.genpareto.fit(excess, floc=0.0)
    shape, ratio = max(shape, 0.0), rate / target
    return u0 + (scale * math.log(ratio) if shape < 1e-6 else scale / shape * (ratio**shape - 1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--path', required=True, help='the ALFA flights (CSV folders or bags)')
    parser.add_argument('--budget', type=float, default=0.1, help='false alarms per hour')
    parser.add_argument('--tail', type=float, default=0.2, help='fraction of peaks fitted')
    args = parser.parse_args()

    flights = []
    for folder in flight_folders(args.path, alfa_only=True):
        s = flight_signals(load_flight(folder))
        if s.kind == UNLABELLED:
            continue
        free = np.ones(len(s.t_s), bool) if s.onset_s is None else s.t_s < s.onset_s
        free[:WARM] = False
        z = {}
        for lam, horizon in itertools.product(GRID['forgetting'], GRID['horizon']):
            for ch in CHANNELS:
                u, y = s.pairs[ch.name]
                window = int(SCALE_WINDOW_S * RATE_HZ)
                z[lam, horizon, ch.name] = residual_series(ch, u, y, lam, horizon, window)
        flights.append((s, free, z))
    configs = list(
        itertools.product(
            GRID['forgetting'], GRID['horizon'], GRID['statistic'], DRIFTS, GRID['persistence']
        )
    )
    scores, peaks = {}, {}
    for i, (_, free, z) in enumerate(flights):
        for lam, horizon, stat, drift, pers in configs:
            key = (i, lam, horizon, stat, drift)
            if key not in scores:
                scores[key] = {}
                for n in NAMES:
                    v = statistic(*z[lam, horizon, n], stat)
                    v[:WARM] = np.nan
                    scores[key][n] = cusum(v, drift)
            peaks[i, lam, horizon, stat, drift, pers] = np.concatenate(
                [excursion_peaks(scores[key][n][free], pers) for n in NAMES]
            )
    hours = [free.sum() / RATE_HZ / 3600.0 for _, free, _ in flights]

    def alarm_s(i: int, config: tuple, h: float) -> float | None:
        lam, horizon, stat, drift, pers = config
        k = first_alarm(scores[i, lam, horizon, stat, drift], dict.fromkeys(NAMES, h), pers)
        return None if k is None else float(flights[i][0].t_s[k])

    rows = []
    for i, (s, _, _) in enumerate(flights):
        train = [j for j in range(len(flights)) if j != i]
        best = None
        for config in configs:
            pooled = np.concatenate([peaks[(j, *config)] for j in train])
            h = budget_threshold(
                pooled, sum(hours[j] for j in train) * len(NAMES), args.budget, args.tail
            )
            if h is None:
                continue
            found, false, delays = 0, 0, []
            for j in train:
                sj, t = flights[j][0], alarm_s(j, config, h)
                if t is not None and (sj.onset_s is None or t < sj.onset_s):
                    false += 1
                elif t is not None and sj.kind in SURFACE_KINDS:
                    found += 1
                    delays.append(t - sj.onset_s)
            rank = (found - false, -np.mean(delays) if delays else -math.inf)
            if best is None or rank > best[0]:
                best = (rank, config, h)
        _, config, h = best
        t = alarm_s(i, config, h)
        right = (t is None) if s.onset_s is None else (t is not None and t >= s.onset_s)
        rows.append((s, t, right, h))
        print(f'{s.name}: {s.kind}, alarm {t}, threshold {h:.1f}, {config}', flush=True)
    scored = [r for r in rows if r[0].kind != 'engines']
    faults = [r for r in scored if r[0].kind in SURFACE_KINDS]
    delays = [r[1] - r[0].onset_s for r in faults if r[2]]
    print(
        json.dumps(
            {
                'accuracy': round(sum(r[2] for r in scored) / len(scored), 4),
                'recall': round(sum(r[2] for r in faults) / len(faults), 4),
                'false_alarm_flights': sum(not r[2] for r in scored if r[0].kind == 'none'),
                'mean_delay_s': round(float(np.mean(delays)), 3) if delays else None,
                'median_threshold': round(float(np.median([r[3] for r in rows])), 2),
                'flights': len(scored),
            }
        )
    )


if __name__ == '__main__':
    main()
