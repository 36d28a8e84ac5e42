"""FDI speed: training, cross-validation, the online monitor stack, and the reproduction.

Prints a few readable lines, then, as its last line, one JSON object:

* ``train_s``, ``cv10_s``: fitting the untuned SVM (with its Platt sigmoid) and its 10-fold CV
  loss on one 180 s paper flight at 21 Hz (80% of 3,780 samples), for the aileron 15% flight
  (the hard, non-separable case) and, as ``*_elevator``, the elevator 50% flight;
* ``stack_us_per_sample``: the online path for one new IMU sample: causal moving mean, then
  the elevator and aileron detectors and the isolator through their
  :class:`~swift_fdi.core.posterior.FastPosterior` (median over ``--samples``);
* ``naive_us_per_sample``: the same filter and the same three fitted models through
  scikit-learn's ``predict_proba`` one sample at a time, measured in the same run;
* ``speedup_vs_naive`` (target >= 10) and ``max_posterior_diff`` between the two paths
  (must be < 1e-9);
* ``estimator_us_per_sample`` (p99 ``estimator_p99_us``): the effectiveness estimator's
  monitor for one (demand, IMU) pair, as its node runs it; ``monitor_us_per_sample``: the
  whole online stack, the SVM path plus the estimator (target <= 200);
  ``estimator_detecting_only_us_per_sample`` and ``naming_set_cost_ratio``: the same monitor
  without its naming set (``identify=False``), measured in the same run, and the ratio;
* ``reproduce_s``: wall time of ``swift-fdi reproduce`` (full, 30 BO evaluations per tuned
  case, the flight-level evaluation included; target <= 300 on 2 cores); skipped with
  ``--no-reproduce``.

Run: ``.venv/bin/python bench/fdi_speed.py [--samples 3000] [--no-reproduce]``.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time

import numpy as np


def _timed(fn) -> tuple[float, object]:
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--samples', type=int, default=3000)
    parser.add_argument('--no-reproduce', action='store_true')
    args = parser.parse_args()

    from swift_fdi.core.stream_filter import CausalMovingMean
    from swift_fdi.learn.features import concatenate, flight_dataset
    from swift_fdi.learn.svm import SVMClassifier, kfold_loss
    from swift_fdi.paper.reproduce import PAPER_WINDOW
    from swift_fdi.paper.scenarios import paper_flight_scenario
    from swift_sim.flight import simulate

    flights = {
        'elevator': simulate(paper_flight_scenario('elevator', 0.5)),
        'aileron': simulate(paper_flight_scenario('aileron', 0.15)),
    }
    data = {k: flight_dataset(f) for k, f in flights.items()}
    rng = np.random.default_rng(0)
    figures: dict[str, float] = {}
    models = {}
    for name, d in data.items():
        train = d.subset(np.sort(rng.permutation(len(d))[: int(0.8 * len(d))]))
        t_fit, models[name] = _timed(lambda t=train: SVMClassifier().fit(t.X, t.y))
        t_cv, _ = _timed(lambda t=train: kfold_loss(t.X, t.y, 1.0, 1.0, n_jobs=1))
        suffix = '' if name == 'aileron' else '_elevator'
        figures[f'train_s{suffix}'] = t_fit
        figures[f'cv10_s{suffix}'] = t_cv
        print(
            f'{name} flight: {len(train)} training samples, fit {t_fit:.2f} s, '
            f'10-fold CV {t_cv:.2f} s, {models[name].n_support_} support vectors'
        )
    faulty = [flight_dataset(f, segment='faulty') for f in flights.values()]
    iso = concatenate(
        [
            faulty[0].relabelled(np.zeros(len(faulty[0]), int)),
            faulty[1].relabelled(np.ones(len(faulty[1]), int)),
        ]
    )
    models['isolator'] = SVMClassifier().fit(iso.X, iso.y)

    stream = flights['aileron'].imu[: args.samples]
    fast = [m.fast_posterior() for m in models.values()]
    fast[0].p1(stream[0])  # compile once, outside the timing

    def run_fast() -> tuple[np.ndarray, np.ndarray]:
        f = CausalMovingMean(PAPER_WINDOW)
        times, out = np.empty(len(stream)), np.empty((len(stream), 3))
        for i, x in enumerate(stream):
            t = time.perf_counter()
            z = f.update(x)
            out[i] = [m.p1(z) for m in fast]
            times[i] = time.perf_counter() - t
        return times, out

    def run_naive() -> tuple[np.ndarray, np.ndarray]:
        f = CausalMovingMean(PAPER_WINDOW)
        times, out = np.empty(len(stream)), np.empty((len(stream), 3))
        for i, x in enumerate(stream):
            t = time.perf_counter()
            z = f.update(x)[None, :]
            out[i] = [m.predict_proba(z)[0, 1] for m in models.values()]
            times[i] = time.perf_counter() - t
        return times, out

    fast_t, fast_p = run_fast()
    naive_t, naive_p = run_naive()
    figures['stack_us_per_sample'] = float(np.median(fast_t) * 1e6)
    figures['naive_us_per_sample'] = float(np.median(naive_t) * 1e6)
    figures['speedup_vs_naive'] = figures['naive_us_per_sample'] / figures['stack_us_per_sample']
    figures['max_posterior_diff'] = float(np.max(np.abs(fast_p - naive_p)))
    figures['stack_p99_us'] = float(np.quantile(fast_t, 0.99) * 1e6)
    n_sv = sum(m.n_support_ for m in models.values())
    print(
        f'online stack ({n_sv} support vectors in 3 models, {len(stream)} samples): '
        f'{figures["stack_us_per_sample"]:.1f} us/sample (p99 {figures["stack_p99_us"]:.1f}), '
        f'scikit-learn per sample {figures["naive_us_per_sample"]:.1f} us, '
        f'x{figures["speedup_vs_naive"]:.1f}, max posterior diff '
        f'{figures["max_posterior_diff"]:.2e}'
    )

    # the effectiveness estimator (the bank of model filters), one (demand, IMU) pair at a
    # time as its node runs it, on a closed-loop flight in light turbulence
    from swift_fdi.estimation.bank import EffectivenessEstimator, hypotheses
    from swift_fdi.estimation.monitor import EstimatorMonitor
    from swift_fdi.scorecard.protocol import Condition, FlightSpec

    spec = FlightSpec(0, Condition('light', 'pilot', 15.0), None, 603000, 60.0, 1.0, 120.0)
    fl = simulate(spec.scenario())
    noise = spec.scenario().imu.noise_std
    n = min(args.samples, len(fl.t_s))

    def estimator_times(identify: bool) -> np.ndarray:
        est = EffectivenessEstimator.for_flight(15.0, 'light', noise, 50.0, identify=identify)
        mon = EstimatorMonitor(est)
        mon.update(fl.t_s[0], fl.command[0], fl.imu[0])  # compile/load once, untimed
        times = np.empty(n - 1)
        for i in range(1, n):
            t = time.perf_counter()
            mon.update(fl.t_s[i], fl.command[i], fl.imu[i])
            times[i - 1] = time.perf_counter() - t
        return times

    # the baseline in the same run: the detecting set alone (no naming set)
    est_t, alone_t = estimator_times(True), estimator_times(False)
    figures['estimator_us_per_sample'] = float(np.median(est_t) * 1e6)
    figures['estimator_p99_us'] = float(np.quantile(est_t, 0.99) * 1e6)
    figures['estimator_detecting_only_us_per_sample'] = float(np.median(alone_t) * 1e6)
    figures['naming_set_cost_ratio'] = (
        figures['estimator_us_per_sample'] / figures['estimator_detecting_only_us_per_sample']
    )
    figures['monitor_us_per_sample'] = (
        figures['stack_us_per_sample'] + figures['estimator_us_per_sample']
    )
    print(
        f'effectiveness estimator ({len(hypotheses())} detecting and as many naming '
        f'hypotheses, {n - 1} samples): '
        f'{figures["estimator_us_per_sample"]:.1f} us/sample (p99 '
        f'{figures["estimator_p99_us"]:.1f}); the detecting set alone '
        f'{figures["estimator_detecting_only_us_per_sample"]:.1f} us/sample '
        f'(x{figures["naming_set_cost_ratio"]:.2f} with the naming set); whole online stack '
        f'{figures["monitor_us_per_sample"]:.1f} us/sample (target <= 200)'
    )

    if not args.no_reproduce:
        swift_fdi = Path(sys.executable).parent / 'swift-fdi'
        with tempfile.TemporaryDirectory() as tmp:
            t_rep, r = _timed(
                lambda: subprocess.run(
                    [str(swift_fdi), 'reproduce', '--out', tmp],
                    capture_output=True,
                    text=True,
                    env={**os.environ, 'TQDM_DISABLE': '1'},
                )
            )
        if r.returncode != 0:
            raise SystemExit(f'swift-fdi reproduce failed: {r.stderr[-500:]}')
        figures['reproduce_s'] = t_rep
        print(f'swift-fdi reproduce (full): {t_rep:.0f} s on {os.cpu_count()} cores')
    print(
        json.dumps(
            {k: v if k == 'max_posterior_diff' else round(v, 6) for k, v in figures.items()}
        )
    )


if __name__ == '__main__':
    main()
