"""Reduce a campaign's flight scores to ``scorecard.json`` (keys in docs/scorecard.md)."""

from __future__ import annotations

from collections import Counter, defaultdict
import math

import numpy as np
from scipy import stats
from swift_sim.scenario import OUTPUT_RATE_HZ

from swift_fdi.estimation.model_filter import threshold_for
from swift_fdi.scorecard.campaign import (
    ESTIMATOR,
    MONITORS,
    ORACLE,
    ORACLE_BUDGETS,
    RESPONSE_SCALES,
    SVM_THRESHOLDS,
)
from swift_fdi.scorecard.protocol import TARGETS, Condition, FaultCell, Protocol

HOUR_S = 3600.0


def poisson_upper95(count: int, hours: float) -> float:
    """One-sided 95 % upper bound of a Poisson rate (per hour) from ``count`` in ``hours``."""
    return float(stats.chi2.ppf(0.95, 2 * (count + 1)) / 2.0 / hours)


def _q(values: list[float], q: float) -> float | None:
    return float(np.quantile(values, q)) if values else None


def _cond_key(c: Condition) -> tuple:
    return (c.turbulence, c.excitation, c.airspeed_mps)


def _ratio(a: float | None, b: float | None) -> float | None:
    if a is None or b is None:
        return None
    return a / b if b > 0 else None


