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

* the false alarms at Lorden's threshold (rising edges of the largest detecting CUSUM
  through it, as the node's status turns ERROR) and their 95 % Poisson upper rate;
* the smallest threshold on a grid with no false alarm on that level's hours (the rule the
  other monitors' thresholds follow: with 30 h or more, no false alarm is what keeps the 95 %
  upper bound within 0.1 per hour), and each level's largest CUSUM peak, with its condition.

Nothing here changes the estimator: it says whether its threshold, per level, is tighter or
looser than the budget asks. ``--delays`` also measures what a lower calm-air threshold would
be worth: the targeted faults (elevator and aileron LOE 20-90 %, stuck) in calm air with the
pilot's excitation at both airspeeds, ``--delay-seeds`` flights per cell (development seeds
from :data:`DELAY_SEED`, the fault at a time drawn in [30, 70] s, the flight 15 s longer),
the median delay of the first crossing after the fault at Lorden's threshold and at each
of :data:`DELAY_THRESHOLDS_NATS`.

``--choices`` (JSON) runs the bank with other values of its fields, e.g. ``'{"free_floor":
false, "stuck_grace_s": null}'`` for the detecting set as it was before 2026-12-22.

Run: ``.venv/bin/python studies/estimator_threshold_check.py [--hours 36] [--jobs 2]
[--delays [--delay-seeds 6]] [--choices JSON]`` (``--hours`` per turbulence level). Prints a
table, then, as its last line, one JSON object.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json

from joblib import Parallel, delayed
import numpy as np
from swift_fdi.estimation.bank import EffectivenessEstimator
from swift_fdi.learn.alarm_rule import CALIBRATION_HOURS_PER_LEVEL, calibration_plan
from swift_fdi.scorecard.protocol import TURBULENCE_LEVELS, Condition, FaultCell, FlightSpec
from swift_fdi.scorecard.scoring import HOUR_S, poisson_upper95
from swift_sim.flight import simulate

RATE_HZ = 50.0
#: The thresholds checked (nats): the grid, with Lorden's added.
GRID_NATS = (8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0, 25.0, 30.0, 40.0, 60.0, 100.0)
#: ``--delays``: the first seed of its fault flights (development seeds) and the thresholds
#: its delays are measured at besides Lorden's (nats).
DELAY_SEED = 661000
DELAY_THRESHOLDS_NATS = (14.0, 12.0)


def _flown(spec: FlightSpec, choices: dict):
    """Fly ``spec`` and run the detecting set on it (the alarm is its alone: the naming set
    never changes it): the flight, the bank, and its largest detecting CUSUM per sample; None
    for a flight that left the envelope (not counted, as the scorecard does)."""
    sc = spec.scenario()
    fl = simulate(sc)
    if not fl.ok:
        return None
    c = spec.condition
    # on Lorden's threshold (threshold_nats None), the one this study checks, not the one per
    # turbulence level the bank takes from it (CHECKED_THRESHOLD_NATS)
    est = EffectivenessEstimator.for_flight(
        c.airspeed_mps, c.turbulence, sc.imu.noise_std, RATE_HZ, identify=False,
        threshold_nats=None, **choices,
    )  # fmt: skip
    g, _ = est.update(fl.command, fl.imu)
    return fl, est, np.asarray(g)[:, : est.n_detect].max(axis=1)


def _one(spec: FlightSpec, choices: dict) -> dict | None:
    """One calibration flight: its hours, the largest detecting CUSUM's peak, and its false
    alarms at each threshold (None: the flight left the envelope and is not counted, as the
    scorecard does)."""
    flown = _flown(spec, choices)
    if flown is None:
        return None
    fl, est, top = flown
    c = spec.condition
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


def delay_specs(seeds: int) -> list[FlightSpec]:
    """``--delays``' flights: every targeted cell in calm air with the pilot's excitation, at
    both airspeeds, ``seeds`` flights each."""
    surfaces = ('elevator', 'aileron')  # the estimator's, and the targeted cells'
    cells = [FaultCell(s, 'loe', lv) for s in surfaces for lv in (0.2, 0.35, 0.5, 0.75, 0.9)]
    cells += [FaultCell(s, 'stuck') for s in surfaces]
    out = []
    for speed, cell, _ in itertools.product((15.0, 17.0), cells, range(seeds)):
        seed = DELAY_SEED + len(out)
        rng = np.random.default_rng([seed, 7])
        t_f = round(float(rng.uniform(30.0, 70.0)), 2)
        sign = float(rng.choice([-1.0, 1.0]))
        cond = Condition('none', 'pilot', speed)
        out.append(FlightSpec(len(out), cond, cell, seed, t_f, sign, t_f + 15.0))
    return out


