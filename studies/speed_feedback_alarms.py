"""Which flights leave the envelope, and which raise false alarms, under each speed feedback?

Flies the same nominal flights (15 m/s, moderate turbulence, with and without the pilot's
inputs: where the inertial law's gust stalls are) under the LQR on the inertial speed and on
a pitot's airspeed (``swift_sim.feedback.SPEED_FEEDBACK``), scores each as the scorecard does
(``score_flight``: the nodes' rules, every confirmation an alarm) and prints, per flight where
the two differ in status or in alarms (the paper's monitors left out: they differ in every
flight), its seed and both outcomes: whether the false alarms
the airspeed law adds come from flights the inertial law did not keep in the air. Development
seeds (from :data:`SEED_BASE`, none of them reserved for training or calibration, all below
the scoring seeds); scoring only: nothing here chooses anything.

Prints one line per such flight, then, as its last line, one JSON object: per feedback the
flights flown, those that left the envelope, the hours scored, and per monitor (and the
oracle's worst test at the scorecard's budget) the false alarms, in all flights and in the
flights both laws kept in the air.

Run: ``.venv/bin/python studies/speed_feedback_alarms.py [--flights 40] [--jobs 2]`` (about 6
minutes for 40 flights a condition on 2 cores).
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from dataclasses import replace
import json

#: The first seed; flight ``i`` of a feedback has seed ``SEED_BASE + i`` (both feedbacks
#: fly the same seeds).
SEED_BASE = 620_000
CONDITIONS = (('moderate', 'none', 15.0), ('moderate', 'pilot', 15.0))
DURATION_S = 180.0
#: The paper's monitors on the raw IMU: hundreds of alarms a flight in moderate turbulence,
#: left out of the per-flight lines (not of the JSON).
PAPER = ('elevator_svm', 'aileron_svm', 'isolator')


def main() -> None:
    from joblib import Parallel, delayed
    from swift_fdi.core.budget import FA_BUDGET_PER_HOUR
    from swift_fdi.core.posterior import SHIPPED_MODEL_DIR
    from swift_fdi.scorecard.campaign import MONITORS, ORACLE_BUDGETS, score_flight
    from swift_fdi.scorecard.protocol import (
        SCORING_SEED_MIN,
        STANDARD,
        Condition,
        FlightSpec,
        reserved_seeds,
    )
    from swift_sim.feedback import SPEED_FEEDBACK

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--flights', type=int, default=40, help='flights per condition')
    parser.add_argument('--jobs', type=int, default=2)
    args = parser.parse_args()
    if args.flights < 1 or args.jobs < 1:
        parser.error('--flights and --jobs must be at least 1')
    base = [
        FlightSpec(i, Condition(*cond), None, SEED_BASE + i, DURATION_S, 1.0, DURATION_S)
        for i, cond in enumerate(c for c in CONDITIONS for _ in range(args.flights))
    ]
    seeds = {s.seed for s in base}
    if seeds & reserved_seeds() or max(seeds) >= SCORING_SEED_MIN:
        parser.error('the seeds meet training, calibration or scoring seeds')
    specs = [replace(s, speed_feedback=sp) for sp in SPEED_FEEDBACK for s in base]
    cells = STANDARD.cells()
    print(f'{len(base)} flights a feedback, seeds {min(seeds)}-{max(seeds)}', flush=True)
    results = Parallel(n_jobs=args.jobs, verbose=5)(
        delayed(score_flight)(s, str(SHIPPED_MODEL_DIR), cells) for s in specs
    )
    oracle_at = ORACLE_BUDGETS.index(FA_BUDGET_PER_HOUR)

    def alarms(r: dict) -> dict[str, int]:
        if r['status'] != 'ok':
            return {}
        out = {m: r['monitors'][m]['alarms_before_fault'] for m in MONITORS}
        tests = [c[oracle_at] for name, c in r['oracle'].items() if name != 'lost_at_s']
        out['oracle_worst_test'] = max(tests, default=0)
        return out

    by = {sp: results[i * len(base) : (i + 1) * len(base)] for i, sp in enumerate(SPEED_FEEDBACK)}
    both_ok = [all(by[sp][k]['status'] == 'ok' for sp in by) for k in range(len(base))]
    summary: dict = {}
    for sp, rs in by.items():
        total: dict = defaultdict(int)
        kept: dict = defaultdict(int)
        for k, r in enumerate(rs):
            for m, n in alarms(r).items():
                total[m] += n
                kept[m] += n if both_ok[k] else 0
        summary[sp] = {
            'flights': len(rs),
            'left_envelope': sum(r['status'] != 'ok' for r in rs),
            'hours': round(sum(r.get('flight_s', 0.0) for r in rs) / 3600.0, 2),
            'false_alarms': dict(total),
            'false_alarms_in_flights_both_kept': dict(kept),
        }
    for k, s in enumerate(base):
        outcome = {sp: (by[sp][k]['status'], alarms(by[sp][k])) for sp in by}
        shown = {
            sp: (st, {m: n for m, n in al.items() if m not in PAPER})
            for sp, (st, al) in outcome.items()
        }
        if len({json.dumps(v) for v in shown.values()}) > 1:
            c = s.condition
            print(
                f'seed {s.seed} ({c.excitation}): '
                + '; '.join(
                    f'{sp}: {st}' + ''.join(f', {m} {n}' for m, n in al.items() if n)
                    for sp, (st, al) in shown.items()
                ),
                flush=True,
            )
    print(json.dumps(summary))


if __name__ == '__main__':
    main()
