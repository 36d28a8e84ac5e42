"""Holes in the estimator's stream: samples that never came or came without their demand.

A loaded machine's transport drops best-effort samples; a demand may miss its IMU sample.
The estimator predicts its bank through such a hole (the Kalman time update alone) and then
lets the filters settle for ``HOLE_SETTLE`` times the hole's length before evidence counts
again (:mod:`swift_fdi.estimation.monitor`). This measures that choice on development flights
(seeds 600-611, below the scorecard's scoring range; never trained, calibrated or scored on):
per turbulence level and hole length, 40 holes at random places in each 120 s flight,

* false alarms on 12 nominal flights (the same flights without holes give the baseline);
* the detection delay of a 30 % aileron LOE at 30 s in light turbulence, with and without
  the holes.

``--settle 0 2`` compares settling factors (0: evidence from the first sample after a hole).
Prints a table and, as its last line, one JSON object.

Run: ``.venv/bin/python studies/estimator_holes.py [--jobs 2]`` (about 6 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import itertools
import json

from joblib import Parallel, delayed
import numpy as np
from swift_fdi.estimation import monitor as estimator_monitor
from swift_fdi.estimation.bank import EffectivenessEstimator
from swift_fdi.estimation.monitor import EstimatorMonitor
from swift_fdi.scorecard.protocol import Condition, FaultCell, FlightSpec
from swift_sim.flight import simulate
from swift_sim.imu import SMALL_UAV_NOISE_STD

SEEDS = tuple(range(600, 612))
DURATION_S = 120.0
FAULT_AT_S = 30.0
HOLES_PER_FLIGHT = 40
HOLE_SAMPLES = (0, 1, 5, 20)
TURBULENCE = ('light', 'moderate')


def holes(n: int, burst: int, seed: int) -> np.ndarray:
    """The rows kept: ``HOLES_PER_FLIGHT`` holes of ``burst`` samples after the first 4 s."""
    keep = np.ones(n, dtype=bool)
    if burst:
        rng = np.random.default_rng(seed)
        for s in rng.choice(np.arange(200, n - 20), HOLES_PER_FLIGHT, replace=False):
            keep[s : s + burst] = False
    return keep


def one_flight(turbulence: str, cell: FaultCell | None, seed: int, burst: int, settle: float):
    """(alarms, first alarm after the fault onset or None, holes' samples) of one flight."""
    estimator_monitor.HOLE_SETTLE = settle
    spec = FlightSpec(
        0, Condition(turbulence, 'pilot', 15.0), cell, seed, FAULT_AT_S, 1.0, DURATION_S
    )
    f = simulate(spec.scenario())
    keep = holes(len(f.t_s), burst, seed)
    est = EffectivenessEstimator.for_flight(15.0, turbulence, SMALL_UAV_NOISE_STD, 50.0)
    mon = EstimatorMonitor(est, latch=False)
    for _ in mon.run(f.t_s[keep], f.command[keep], f.imu[keep]):
        pass
    hit = mon.fault_detected_at_s
    return mon.alarms, None if hit is None else hit - FAULT_AT_S, int((~keep).sum())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--settle', type=float, nargs='+', default=[estimator_monitor.HOLE_SETTLE])
    args = ap.parse_args()
    jobs = [
        (turb, None, seed, burst, settle)
        for settle, turb, burst, seed in itertools.product(
            args.settle, TURBULENCE, HOLE_SAMPLES, SEEDS
        )
    ] + [
        ('light', FaultCell('aileron', 'loe', 0.3), seed, burst, settle)
        for settle, burst, seed in itertools.product(args.settle, (0, 5), SEEDS)
    ]
    out = Parallel(n_jobs=args.jobs, verbose=5)(delayed(one_flight)(*j) for j in jobs)
    rows = []
    print(f'{"settle":>6} {"turbulence":>10} {"hole":>4} {"FA":>3} {"FA flights":>10} delay_s')
    for settle, turb, burst in itertools.product(args.settle, TURBULENCE, HOLE_SAMPLES):
        got = [
            o
            for j, o in zip(jobs, out, strict=True)
            if j[1] is None and (j[0], j[3], j[4]) == (turb, burst, settle)
        ]
        fault = [
            o[1]
            for j, o in zip(jobs, out, strict=True)
            if j[1] is not None and (j[0], j[3], j[4]) == (turb, burst, settle)
        ]
        row = {
            'settle': settle,
            'turbulence': turb,
            'hole_samples': burst,
            'false_alarms': sum(o[0] for o in got),
            'false_alarm_flights': sum(o[0] > 0 for o in got),
            'flight_h': len(got) * DURATION_S / 3600.0,
            'delays_s': [None if d is None else round(d, 2) for d in fault],
        }
        rows.append(row)
        delays = ' '.join('-' if d is None else f'{d:.2f}' for d in row['delays_s'])
        print(
            f'{settle:>6g} {turb:>10} {burst:>4} {row["false_alarms"]:>3} '
            f'{row["false_alarm_flights"]:>10} {delays}'
        )
    print(json.dumps({'seeds': list(SEEDS), 'rows': rows}))


if __name__ == '__main__':
    main()
