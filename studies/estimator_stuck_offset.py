"""A stuck elevator in calm air: the estimator's first alarm against the oracle's.

A stuck elevator often stops a fraction of a degree from where the controller then drives its
command. The oracle (:mod:`swift_fdi.scorecard.oracle`), which knows the stuck position, reads
that offset as a steady trickle of evidence; the detecting set's stuck hypothesis estimates the
position, and how long it may keep a sum at or below 0 decides whether it lives long enough to
learn it (docs/estimator.md, "A stuck surface's small offset"). Flights with the scorecard's
timing (180 s, both LQR loops, the pilot's excitation, the fault at a time drawn in [60, 150] s)
on development seeds (:data:`SEED_BASE` + 2,000 per airspeed + flight; never trained,
calibrated or scored on), ``--flights`` per airspeed; per variant of
:class:`~swift_fdi.estimation.bank.EffectivenessEstimator` (``VARIANTS``):

* the median and 95th percentile of the first alarm's delay after the fault (a flight without
  one counts as the flight's remaining time), beside the oracle's at the same budget;
* the flights whose alarm came more than 1 s after the oracle's;
* the flights whose leading hypothesis 5 s after the alarm is the stuck elevator (the
  scorecard's kind rule); alarms before the fault.

Run: ``.venv/bin/python studies/estimator_stuck_offset.py [--flights 30] [--jobs 2]`` (about
3 minutes on 2 cores). Prints a table, then, as its last line, one JSON object.
"""

from __future__ import annotations

import argparse
import json

from joblib import Parallel, delayed
import numpy as np
from swift_fdi.core.budget import FA_BUDGET_PER_HOUR
from swift_fdi.estimation.bank import EffectivenessEstimator
from swift_fdi.estimation.model_filter import Hypothesis, threshold_for
from swift_fdi.scorecard.oracle import Oracle
from swift_fdi.scorecard.protocol import STANDARD, Condition, FaultCell, FlightSpec
from swift_sim.airframe import SURFACES, SWIFT
from swift_sim.flight import simulate

SEED_BASE = 735_000
AIRSPEEDS_MPS = (15.0, 17.0)
AFTER_S = 5.0  # the scorecard's MAGNITUDE_AFTER_S
BEHIND_S = 1.0
VARIANTS = {
    # every field the variants differ in, spelled out (the defaults move)
    'page': {'free_floor': False, 'stuck_grace_s': None},  # re-started at 0 (before)
    'floor_grace_0.2': {'free_floor': True, 'stuck_grace_s': None},  # as the naming set's
    'floor_grace_1': {'free_floor': True, 'stuck_grace_s': 1.0},  # ... after 1 s
    'floor_grace_2': {'free_floor': True, 'stuck_grace_s': 2.0},  # ... after 2 s
}


def flights(n: int) -> list[FlightSpec]:
    """The study's flights: ``n`` per airspeed, the scorecard's fault window and length."""
    lo, hi = STANDARD.fault_window_s
    out = []
    for j, speed in enumerate(AIRSPEEDS_MPS):
        for i in range(n):
            seed = SEED_BASE + 2_000 * j + i
            rng = np.random.default_rng([seed, 7])
            t_f, sign = float(rng.uniform(lo, hi)), float(rng.choice([-1.0, 1.0]))
            cond = Condition('none', 'pilot', speed)
            cell = FaultCell('elevator', 'stuck')
            out.append(FlightSpec(i, cond, cell, seed, round(t_f, 2), sign, STANDARD.duration_s))
    return out


