"""Scorecard speed: the standard campaign on this machine, and Dask against joblib.

Prints a few readable lines, then, as its last line, one JSON object:

* ``campaign_s``: wall time of the standard campaign (``swift-fdi scorecard``'s protocol,
  ``--workers`` joblib processes, 2 by default), flying and scoring included (target <= 900);
* ``flights``, ``flight_s_per_s``: its flights, and flight-seconds flown, monitored and
  tested by the oracle per wall second;
* ``monitor_flight_s_per_s``: the monitor pass alone (``run_offline``, the nodes' classes, all
  five monitors, the effectiveness estimator with each flight's condition) on 20 of the
  campaign's flights, flight-seconds per second of one core;
* ``joblib_s``, ``dask_s``, ``dask_vs_joblib``: the quick campaign with joblib (2 workers)
  and on a Dask LocalCluster of 2 worker processes, in the same run; the ratio is
  joblib_s / dask_s (target >= 0.8; below 1 means Dask is slower);
* ``dask_equal``: whether both engines gave the same flight scores.

Run: ``.venv/bin/python bench/scorecard_speed.py [--workers 2] [--skip-standard]``.
"""

from __future__ import annotations

import argparse
import json
import time

from swift_fdi.scorecard.campaign import _models, check_models, run_campaign
from swift_fdi.scorecard.protocol import QUICK, STANDARD


def _timed(protocol, **kw) -> tuple[float, list[dict]]:
    start = time.perf_counter()
    results = run_campaign(protocol, **kw)
    return time.perf_counter() - start, results


def _monitor_pass(n: int = 20) -> float:
    """Flight-seconds per second of the monitor pass alone, on ``n`` campaign flights."""
    from swift_fdi.core.posterior import SHIPPED_MODEL_DIR
    from swift_fdi.estimation.bank import EffectivenessEstimator
    from swift_fdi.offline.pipeline import run_offline
    from swift_sim.flight import simulate

    detectors, isolator, params = _models(check_models(SHIPPED_MODEL_DIR, 50.0))
    specs = [s for s in STANDARD.flights()[:: len(STANDARD.flights()) // n]][:n]
    flown = [(s, simulate(s.scenario())) for s in specs]
    flown = [(s, f) for s, f in flown if f.ok]
    flights = [f for _, f in flown]
    estimators = [
        EffectivenessEstimator.for_flight(
            s.condition.airspeed_mps, s.condition.turbulence, f.scenario.imu.noise_std, 50.0
        )
        for s, f in flown
    ]
    start = time.perf_counter()
    for f, est in zip(flights, estimators, strict=True):
        run_offline(
            f.t_s,
            f.imu,
            detectors,
            isolator,
            demand=(f.t_s, f.command),
            response_params=params,
            estimator=est,
        )
    took = time.perf_counter() - start
    return sum(f.t_s[-1] + 0.02 for f in flights) / took


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--workers', type=int, default=2)
    ap.add_argument('--skip-standard', action='store_true', help='only the Dask comparison')
    args = ap.parse_args()
    figures: dict = {'monitor_flight_s_per_s': round(_monitor_pass(), 1)}
    # warm-up: numba's cached kernels and the models load once in this process
    run_campaign(
        QUICK.with_(nominal_hours=0.05, kinds=('loe',), loe_levels=(0.5,)), progress=False
    )
    joblib_s, by_joblib = _timed(QUICK, workers=args.workers, progress=False)
    dask_s, by_dask = _timed(QUICK, workers=args.workers, dask='local', progress=False)
    figures.update(
        joblib_s=round(joblib_s, 2),
        dask_s=round(dask_s, 2),
        dask_vs_joblib=round(joblib_s / dask_s, 3),
        dask_equal=by_dask == by_joblib,
    )
    print(
        f'quick campaign ({len(by_joblib)} flights): joblib {joblib_s:.1f} s, Dask {dask_s:.1f} s'
    )
    if not args.skip_standard:
        campaign_s, results = _timed(STANDARD, workers=args.workers)
        flight_s = sum(r.get('flight_s', 0.0) for r in results)
        figures.update(
            campaign_s=round(campaign_s, 1),
            flights=len(results),
            flight_s_per_s=round(flight_s / campaign_s, 1),
        )
        print(f'standard campaign: {len(results)} flights in {campaign_s:.0f} s')
    print(json.dumps(figures))


if __name__ == '__main__':
    main()
