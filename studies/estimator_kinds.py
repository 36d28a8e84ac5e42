"""The effectiveness estimator's fault kind and LOE size, measured on development flights.

The scorecard's kind and size rules, on flights the scorecard never flies: seeds
604,000-604,999, below its scoring range (>= 1,000,000) and apart from every training,
calibration and evaluation seed. Per condition with the pilot's excitation (calm, light and
moderate turbulence at 15 and 17 m/s) and per fault cell (elevator and aileron: LOE 20, 35, 50,
75 and 90 %, stuck, and a bias of 2 degrees), ``--seeds`` flights (2: 168 flights); the fault at
a time drawn uniformly in [30, 70] s, the flight 12 s longer.

Measured per variant of :class:`swift_fdi.estimation.bank.EffectivenessEstimator`:

* ``kind``: the share of the detections of the targeted cells (LOE >= 20 %, stuck) whose
  leading hypothesis 5 s after the alarm is of the flight's kind (the scorecard's rule);
* ``magnitude_p95``: the 95th percentile over the detected LOE flights of |LOE estimate - LOE|
  5 s after the alarm, a flight then named otherwise counting 1 (the scorecard's rule);
* detections, their median delay, and alarms before the fault.

Variants (``VARIANTS``): ``detecting`` (no naming set: the hypotheses that raise the alarm,
Page's CUSUM re-started at 0, the LOE and bias sizes at their grid values, name the kind too),
``naming`` (the shipped design: a second copy of the grid, each LOE's size and each bias
estimated about its grid value, re-started 5 nats below 0 or after 0.2 s at or below 0, names
the kind and the LOE on the surface the detecting set isolates), ``naming_no_grace`` (re-started
at the floor only), ``naming_grace_1`` (or after 1 s), ``naming_page`` (re-started at 0) and
``naming_fixed_bias`` (its biases at their grid values), ``naming_no_total_stuck`` (an LOE
estimated at 95 % or more still named an LOE: the design before
:data:`~swift_fdi.estimation.bank.TOTAL_LOSS_LOE`), ``detect_page`` (the detecting set's
stuck hypotheses re-started at 0, Page's CUSUM, every stuck one after 0.2 s at or below 0:
the design before :data:`~swift_fdi.estimation.bank.STUCK_GRACE_S`) and ``detect_grace_0.2``
(re-started 5 nats below 0 or after 0.2 s): see docs/estimator.md. The alarm is the
detecting set's in every variant, so detections, delays and alarms before the fault are the
same in all of them but the last two, which change the detecting set.
``kind_bias``: the share of the detected 2 degree biases (no targeted cell) named a bias.

Run: ``.venv/bin/python studies/estimator_kinds.py [--seeds 2] [--jobs 2]`` (6 minutes on
2 cores for four of its variants, ``--variants`` to choose). Prints a table, then, as its
last line, one JSON object.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math

from joblib import Parallel, delayed
import numpy as np
from swift_fdi.estimation.bank import EffectivenessEstimator
from swift_fdi.scorecard.protocol import Condition, FaultCell, FlightSpec
from swift_sim.flight import simulate

RATE_HZ = 50.0
SEED_BASE = 604000
AFTER_S = 5.0  # the scorecard's MAGNITUDE_AFTER_S
VARIANTS = {
    # the detecting set names the kind itself (the design before the naming set, but for its
    # LOE: the mixture of its grid values where that design took the vertex of a parabola)
    'detecting': {'identify': False},
    # the shipped design: a naming set (sizes estimated, re-started 5 nats below 0, or after
    # 0.2 s at or below 0)
    'naming': {},
    'naming_no_grace': {'restart_grace_s': math.inf},  # ... re-started at the floor only
    'naming_grace_1': {'restart_grace_s': 1.0},  # ... or after 1 s at or below 0
    'naming_page': {'cusum_floor_nats': 0.0},  # ... re-started at 0
    'naming_fixed_bias': {'bias_prior_std_rad': 0.0},  # ... its biases at their grid values
    'naming_no_total_stuck': {'total_loss_loe': math.inf},  # ... an LOE of 95 % named an LOE
    # the detecting set's stuck hypotheses re-started at 0 (Page's CUSUM; the design before
    # 2026-12-22, the naming set's stuck ones after 0.2 s at or below 0): the alarm moves
    'detect_page': {'free_floor': False, 'stuck_grace_s': None},
    # ... re-started as the naming set's (5 nats below 0), after 0.2 s at or below 0
    'detect_grace_0.2': {'stuck_grace_s': None},
}


def flights(seeds: int) -> list[FlightSpec]:
    """The study's flights, in a fixed order; flight ``i`` has seed ``SEED_BASE + i``."""
    conds = itertools.product(('none', 'light', 'moderate'), ('pilot',), (15.0, 17.0))
    levels = (0.2, 0.35, 0.5, 0.75, 0.9)
    cells = [FaultCell(s, 'loe', lv) for s in ('elevator', 'aileron') for lv in levels]
    cells += [FaultCell(s, k) for s in ('elevator', 'aileron') for k in ('stuck', 'bias')]
    out = []
    for c, cell, _ in itertools.product(list(conds), cells, range(seeds)):
        seed = SEED_BASE + len(out)
        rng = np.random.default_rng([seed, 7])
        t_f = round(float(rng.uniform(30.0, 70.0)), 2)
        sign = float(rng.choice([-1.0, 1.0]))
        out.append(FlightSpec(len(out), Condition(*c), cell, seed, t_f, sign, t_f + 12.0))
    return out


