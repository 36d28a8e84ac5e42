"""The effectiveness estimator's threshold checked on the calibration flights.

The estimator's alarm threshold is not fitted to flights: Lorden's bound gives each of its
16 detecting CUSUMs a mean time between false alarms of at least ``e^h`` samples for the exact
likelihood ratio, and the union bound shares the budget (``h = ln(16 x 3600 x 50 / 0.1)``,
17.2 nats at 0.1 false alarms per flight-hour). Its likelihood ratio is not exact (an extended
Kalman filter, Student-t innovations, gusts as coloured noise), so the bound can be loose on
one side or the other. This study checks it where the other monitors' alarm rules are set:
on the alarm rule's calibration flights (:func:`swift_fdi.learn.alarm_rule.calibration_plan`:
nominal flights of every scorecard condition, 180 s each, about 36 flight-hours per
turbulence level, development seeds from 607,000; never scored), per turbulence level the
estimator is told to expect:

* the false alarms at the shipped threshold (rising edges of the largest detecting CUSUM
  through it, as the node's status turns ERROR) and their 95 % Poisson upper rate;
* the smallest threshold on a grid with no false alarm on that level's hours (the rule the
  other monitors' thresholds follow: with 30 h or more, no false alarm is what keeps the 95 %
  upper bound within 0.1 per hour), and each level's largest CUSUM peak, with its condition.

Nothing here changes the estimator: it says whether its threshold, per level, is tighter or
looser than the budget asks.

Run: ``.venv/bin/python studies/estimator_threshold_check.py [--hours 36] [--jobs 2]``
(``--hours`` per turbulence level). Prints a table, then, as its last line, one JSON object.
"""

from __future__ import annotations

import argparse
import json

from joblib import Parallel, delayed
import numpy as np
from swift_fdi.estimation.bank import EffectivenessEstimator
from swift_fdi.learn.alarm_rule import CALIBRATION_HOURS_PER_LEVEL, calibration_plan
from swift_fdi.scorecard.protocol import TURBULENCE_LEVELS, FlightSpec
from swift_fdi.scorecard.scoring import HOUR_S, poisson_upper95
from swift_sim.flight import simulate

RATE_HZ = 50.0
#: The thresholds checked (nats): the grid, with the shipped one added.
GRID_NATS = (8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0, 25.0, 30.0, 40.0, 60.0, 100.0)


def _one(spec: FlightSpec) -> dict | None:
    """One calibration flight: its hours, the largest detecting CUSUM's peak, and its false
    alarms at each threshold (None: the flight left the envelope and is not counted, as the
    scorecard does)."""
    sc = spec.scenario()
    fl = simulate(sc)
    if not fl.ok:
        return None
    c = spec.condition
    est = EffectivenessEstimator.for_flight(
        c.airspeed_mps, c.turbulence, sc.imu.noise_std, RATE_HZ, identify=False
    )
    g, _ = est.update(fl.command, fl.imu)
    top = np.asarray(g)[:, : est.n_detect].max(axis=1)
    thresholds = (*GRID_NATS, est.threshold)
    alarms = []
    for h in thresholds:
        over = top >= h
        alarms.append(int((over & ~np.r_[False, over[:-1]]).sum()))
    return {
        'turbulence': c.turbulence,
        'condition': f'{c.airspeed_mps:g} m/s, {c.excitation}',
        'hours': float(fl.t_s[-1] - fl.t_s[0]) / HOUR_S,
        'peak_nats': float(top.max()),
        'alarms': alarms,
        'threshold': est.threshold,
        'seed': spec.seed,
    }


def summary(results: list[dict], level: str) -> dict:
    """One turbulence level's figures."""
    rs = [r for r in results if r['turbulence'] == level]
    hours = sum(r['hours'] for r in rs)
    shipped = rs[0]['threshold']
    alarms = np.sum([r['alarms'] for r in rs], axis=0)
    at_shipped = int(alarms[-1])
    clear = [h for h, a in zip(GRID_NATS, alarms[:-1], strict=True) if a == 0]
    worst = max(rs, key=lambda r: r['peak_nats'])
    return {
        'flights': len(rs),
        'hours': hours,
        'threshold_nats': shipped,
        'false_alarms': at_shipped,
        'fa_per_hour_upper95': poisson_upper95(at_shipped, hours),
        'false_alarms_by_threshold': {
            f'{h:g}': int(a) for h, a in zip(GRID_NATS, alarms[:-1], strict=True)
        },
        'smallest_clear_nats': clear[0] if clear else None,
        'peak_nats': worst['peak_nats'],
        'peak_flight': f'seed {worst["seed"]}, {worst["condition"]}',
        'flights_over_shipped': sum(r['peak_nats'] >= shipped for r in rs),
        'false_alarms_by_condition': {
            cond: {
                'hours': sum(r['hours'] for r in rs if r['condition'] == cond),
                'false_alarms': sum(r['alarms'][-1] for r in rs if r['condition'] == cond),
                'flights_over': sum(
                    r['peak_nats'] >= shipped for r in rs if r['condition'] == cond
                ),
            }
            for cond in sorted({r['condition'] for r in rs})
        },
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        '--hours', type=float, default=CALIBRATION_HOURS_PER_LEVEL, help='per turbulence level'
    )
    parser.add_argument('--jobs', type=int, default=2)
    args = parser.parse_args()
    specs = calibration_plan(args.hours)
    got = Parallel(n_jobs=args.jobs, verbose=5)(delayed(_one)(s) for s in specs)
    results = [r for r in got if r is not None]
    left = len(specs) - len(results)
    figures = {t: summary(results, t) for t in TURBULENCE_LEVELS}
    print(f'{len(specs)} calibration flights, {left} left the envelope (not counted)')
    print(
        'turbulence | hours | false alarms at the shipped threshold (95 % upper /h) | '
        'smallest clear threshold | largest peak (flight)'
    )
    for t, f in figures.items():
        clear = f['smallest_clear_nats']
        print(
            f'{t:10s} | {f["hours"]:.1f} | {f["false_alarms"]} at {f["threshold_nats"]:.1f} nats '
            f'({f["fa_per_hour_upper95"]:.3f}) | '
            f'{"none of the grid" if clear is None else f"{clear:g} nats"} | '
            f'{f["peak_nats"]:.1f} nats ({f["peak_flight"]})'
        )
        for cond, c in f['false_alarms_by_condition'].items():
            if c['false_alarms']:
                print(
                    f'    {cond}: {c["false_alarms"]} false alarms in {c["hours"]:.1f} h, '
                    f'{c["flights_over"]} flights over the threshold'
                )
    print(json.dumps({'hours_per_level': args.hours, 'left_envelope': left, **figures}))


if __name__ == '__main__':
    main()
