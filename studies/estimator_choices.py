"""The effectiveness estimator's design choices, measured on development flights.

Seeds 600,000-603,000: below the scorecard's scoring range (>= 1,000,000) and apart from every
training, calibration and evaluation seed, so that nothing scored chose them. Each variant
changes one choice of :class:`swift_fdi.estimation.bank.EffectivenessEstimator` from the
shipped one (Student-t innovations with 5 degrees of freedom, 2 s warm-up, stuck position
estimated with a 3 degree prior):

* ``gaussian``, ``dof10``: the innovations' likelihood;
* ``no_warmup``: evidence from the first sample on;
* ``stuck_frozen``: a stuck hypothesis' position frozen where the no-fault filter had the
  surface at the candidate onset (prior 0);
* ``no_stall_hold``, ``stall_settle_0``, ``stall_settle_1s``: evidence gathered near the
  stall too, or held there with no settling, or with 1 s of it (shipped: 0.5 s);
* ``stall_at_peak``, ``stall_from_2pc``: evidence held from the lift curve's peak (11.9
  degrees; the rule before), or from where it falls 2 % below its linear part (10.5 degrees),
  not 1 % (9.7 degrees, shipped).

Measured per variant: false alarms on 46 nominal flights of 180 s (the scorecard's 12
conditions, 4 seeds each, 2.3 h), the delay of a 30 % aileron LOE in light turbulence (10
flights, fault at 60 s), and the kind named 5 s after the alarm of a stuck elevator in calm air
(2 flights, fault at 100 s), and false alarms near the stall: 60 nominal flights of 180 s in
moderate turbulence at 15 m/s (seeds 602,000-602,059; those that stay in the envelope are
scored; with the fraction of their samples held), and, in that condition with the pilot's
excitation, the delay of a 30 % elevator or aileron LOE (8 flights each, seeds
603,000-603,007, fault at 60 s). Prints a table, then, as its last line, one JSON object.

Run: ``.venv/bin/python studies/estimator_choices.py [--jobs 2]`` (about 8 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math

from joblib import Parallel, delayed
import numpy as np
from swift_fdi.estimation.bank import (
    EffectivenessEstimator,
    lift_linear_limit_alpha_rad,
    lift_peak_alpha_rad,
)
from swift_fdi.scorecard.protocol import Condition, FaultCell, FlightSpec
from swift_sim.flight import simulate

VARIANTS = {
    'shipped': {},
    'gaussian': {'innovation_dof': math.inf},
    'dof10': {'innovation_dof': 10.0},
    'no_warmup': {'warmup_s': 0.0},
    'stuck_frozen': {'stuck_prior_std_rad': 0.0},
    'no_stall_hold': {'stall_alpha_rad': math.inf},
    'stall_settle_0': {'stall_settle_s': 0.0},
    'stall_settle_1s': {'stall_settle_s': 1.0},
    # held from the lift curve's peak (11.9 degrees), or from where it falls 2 % below its
    # linear part (10.5), not 1 % (9.7, shipped)
    'stall_at_peak': {'stall_alpha_rad': lift_peak_alpha_rad()},
    'stall_from_2pc': {'stall_alpha_rad': lift_linear_limit_alpha_rad(loss=0.02)},
}
RATE_HZ = 50.0


def _flights() -> list[tuple[str, FlightSpec]]:
    conds = list(itertools.product(('none', 'light', 'moderate'), ('none', 'pilot'), (15.0, 17.0)))
    out = [
        ('nominal', FlightSpec(0, Condition(*c), None, 601000 + i, 60.0, 1.0, 180.0))
        for i, c in enumerate(conds * 4)
    ]
    out += [
        (
            'near_stall',
            FlightSpec(0, Condition('moderate', e, 15.0), None, 602000 + i, 60.0, 1.0, 180.0),
        )
        for i, e in enumerate(('none', 'pilot') * 30)
    ]
    out += [
        (
            'aileron30',
            FlightSpec(
                0,
                Condition('light', 'pilot', 15.0),
                FaultCell('aileron', 'loe', 0.3),
                seed,
                60.0,
                1.0,
                90.0,
            ),
        )
        for seed in range(600300, 600310)
    ]
    out += [
        (
            'stuck',
            FlightSpec(
                0,
                Condition('none', 'pilot', 15.0),
                FaultCell('elevator', 'stuck'),
                seed,
                100.0,
                1.0,
                180.0,
            ),  # fmt: skip
        )
        for seed in (600200, 600201)
    ]
    out += [
        (
            'moderate_faults',
            FlightSpec(
                0,
                Condition('moderate', 'pilot', 15.0),
                FaultCell(surface, 'loe', 0.3),
                seed,
                60.0,
                1.0,
                120.0,
            ),  # fmt: skip
        )
        for surface in ('elevator', 'aileron')
        for seed in range(603000, 603008)
    ]
    return out


def _one(group: str, spec: FlightSpec, variants: tuple[str, ...]) -> dict:
    """Every variant of ``variants`` on one flight."""
    sc = spec.scenario()
    fl = simulate(sc)
    out = {'group': group, 'ok': fl.ok, 'hours': float(fl.t_s[-1]) / 3600.0}
    if not fl.ok:
        return out
    c = spec.condition
    for name in variants:
        change = VARIANTS[name]
        est = EffectivenessEstimator.for_flight(
            c.airspeed_mps, c.turbulence, sc.imu.noise_std, RATE_HZ, **change
        )
        g, _ = est.update(fl.command, fl.imu)
        a = est.assess(g, est.parameters, est.parameter_var)
        rise = np.flatnonzero(a.alarm & ~np.r_[False, a.alarm[:-1]])
        t_f = spec.fault_time_s if spec.cell else math.inf
        after = rise[fl.t_s[rise] >= t_f]
        later = min(int(after[0]) + round(5 * RATE_HZ), len(g) - 1) if len(after) else None
        out[name] = {
            'held': float(est.stalled.mean()),
            'alarms_before': int((fl.t_s[rise] < t_f).sum()),
            'delay_s': float(fl.t_s[after[0]] - t_f) if len(after) else None,
            'kind_5s': est.hyps[int(a.leader[later])].kind if later is not None else None,
        }
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--jobs', type=int, default=2)
    parser.add_argument('--variants', nargs='+', choices=list(VARIANTS), default=list(VARIANTS))
    groups = ('nominal', 'near_stall', 'aileron30', 'stuck', 'moderate_faults')
    parser.add_argument('--groups', nargs='+', choices=groups, default=list(groups))
    args = parser.parse_args()
    variants = tuple(args.variants)
    results = Parallel(n_jobs=args.jobs, verbose=5)(
        delayed(_one)(g, s, variants) for g, s in _flights() if g in args.groups
    )
    nominal = [r for r in results if r['group'] == 'nominal' and r['ok']]
    hours = sum(r['hours'] for r in nominal)
    figures: dict = {'nominal_flights': len(nominal), 'nominal_hours': round(hours, 2)}
    print(f'{len(nominal)} nominal flights ({hours:.2f} h) in the envelope')
    stall = [r for r in results if r['group'] == 'near_stall' and r['ok']]
    stall_h = sum(r['hours'] for r in stall)
    figures.update({'near_stall_flights': len(stall), 'near_stall_hours': round(stall_h, 2)})
    print(f'{len(stall)} near-stall flights ({stall_h:.2f} h) in the envelope')
    print(
        'variant         | false alarms | near stall | 30 % aileron LOE delay s (median, max) '
        '| stuck kind'
    )
    for name in variants:
        fa = sum(r[name]['alarms_before'] for r in nominal)
        fa_stall = sum(r[name]['alarms_before'] for r in stall)
        d = [r[name]['delay_s'] for r in results if r['group'] == 'aileron30' and r['ok']]
        found = [x for x in d if x is not None]
        kinds = [r[name]['kind_5s'] for r in results if r['group'] == 'stuck' and r['ok']]
        figures[name] = {
            'false_alarms': fa,
            'false_alarms_near_stall': fa_stall,
            'aileron30_found': f'{len(found)}/{len(d)}',
            'aileron30_delay_median_s': float(np.median(found)) if found else None,
            'aileron30_delay_max_s': max(found) if found else None,
            'stuck_kind_5s': kinds,
        }
        mod = [r for r in results if r['group'] == 'moderate_faults' and r['ok']]
        mod_d = [r[name]['delay_s'] for r in mod if r[name]['delay_s'] is not None]
        figures[name].update(
            {
                'near_stall_held': float(np.mean([r[name]['held'] for r in stall]))
                if stall
                else None,
                'moderate_faults_found': f'{len(mod_d)}/{len(mod)}',
                'moderate_faults_delay_median_s': float(np.median(mod_d)) if mod_d else None,
                'moderate_faults_false_alarms': sum(r[name]['alarms_before'] for r in mod),
            }
        )
        med = f'{np.median(found):.2f}, {max(found):.2f}' if found else '-'
        print(
            f'{name:15s} | {fa:12d} | {fa_stall:10d} | {len(found)}/{len(d)} found: {med:24s} '
            f'| {kinds}'
        )
    print(json.dumps(figures))


if __name__ == '__main__':
    main()