def _delays(spec: FlightSpec, choices: dict) -> dict | None:
    """One fault flight: the delay of the largest detecting CUSUM's first crossing after the
    fault, at Lorden's threshold and at each of :data:`DELAY_THRESHOLDS_NATS` (None: no
    crossing before the flight ends), and whether it crossed any of them before the fault."""
    flown = _flown(spec, choices)
    if flown is None:
        return None
    fl, est, top = flown
    c = spec.condition
    t, t_f = fl.t_s, spec.fault_time_s
    out = {'cell': f'{c.airspeed_mps:g} m/s, {spec.cell.name}'}
    for h in (est.threshold, *DELAY_THRESHOLDS_NATS):
        k = np.flatnonzero((top >= h) & (t >= t_f))
        out[f'{h:.1f}'] = float(t[k[0]] - t_f) if len(k) else None
    out['early'] = bool((top[t < t_f] >= min(DELAY_THRESHOLDS_NATS)).any())
    return out


def delay_table(seeds: int, jobs: int, choices: dict) -> dict:
    """``--delays``: per cell, the flights found and the median delay at each threshold
    (printed, and returned for the JSON line)."""
    got = Parallel(n_jobs=jobs)(delayed(_delays)(s, choices) for s in delay_specs(seeds))
    done = [r for r in got if r is not None]
    keys = [k for k in done[0] if k not in ('cell', 'early')]
    print(f'calm air, pilot: median delay (found of flown) at {", ".join(keys)} nats')
    cells: dict = {}
    for cell in dict.fromkeys(r['cell'] for r in done):
        rs = [r for r in done if r['cell'] == cell]
        row = {}
        for k in keys:
            found = [r[k] for r in rs if r[k] is not None]
            median = float(np.median(found)) if found else None
            row[k] = {'found': len(found), 'flown': len(rs), 'median_s': median}
        cells[cell] = row
        shown = [
            ('-' if v['median_s'] is None else f'{v["median_s"]:.2f} s')
            + f' ({v["found"]}/{v["flown"]})'
            for v in row.values()
        ]
        print(f'  {cell}: ' + ' | '.join(shown))
    early = sum(r['early'] for r in done)
    print(f'  flights crossing {min(DELAY_THRESHOLDS_NATS):g} nats before the fault: {early}')
    return {'cells': cells, 'crossed_before_fault': early}


def summary(results: list[dict], level: str) -> dict:
    """One turbulence level's figures."""
    rs = [r for r in results if r['turbulence'] == level]
    hours = sum(r['hours'] for r in rs)
    lorden = rs[0]['threshold']
    alarms = np.sum([r['alarms'] for r in rs], axis=0)
    at_lorden = int(alarms[-1])
    clear = [h for h, a in zip(GRID_NATS, alarms[:-1], strict=True) if a == 0]
    worst = max(rs, key=lambda r: r['peak_nats'])
    return {
        'flights': len(rs),
        'hours': hours,
        'threshold_nats': lorden,
        'false_alarms': at_lorden,
        'fa_per_hour_upper95': poisson_upper95(at_lorden, hours),
        'false_alarms_by_threshold': {
            f'{h:g}': int(a) for h, a in zip(GRID_NATS, alarms[:-1], strict=True)
        },
        'smallest_clear_nats': clear[0] if clear else None,
        'peak_nats': worst['peak_nats'],
        'peak_flight': f'seed {worst["seed"]}, {worst["condition"]}',
        'flights_over_threshold': sum(r['peak_nats'] >= lorden for r in rs),
        'false_alarms_by_condition': {
            cond: {
                'hours': sum(r['hours'] for r in rs if r['condition'] == cond),
                'false_alarms': sum(r['alarms'][-1] for r in rs if r['condition'] == cond),
                'flights_over': sum(
                    r['peak_nats'] >= lorden for r in rs if r['condition'] == cond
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
    parser.add_argument('--delays', action='store_true', help='also the calm-air delays')
    parser.add_argument('--delay-seeds', type=int, default=6, help='flights per fault cell')
    parser.add_argument(
        '--choices',
        type=json.loads,
        default={},
        help="the estimator's fields to vary, as JSON (e.g. '{\"free_floor\": false}')",
    )
    args = parser.parse_args()
    fields = {f.name for f in dataclasses.fields(EffectivenessEstimator) if f.init}
    fields -= {'model', 'limits', 'identify', 'threshold_nats'}  # the study sets these
    got = args.choices if isinstance(args.choices, dict) else {None: args.choices}
    if set(got) - fields:
        parser.error(
            f"--choices: not one of the bank's fields {sorted(fields)}: "
            f'{sorted(map(str, set(got) - fields))}'
        )
    specs = calibration_plan(args.hours)
    got = Parallel(n_jobs=args.jobs, verbose=5)(delayed(_one)(s, args.choices) for s in specs)
    results = [r for r in got if r is not None]
    left = len(specs) - len(results)
    figures = {t: summary(results, t) for t in TURBULENCE_LEVELS}
    print(f'{len(specs)} calibration flights, {left} left the envelope (not counted)')
    print(
        "turbulence | hours | false alarms at Lorden's threshold (95 % upper /h) | "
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
    if args.delays:
        figures['delays'] = delay_table(args.delay_seeds, args.jobs, args.choices)
    print(
        json.dumps(
            {'hours_per_level': args.hours, 'choices': args.choices, 'left_envelope': left}
            | figures
        )
    )


if __name__ == '__main__':
    main()