def _one(spec: FlightSpec, variants: tuple[str, ...]) -> dict | None:
    """The oracle's and each variant's first alarm after the fault on one flight, and the
    kind each names 5 s later (None: the flight left the envelope)."""
    sc = spec.scenario()
    fl = simulate(sc)
    if not fl.ok:
        return None
    t, t_f, rate = fl.t_s, spec.fault_time_s, sc.output_rate_hz
    left = float(t[-1] - t_f)

    def first(hit: np.ndarray) -> float | None:
        k = np.flatnonzero(hit & ~np.r_[False, hit[:-1]] & (t >= t_f - 1e-9))
        return float(t[k[0]] - t_f) if len(k) else None

    out: dict = {'airspeed_mps': spec.condition.airspeed_mps, 'seed': spec.seed, 'left_s': left}
    run = None
    for name in variants:
        est = EffectivenessEstimator.for_flight(
            spec.condition.airspeed_mps, 'none', sc.imu.noise_std, rate, **VARIANTS[name]
        )
        g, rec = est.update(fl.command, fl.imu, record=run is None)
        run = run or rec
        a = est.assess(g, est.parameters, est.parameter_var)
        d = first(a.alarm)
        kind = None
        if d is not None:
            k = min(int(np.searchsorted(t, t_f + d - 1e-9)) + round(AFTER_S * rate), len(t) - 1)
            lead = est.hyps[int(a.leader[k])]
            kind = f'{lead.surface} {lead.kind}'
        early = int((a.alarm & ~np.r_[False, a.alarm[:-1]] & (t < t_f - 1e-9)).sum())
        out[name] = {'delay_s': d, 'kind': kind, 'alarms_before': early}
    k0 = min(int(np.searchsorted(t, t_f - 1e-9)), len(t) - 1)
    stuck_at = float(fl.actual[k0, SURFACES.index('elevator')])  # the oracle knows it
    orc = Oracle(est.model, SWIFT.limits())
    go = orc.statistic(Hypothesis('elevator', 'stuck', stuck_at), fl.command, fl.imu, run)
    out['oracle'] = {'delay_s': first(go >= threshold_for(FA_BUDGET_PER_HOUR, rate))}
    return out


def summary(rows: list[dict], name: str) -> dict:
    """One variant's (or the oracle's) figures at one airspeed."""
    d = np.array(
        [r[name]['delay_s'] if r[name]['delay_s'] is not None else r['left_s'] for r in rows]
    )
    orc = np.array([r['oracle']['delay_s'] or r['left_s'] for r in rows])
    out = {
        'flights': len(rows),
        'delay_median_s': float(np.median(d)),
        'delay_p95_s': float(np.percentile(d, 95)),
        'found': sum(r[name]['delay_s'] is not None for r in rows),
    }
    if name != 'oracle':
        out.update(
            behind_oracle=int((d - orc > BEHIND_S).sum()),
            named_stuck=sum(r[name]['kind'] == 'elevator stuck' for r in rows),
            alarms_before=sum(r[name]['alarms_before'] for r in rows),
        )
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--flights', type=int, default=30, help='per airspeed')
    parser.add_argument('--jobs', type=int, default=2)
    parser.add_argument('--variants', nargs='+', choices=list(VARIANTS), default=list(VARIANTS))
    args = parser.parse_args()
    variants = tuple(args.variants)
    specs = flights(args.flights)
    got = Parallel(n_jobs=args.jobs, verbose=5)(delayed(_one)(s, variants) for s in specs)
    rows = [r for r in got if r is not None]
    print(f'{len(specs)} flights, {len(specs) - len(rows)} left the envelope (not counted)')
    figures: dict = {}
    for speed in AIRSPEEDS_MPS:
        at = [r for r in rows if r['airspeed_mps'] == speed]
        figures[f'{speed:g}'] = {n: summary(at, n) for n in ('oracle', *variants)}
    print(
        'variant | airspeed | median / p95 delay (s) | found | > 1 s behind the oracle | '
        'named stuck 5 s after | alarms before the fault'
    )
    for speed, per in figures.items():
        for name, f in per.items():
            extra = (
                ''
                if name == 'oracle'
                else f' | {f["behind_oracle"]} | {f["named_stuck"]} | {f["alarms_before"]}'
            )
            print(
                f'{name} | {speed} m/s | {f["delay_median_s"]:.2f} / {f["delay_p95_s"]:.2f} | '
                f'{f["found"]}/{f["flights"]}{extra}'
            )
    print(json.dumps({'flights_per_airspeed': args.flights, 'seed_base': SEED_BASE} | figures))


if __name__ == '__main__':
    main()