def scorecard(protocol: Protocol, results: list[dict]) -> dict:
    """The scorecard of a campaign: protocol, fault rows, nominal rows, calibration."""
    specs = protocol.flights()
    oracle_index = ORACLE_BUDGETS.index(protocol.fa_budget_per_hour)
    left = Counter(r['status'] for r in results if r['status'] != 'ok')
    groups: dict[tuple, list] = defaultdict(list)
    nominal: dict[tuple, list] = defaultdict(list)
    left_by_cell: Counter = Counter()
    for spec, r in zip(specs, results, strict=True):
        key = _cond_key(spec.condition)
        if r['status'] != 'ok':
            left_by_cell[(key, spec.cell.name if spec.cell else 'nominal')] += 1
            continue
        if spec.cell is None:
            nominal[key].append(r)
        else:
            groups[(key, spec.cell)].append((spec, r))

    rows = []
    every = [(_cond_key(c), cell) for c in protocol.conditions() for cell in protocol.cells()]
    for key, cell in sorted(every, key=lambda kc: (kc[0], kc[1].name)):
        # a cell whose every flight left the envelope keeps its row (flights 0): its absence
        # from the figures is a finding, not a gap in the table
        flights = groups.get((key, cell), [])
        n = len(flights)
        o_delays = [r['oracle']['delays'][oracle_index] for _, r in flights]
        o_hit = [d for d in o_delays if d is not None]
        for mon in MONITORS:
            delays = [r['monitors'][mon]['delay_s'] for _, r in flights]
            named = [r['monitors'][mon]['named'] for _, r in flights]
            hit = [d for d in delays if d is not None]
            right = [
                n == cell.surface for d, n in zip(delays, named, strict=True) if d is not None
            ]
            kinds = [r['monitors'][mon].get('kind') for _, r in flights]
            kind_ok = [k == cell.kind for d, k in zip(delays, kinds, strict=True) if d is not None]
            loe = [r['monitors'][mon].get('loe') for _, r in flights]
            loe_err = [
                1.0 if v is None else abs(v - cell.level)  # no LOE named: as wrong as can be
                for d, v in zip(delays, loe, strict=True)
                if d is not None and cell.kind == 'loe'
            ]
            names_kind = any(k is not None for k in kinds) or mon == ESTIMATOR
            rows.append(
                {
                    'monitor': mon,
                    'turbulence': key[0],
                    'excitation': key[1],
                    'airspeed_mps': key[2],
                    'surface': cell.surface,
                    'kind': cell.kind,
                    'level': cell.level,
                    'flights': n,
                    'left_envelope': left_by_cell[(key, cell.name)],
                    'detection_rate': len(hit) / n if n else None,
                    'delay_median_s': _q(hit, 0.5),
                    'delay_p95_s': _q(hit, 0.95),
                    'oracle_detection_rate': len(o_hit) / n if n else None,
                    'oracle_delay_median_s': _q(o_hit, 0.5),
                    'oracle_delay_p95_s': _q(o_hit, 0.95),
                    'delay_vs_oracle': _ratio(_q(hit, 0.5), _q(o_hit, 0.5)),
                    'isolation_accuracy': float(np.mean(right)) if right else None,
                    # only the estimator names the kind and estimates the LOE (else None)
                    'kind_accuracy': float(np.mean(kind_ok)) if names_kind and kind_ok else None,
                    'magnitude_error_p95': _q(loe_err, 0.95) if names_kind else None,
                    'targeted': cell.targeted and key[1] == 'pilot',
                }
            )
    for row in rows:
        row['misses'] = misses(row)

    nominal_rows = []
    # 'all' is the passive conditions' (the budget's hours); the active ones have rows of
    # their own, and the comparison below
    passive = [r for k, v in nominal.items() if k[1] != 'active' for r in v]
    for scope, lists in [('all', passive)] + [(key, v) for key, v in sorted(nominal.items())]:
        hours = sum(r['flight_s'] for r in lists) / HOUR_S
        if not hours:
            continue
        cond = (
            {'turbulence': 'all', 'excitation': 'all', 'airspeed_mps': None}
            if scope == 'all'
            else {'turbulence': scope[0], 'excitation': scope[1], 'airspeed_mps': scope[2]}
        )
        for mon in MONITORS:
            per = [r['monitors'][mon]['alarms_before_fault'] for r in lists]
            row = _nominal_row(mon, cond, sum(per), hours)
            # whether the alarms are spread or come from a few flights
            row['flights_with_alarms'] = sum(n > 0 for n in per)
            row['most_alarms_in_a_flight'] = max(per, default=0)
            nominal_rows.append(row)
        per_hyp = defaultdict(int)
        for r in lists:
            for name, counts in r['oracle'].items():
                if name != 'lost_at_s':
                    per_hyp[name] += counts[oracle_index]
        worst = max(per_hyp, key=per_hyp.get) if per_hyp else ''
        row = _nominal_row(ORACLE, cond, per_hyp.get(worst, 0), hours)
        row['worst_hypothesis'] = worst
        row['mean_fa_per_hour'] = sum(per_hyp.values()) / max(1, len(per_hyp)) / hours
        nominal_rows.append(row)

    return {
        'protocol': {
            **protocol.to_dict(),
            'flights': len(results),
            'left_envelope': dict(left),
            'left_envelope_total': sum(left.values()),
            # flights in which the oracle's no-fault filter lost the aircraft (nominal: a
            # model failure; faulty: after the fault, when its hypothesis no longer holds)
            'oracle_lost_nominal': sum(
                1
                for s, r in zip(specs, results, strict=True)
                if r['status'] == 'ok' and s.cell is None and r['oracle']['lost_at_s'] is not None
            ),
            'oracle_lost_faulty': sum(
                1
                for s, r in zip(specs, results, strict=True)
                if r['status'] == 'ok'
                and s.cell is not None
                and r['oracle']['lost_at_s'] is not None
            ),
            'oracle_threshold_nats': threshold_for(protocol.fa_budget_per_hour, OUTPUT_RATE_HZ),
        },
        'rows': rows,
        'nominal': nominal_rows,
        'calibration': calibration(
            [r for s, r in zip(specs, results, strict=True) if s.condition.excitation != 'active']
        ),
        'curves': curves(protocol, specs, results),
        'active': active_comparison(protocol, specs, results, rows),
    }


#: The flight costs the active comparison reports (campaign.flight_cost).
COSTS = (
    'pitch_rms_rad',
    'roll_rms_rad',
    'altitude_rms_m',
    'cross_track_rms_m',
    'elevator_rate_rms_radps',
    'aileron_rate_rms_radps',
)


