"""False alarms on the standard scorecard run's nominal flights, one turbulence level at a time.

The standard run (``make scorecard``) takes long on two cores; a change that only touches a
monitor's false alarms can be scored on the same nominal flights alone: this flies the
standard protocol's nominal flights of the given turbulence levels (the same scoring seeds,
flight for flight) and scores them as the campaign does (``score_flight``: the nodes' rules,
the latch off, every confirmation an alarm). Scoring only: nothing here chooses anything.

Prints the false alarms per monitor and condition, then, as its last line, one JSON object.

Run: ``.venv/bin/python studies/scorecard_false_alarms.py [--turbulence moderate] [--jobs 2]``
(about 7 minutes for the 140 flights in moderate turbulence).
"""

from __future__ import annotations

import argparse
from collections import defaultdict
import json

from joblib import Parallel, delayed
from swift_fdi.core.posterior import SHIPPED_MODEL_DIR
from swift_fdi.scorecard.campaign import MONITORS, score_flight
from swift_fdi.scorecard.protocol import TURBULENCE_LEVELS, Protocol


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--turbulence', nargs='+', default=['moderate'], choices=TURBULENCE_LEVELS)
    parser.add_argument('--jobs', type=int, default=2)
    args = parser.parse_args()
    protocol = Protocol()
    specs = [
        s
        for s in protocol.flights()
        if s.cell is None and s.condition.turbulence in args.turbulence
    ]
    print(f'{len(specs)} nominal flights, seeds {specs[0].seed}-{specs[-1].seed}', flush=True)
    results = Parallel(n_jobs=args.jobs, verbose=5)(
        delayed(score_flight)(s, str(SHIPPED_MODEL_DIR), protocol.cells()) for s in specs
    )
    rows: dict[str, dict] = defaultdict(lambda: {'flights': 0, 'left': 0, 'hours': 0.0})
    for s, r in zip(specs, results, strict=True):
        c = s.condition
        row = rows[f'{c.turbulence} {c.excitation} {c.airspeed_mps:g} m/s']
        if r['status'] != 'ok':
            row['left'] += 1
            continue
        row['flights'] += 1
        row['hours'] += r['flight_s'] / 3600.0
        for mon in MONITORS:
            row[mon] = row.get(mon, 0) + r['monitors'][mon]['alarms_before_fault']
    total = {'flights': 0, 'left': 0, 'hours': 0.0}
    for name, row in rows.items():
        row['hours'] = round(row['hours'], 2)
        print(name, json.dumps(row))
        for k, v in row.items():
            total[k] = total.get(k, 0) + v
    total['hours'] = round(total['hours'], 2)
    print(json.dumps({'conditions': rows, 'total': total}))


if __name__ == '__main__':
    main()
