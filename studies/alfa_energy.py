"""Can an ALFA engine failure be seen in the aircraft's energy? (issue 17, engines)

ALFA emulates an engine failure by setting the throttle output to idle, so the throttle the
logs record (``rc/out``, ``vfr_hud``) is the injection, not the aircraft: a monitor may not read
it. What the aircraft does without thrust is physics: its specific total energy
``E = h + V^2 / 2g`` (m) falls at about its glide sink rate, ``V / (L/D)``, 1.5-3 m/s for this
airframe. This study scores a one-sided CUSUM on the fall of ``E`` per ``--window-s`` window
(altitude and speed from ``vfr_hud``; the airspeed where its sensor is live, else the ground
speed), standardised by the median and MAD of the training flights' fault-free windows (after
the warm-up, before any onset), leave one flight out over the labelled flights, with two
thresholds per drift:

- ``white``: Siegmund's average-run-length approximation for white Gaussian windows, at a run
  length of one alarm per ``1 / --budget`` hours: what the threshold would be if healthy
  flight were that simple;
- ``budget``: a generalised Pareto tail (shape >= 0) fitted to the peaks of the training
  flights' fault-free CUSUM excursions, at the level whose fitted rate is ``--budget`` per
  hour (the rule of ``studies/alfa_budget_thresholds.py``).

Scored as ``swift-fdi alfa-eval`` scores the engine monitor (engine failures and fault-free
flights; an alarm before the onset or in a fault-free flight is wrong); the surface-failure
flights' alarms before their onset are counted as false alarms too. For each rule, the
training flights' own false alarms per fault-free hour (``train_fa_per_h``) say how far the
rule is from its budget.

Labelled: written after the headline's engine figures on these flights were known, and the
windows and drifts are a small grid that is reported whole, not chosen; nothing here is
shipped. Prints one line per configuration and flight, then, as its last line, one JSON
object (per configuration: ``engines_found``, ``engines``, ``mean_delay_s``,
``early_engine_alarms``, ``fault_free_alarm_flights``, ``surface_early_alarms``,
``train_fa_per_h``).

Run: ``.venv/bin/python studies/alfa_energy.py --path ../shared/data/alfa
[--plot docs/img/alfa_energy.png]`` (about 10 s).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math

from alfa_budget_thresholds import budget_threshold, excursion_peaks
import numpy as np
from swift_fdi.alfa.flights import flight_folders, load_flight
from swift_fdi.alfa.signals import WARMUP_S, is_unlabelled, zoh
from swift_fdi.core.residual import lindley

G_MPS2 = 9.80665
#: Standard normal CUSUM's correction of Siegmund's approximation (its overshoot).
SIEGMUND_OVERSHOOT = 1.166


def energy_rate(flight, window_s: float) -> tuple[np.ndarray, np.ndarray, str]:
    """Window ends (s since the first message), the specific total energy's change per
    window over its length (m/s), and which speed it used (``airspeed`` or ``groundspeed``)."""
    hud = flight.topics['/mavros/vfr_hud']
    t = hud.t_ns * 1e-9 - flight.start_s
    grid = np.arange(window_s, t[-1], window_s)
    airspeed = hud.columns['airspeed_mps']
    speed = 'airspeed' if np.ptp(airspeed) > 1.0 else 'groundspeed'  # a dead sensor reads 0
    v_mps = zoh(t, hud.columns[f'{speed}_mps'], grid)
    e_m = zoh(t, hud.columns['altitude_m'], grid) + v_mps**2 / (2.0 * G_MPS2)
    return grid, np.r_[np.nan, np.diff(e_m) / window_s], speed


def white_threshold(drift: float, run_length: float) -> float:
    """The CUSUM threshold whose average run length on white unit-variance Gaussian samples is
    ``run_length`` samples (Siegmund: ``(exp(2 k b) - 2 k b - 1) / 2 k^2``, ``b = h + 1.166``)."""
    lo, hi = 0.0, 200.0
    for _ in range(200):
        b = 0.5 * (lo + hi)
        arl = (math.exp(2 * drift * b) - 2 * drift * b - 1) / (2 * drift**2)
        lo, hi = (b, hi) if arl < run_length else (lo, b)
    return max(b - SIEGMUND_OVERSHOOT, 0.0)


def plot(flights, window_s: float, out: str) -> None:
    """Each engine failure's energy rate against the time from its onset, over the band the
    fault-free windows (after the warm-up, before any onset, every flight) span."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    healthy = []
    for f in flights:
        t, rate, _ = energy_rate(f, window_s)
        kind = next(iter(f.failures), 'none')
        onset = f.failures[kind] - f.start_s if f.failures else math.inf
        healthy.append(rate[(t >= WARMUP_S) & (t < onset)])
        if kind == 'engines':
            ax.plot(t - onset, rate, lw=1.2, label=f.name.split('_')[1][:16])
    healthy = np.concatenate(healthy)
    healthy = healthy[np.isfinite(healthy)]
    lo, hi = np.quantile(healthy, [0.001, 0.999])
    ax.axhspan(lo, hi, color='0.85', label='fault-free windows, 0.1-99.9 %')
    ax.axhline(healthy.min(), color='0.4', ls=':', lw=1, label='lowest fault-free window')
    ax.axvline(0.0, color='k', lw=1)
    ax.set(
        xlim=(-60, 25),
        xlabel='time from the engine failure (s)',
        ylabel=f'specific energy rate over {window_s:g} s (m/s)',
        title='ALFA engine failures: specific energy rate against the fault-free windows',
    )
    ax.legend(fontsize=7, ncol=2, loc='upper left')
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f'plot: {out}')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--path', required=True, help='the ALFA flights (CSV folders or bags)')
    parser.add_argument('--budget', type=float, default=0.1, help='false alarms per hour')
    parser.add_argument('--tail', type=float, default=0.2, help='fraction of peaks fitted')
    parser.add_argument('--window-s', type=float, nargs='+', default=[1.0, 2.0])
    parser.add_argument('--drift', type=float, nargs='+', default=[0.5, 1.0, 1.5])
    parser.add_argument('--plot', help='a PNG of the energy rates (first window) beside')
    args = parser.parse_args()

    flights = [load_flight(p) for p in flight_folders(args.path, alfa_only=True)]
    flights = [f for f in flights if not is_unlabelled(f.name)]
    summary = {}
    by_window = {}  # each flight's energy rate, once per window
    for window_s in args.window_s:
        by_window[window_s] = []
        for f in flights:
            t, rate, speed = energy_rate(f, window_s)
            kind = next(iter(f.failures), 'none')
            onset = f.failures[kind] - f.start_s if f.failures else None
            free = (t >= WARMUP_S) & (t < (math.inf if onset is None else onset))
            by_window[window_s].append((f.name, kind, onset, t, rate, free, speed))
    for window_s, drift in itertools.product(args.window_s, args.drift):
        data = by_window[window_s]
        rows = {'white': [], 'budget': []}
        train_fa = {'white': [], 'budget': []}
        for i, (name, kind, onset, t, _, _, speed) in enumerate(data):
            train = [d for j, d in enumerate(data) if j != i]
            pooled = np.concatenate([d[4][d[5]] for d in train])
            pooled = pooled[np.isfinite(pooled)]
            mid = float(np.median(pooled))
            scale = 1.4826 * float(np.median(np.abs(pooled - mid)))

            def score(d, mid=mid, scale=scale, drift=drift):
                z = -(d[4] - mid) / scale  # the fall of energy, in healthy spreads
                z[d[3] < WARMUP_S] = np.nan
                return lindley(z - drift)  # one-sided: a fall of the energy, not a rise

            hours = sum(d[5].sum() for d in train) * window_s / 3600.0
            healthy = [score(d)[d[5]] for d in train]  # the training flights' fault-free CUSUM
            peaks = np.concatenate([excursion_peaks(c, 1) for c in healthy])
            thresholds = {
                'white': white_threshold(drift, 3600.0 / (window_s * args.budget)),
                'budget': budget_threshold(peaks, hours, args.budget, args.tail, channels=1),
            }
            s = score(data[i])
            for rule, h in thresholds.items():
                if h is None:
                    continue
                train_fa[rule].append(sum(len(excursion_peaks(c - h, 1)) for c in healthy) / hours)
                k = np.flatnonzero(s > h)
                first = float(t[k[0]]) if len(k) else None
                rows[rule].append((name, kind, onset, first))
                if first is None:
                    when = 'none'
                elif onset is None:
                    when = f'at {first:.1f} s (fault-free flight)'
                else:
                    when = f'{first - onset:+.1f} s from the onset'
                print(
                    f'window {window_s:g} s, drift {drift:g}, {rule}: {name}: {kind}, '
                    f'{speed}, threshold {h:.1f}, first alarm {when}',
                    flush=True,
                )
        for rule, rs in rows.items():
            engines = [r for r in rs if r[1] == 'engines']
            found = [r for r in engines if r[3] is not None and r[3] >= r[2]]
            delays = [r[3] - r[2] for r in found]
            summary[f'window {window_s:g} s, drift {drift:g}, {rule}'] = {
                'engines_found': len(found),
                'engines': len(engines),
                'mean_delay_s': round(float(np.mean(delays)), 2) if delays else None,
                'early_engine_alarms': sum(1 for r in engines if r[3] is not None and r[3] < r[2]),
                'fault_free_alarm_flights': sum(
                    1 for r in rs if r[1] == 'none' and r[3] is not None
                ),
                'surface_early_alarms': sum(
                    1
                    for r in rs
                    if r[1] not in ('none', 'engines') and r[3] is not None and r[3] < r[2]
                ),
                'train_fa_per_h': round(float(np.median(train_fa[rule])), 2),
            }
    for key, row in summary.items():
        print(key, row)
    if args.plot:
        plot(flights, args.window_s[0], args.plot)
    print(json.dumps(summary))


if __name__ == '__main__':
    main()