def active_comparison(protocol: Protocol, specs, results: list[dict], rows: list[dict]) -> list:
    """Per turbulence level and airspeed, the active mode against the pilot's inputs alone on
    the same seeds: each monitor's and the oracle's detection and median delay per fault cell
    (from the rows), and what the multisine costs on the nominal flights (the median over
    flight pairs of each cost, pilot and active, and of their ratio). Empty without
    ``active``."""
    if 'active' not in protocol.excitation:
        return []
    ok = {
        (s.seed, s.condition.excitation): (s, r)
        for s, r in zip(specs, results, strict=True)
        if r['status'] == 'ok'
    }
    by_row = {
        (r['monitor'], r['turbulence'], r['excitation'], r['airspeed_mps'], r['surface'],
         r['kind'], r['level']): r
        for r in rows
    }  # fmt: skip
    out = []
    for t in protocol.turbulence:
        for v in protocol.airspeeds_mps:
            pairs = [
                (ok[(s.seed, 'pilot')][1], ok[(s.seed, 'active')][1])
                for s in specs
                if s.condition == Condition(t, 'pilot', v)
                and s.cell is None
                and (s.seed, 'pilot') in ok
                and (s.seed, 'active') in ok
            ]
            cost = {}
            for name in COSTS:
                a = np.array([p['cost'][name] for p, _ in pairs])
                b = np.array([q['cost'][name] for _, q in pairs])
                cost[name] = {
                    'pilot': _q(a.tolist(), 0.5),
                    'active': _q(b.tolist(), 0.5),
                    'ratio': _q((b / a).tolist(), 0.5) if len(a) and (a > 0).all() else None,
                }
            cells = []
            for cell in protocol.cells():
                entry = {'surface': cell.surface, 'kind': cell.kind, 'level': cell.level}
                for mon in (*MONITORS, ORACLE):
                    got = {}
                    for e in ('pilot', 'active'):
                        row = by_row.get(
                            (mon if mon != ORACLE else ESTIMATOR, t, e, v, cell.surface,
                             cell.kind, cell.level)
                        )  # fmt: skip
                        if row is None:
                            continue
                        pre = 'oracle_' if mon == ORACLE else ''
                        got[e] = {
                            'flights': row['flights'],
                            'detection_rate': row[f'{pre}detection_rate'],
                            'delay_median_s': row[f'{pre}delay_median_s'],
                            'delay_p95_s': row[f'{pre}delay_p95_s'],
                        }
                    entry[mon] = got
                cells.append(entry)
            out.append(
                {
                    'turbulence': t,
                    'airspeed_mps': v,
                    'nominal_pairs': len(pairs),
                    'cost': cost,
                    'cells': cells,
                }
            )
    return out


def _nominal_row(monitor: str, cond: dict, n: int, hours: float) -> dict:
    return {
        'monitor': monitor,
        **cond,
        'flight_hours': hours,
        'false_alarms': n,
        'fa_per_hour': n / hours,
        'fa_per_hour_upper95': poisson_upper95(n, hours),
    }


def misses(row: dict) -> list[str]:
    """Which targets a targeted row misses ([] for a row the targets do not cover, or one
    whose every flight left the envelope: nothing to score)."""
    if not row['targeted'] or not row['flights']:
        return []
    out = []
    od, d = row['oracle_delay_median_s'], row['delay_median_s']
    if row['oracle_detection_rate'] > 0 and (
        row['detection_rate'] < TARGETS['detection_vs_oracle'] * row['oracle_detection_rate']
    ):
        out.append('detection')
    if od is not None and (
        d is None or d > max(TARGETS['delay_s_floor'], TARGETS['delay_vs_oracle'] * od)
    ):
        out.append('delay')
    iso = row['isolation_accuracy']
    nothing_to_isolate = row['detection_rate'] == 0 and row['oracle_detection_rate'] == 0
    if not nothing_to_isolate and (iso is None or iso < TARGETS['isolation_accuracy']):
        out.append('isolation')
    if row.get('monitor') == ESTIMATOR and row['detection_rate']:
        if (row['kind_accuracy'] or 0.0) < TARGETS['kind_accuracy']:
            out.append('kind')
        m = row['magnitude_error_p95']
        if row['kind'] == 'loe' and not (m is not None and m <= TARGETS['magnitude_error']):
            out.append('magnitude')
    return out


def calibration(results: list[dict]) -> list[dict]:
    """Reliability curve and expected calibration error of each published posterior."""
    sums: dict[str, np.ndarray] = {}
    for r in results:
        for name, h in r.get('calibration', {}).items():
            sums[name] = sums.get(name, 0) + np.asarray(h)
    out = []
    for name, (n, sp, sl) in sums.items():
        total = n.sum()
        with np.errstate(invalid='ignore', divide='ignore'):
            mean_p, freq = sp / n, sl / n
        ece = float(np.nansum(n / total * np.abs(mean_p - freq))) if total else None
        out.append(
            {
                'monitor': name,
                'ece': ece,
                'samples': int(total),
                'bin_samples': n.astype(int).tolist(),
                'bin_mean_posterior': [None if math.isnan(v) else float(v) for v in mean_p],
                'bin_fault_frequency': [None if math.isnan(v) else float(v) for v in freq],
            }
        )
    return out