def _one(spec: FlightSpec, variants: tuple[str, ...]) -> dict:
    """Every variant on one flight: its first alarm after the fault, the kind and LOE it
    names 5 s later, and its alarms before the fault."""
    sc = spec.scenario()
    fl = simulate(sc)
    c, cell = spec.condition, spec.cell
    out = {'cell': [cell.surface, cell.kind, cell.level], 'ok': bool(fl.ok)}
    if not fl.ok:
        return out
    t = fl.t_s
    for name in variants:
        est = EffectivenessEstimator.for_flight(
            c.airspeed_mps, c.turbulence, sc.imu.noise_std, RATE_HZ, **VARIANTS[name]
        )
        g, _ = est.update(fl.command, fl.imu)
        a = est.assess(g, est.parameters, est.parameter_var)
        rise = np.flatnonzero(a.alarm & ~np.r_[False, a.alarm[:-1]])
        after = rise[t[rise] >= spec.fault_time_s - 1e-9]
        r = {'alarms_before': int((t[rise] < spec.fault_time_s - 1e-9).sum())}
        if len(after):
            k = min(int(after[0]) + round(AFTER_S * RATE_HZ), len(t) - 1)
            lead = est.hyps[int(a.leader[k])]
            r.update(
                delay_s=float(t[after[0]] - spec.fault_time_s),
                surface=lead.surface,
                kind=lead.kind,
                loe=float(a.loe[k]) if lead.kind == 'loe' else None,
            )
        out[name] = r
    return out


def summary(results: list[dict], name: str) -> dict:
    """One variant's figures over the flights that stayed in the envelope."""
    ok = [r for r in results if r['ok']]
    targeted = [r for r in ok if r['cell'][1] == 'stuck' or (r['cell'][2] or 0.0) >= 0.2 - 1e-9]
    found = [r for r in targeted if 'delay_s' in r[name]]
    right = [r for r in found if r[name]['kind'] == r['cell'][1]]
    err = [
        abs(r[name]['loe'] - r['cell'][2]) if r[name]['kind'] == 'loe' else 1.0
        for r in found
        if r['cell'][1] == 'loe'
    ]
    biased = [r for r in ok if r['cell'][1] == 'bias' and 'delay_s' in r[name]]
    delays = [r[name]['delay_s'] for r in ok if 'delay_s' in r[name]]
    confusions: dict[str, int] = {}
    for r in found:
        if r[name]['kind'] != r['cell'][1]:
            key = f'{r["cell"][0]} {r["cell"][1]} {r["cell"][2] or ""} -> {r[name]["kind"]}'
            confusions[key] = confusions.get(key, 0) + 1
    return {
        'flights': len(ok),
        'targeted_detected': f'{len(found)}/{len(targeted)}',
        'kind': len(right) / len(found) if found else None,
        # a bias is no targeted cell of the scorecard's, but is a kind it names
        'kind_bias': sum(r[name]['kind'] == 'bias' for r in biased) / len(biased)
        if biased
        else None,
        'magnitude_p95': float(np.quantile(err, 0.95)) if err else None,
        'magnitude_within_0_1': float(np.mean(np.array(err) <= 0.1)) if err else None,
        'delay_median_s': float(np.median(delays)) if delays else None,
        'alarms_before_fault': sum(r[name]['alarms_before'] for r in ok),
        'confusions': confusions,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', type=int, default=2, help='flights per condition and cell')
    parser.add_argument('--jobs', type=int, default=2)
    parser.add_argument('--variants', nargs='+', choices=list(VARIANTS), default=list(VARIANTS))
    args = parser.parse_args()
    variants = tuple(args.variants)
    specs = flights(args.seeds)
    results = Parallel(n_jobs=args.jobs, verbose=5)(delayed(_one)(s, variants) for s in specs)
    figures = {name: summary(results, name) for name in variants}
    print(
        'variant   | targeted found | kind right | LOE error p95 | within 0.1 | median delay | '
        'bias named a bias'
    )
    for name, f in figures.items():
        print(
            f'{name:9s} | {f["targeted_detected"]:>14s} | {f["kind"]:.3f} | '
            f'{f["magnitude_p95"]:.3f} | {f["magnitude_within_0_1"]:.3f} | '
            f'{f["delay_median_s"]:.2f} s | {f["alarms_before_fault"]} alarms before | '
            f'{f["kind_bias"]:.3f}'
        )
        for key, count in sorted(f['confusions'].items()):
            print(f'    {key}: {count}')
    print(json.dumps({'seeds': args.seeds, 'flights': len(specs), **figures}))


if __name__ == '__main__':
    main()