def curves(protocol: Protocol, specs, results: list[dict]) -> list[dict]:
    """Delay against false-alarm rate, swept over each detector's threshold and the oracle's
    budget, over the targeted fault flights of that detector's surface (an undetected flight
    counts as an infinite delay, so the median is None once half are missed)."""
    passive = [
        (s, r) for s, r in zip(specs, results, strict=True) if s.condition.excitation != 'active'
    ]
    specs, results = [s for s, _ in passive], [r for _, r in passive]
    nominal_s = sum(
        r['flight_s']
        for s, r in zip(specs, results, strict=True)
        if r['status'] == 'ok' and s.cell is None
    )
    hours = nominal_s / HOUR_S
    out = []
    for surface in protocol.surfaces:
        faults = [
            (s, r)
            for s, r in zip(specs, results, strict=True)
            if r['status'] == 'ok'
            and s.cell is not None
            and s.cell.surface == surface
            and s.cell.targeted
            and s.condition.excitation == 'pilot'
        ]
        if not faults or not hours:
            continue
        nominal = [
            r
            for s, r in zip(specs, results, strict=True)
            if r['status'] == 'ok' and s.cell is None
        ]
        fault_results = [r for _, r in faults]
        swept = [
            (f'{surface}_svm', 'threshold', SVM_THRESHOLDS),
            (f'{surface}_residual_svm', 'threshold', SVM_THRESHOLDS),
        ]
        swept += [
            (mon, parameter, values)
            for mon, parameter, values in (
                ('control_response', 'threshold_scale', RESPONSE_SCALES),
                (ESTIMATOR, 'budget_per_hour', ORACLE_BUDGETS),
            )
            if all(mon in r.get('sweep', {}) for r in results if r['status'] == 'ok')
        ]
        for mon, parameter, values in swept:
            out.append(
                {
                    'monitor': mon,
                    'surface': surface,
                    'parameter': parameter,
                    'points': _sweep_points(mon, values, nominal, fault_results, hours),
                }
            )
        points = []
        for j, budget in enumerate(ORACLE_BUDGETS):
            fa = 0
            for s, r in zip(specs, results, strict=True):
                if r['status'] == 'ok' and s.cell is None:
                    fa = fa + max(
                        (v[j] for k, v in r['oracle'].items() if k.startswith(surface)),
                        default=0,
                    )
            delays = [r['oracle']['delays'][j] for _, r in faults]
            points.append(_point(budget, fa, hours, delays))
        out.append(
            {
                'monitor': ORACLE,
                'surface': surface,
                'parameter': 'budget_per_hour',
                'points': points,
            }
        )
    return out


def _sweep_points(mon: str, values, nominal: list, faults: list, hours: float) -> list[dict]:
    """One point per swept value of monitor ``mon``: its false alarms summed over the
    ``nominal`` flights' sweeps, its delays over the ``faults``' (each sweep entry is
    (alarms before the fault, delay))."""
    return [
        _point(
            value,
            sum(r['sweep'][mon][j][0] for r in nominal),
            hours,
            [r['sweep'][mon][j][1] for r in faults],
        )
        for j, value in enumerate(values)
    ]


def _point(param: float, fa: int, hours: float, delays: list) -> dict:
    d = np.array([np.inf if v is None else v for v in delays])
    med = float(np.median(d)) if len(d) else None
    return {
        'parameter': param,
        'false_alarms': fa,
        'fa_per_hour': fa / hours,
        'delay_median_s': med if med is not None and math.isfinite(med) else None,
        'detection_rate': float(np.isfinite(d).mean()) if len(d) else None,
    }


def condition_label(row: dict) -> str:
    return f'{row["turbulence"]}/{row["excitation"]}/{row["airspeed_mps"]:g}'


def cell_label(row: dict) -> str:
    return FaultCell(row['surface'], row['kind'], row['level']).name
