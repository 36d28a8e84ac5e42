"""The SVM detectors on a stream that loses samples: a window of samples vs one of time.

A live graph on a loaded machine loses IMU samples between the simulator and the filter
(best-effort DDS): CI once saw the aileron SVM raise during a nominal doublet, 3 s before an
elevator fault. This flies SIL-like flights (the simulator node's default excitation: an
elevator 3-2-1-1 and, 10 s apart, an aileron doublet, each every 20 s; the small-UAV IMU noise;
the LQR loop), drops
samples at random (each alone, or in bursts of mean length 3), and runs the detectors'
own monitor (:class:`~swift_fdi.core.monitor.DetectorMonitor`: threshold, persistence, gap
rule; latch off, so every confirmation counts) three ways:

- ``count``: the mean of the last 25 samples that arrived, and a persistence of 25 samples
  that arrived (the filter and the monitor before this study);
- ``time_filter``: the mean of the samples of the last 25 periods at 50 Hz
  (:func:`~swift_fdi.offline.batch.stream_filter_batch`), the persistence still counted;
- ``time``: that mean, and the persistence held over 25 periods of the samples' stamps
  (:class:`~swift_fdi.core.hysteresis.Hysteresis` with ``period_s``);
- ``time_thin``: and no verdict on a sample whose window holds fewer than
  :data:`~swift_fdi.core.monitor.MIN_WINDOW_FILL` of its samples: what the nodes do now.

Development seeds only (600-629); nothing here is scored. Prints a table per loss pattern
and, as its last line, one JSON object.

Run: ``.venv/bin/python studies/sample_loss.py [--plot docs/img/sample_loss.png]`` (about 8
minutes).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from swift_control.lqr import design_controller
from swift_fdi.core.hysteresis import Hysteresis
from swift_fdi.core.monitor import MIN_WINDOW_FILL, PERSISTENCE, DetectorMonitor
from swift_fdi.core.posterior import SHIPPED_MODEL_DIR, load_posterior
from swift_fdi.core.stream_filter import MONITOR_RATE_HZ, MONITOR_WINDOW
from swift_fdi.learn.features import moving_mean
from swift_fdi.offline.batch import stream_filter_batch
from swift_sim.actuators import Fault
from swift_sim.batch import simulate_batch
from swift_sim.excitation import default_maneuvers
from swift_sim.imu import SMALL_UAV_NOISE_STD, ImuModel
from swift_sim.scenario import CRUISE_SPEED_MPS, Scenario

DURATION_S = 80.0
FAULT_AT_S = 40.0
SEEDS = range(600, 606)
LOSSES = (0.0, 0.1, 0.2, 0.3)
PATTERNS_PER_FLIGHT = 4
VARIANTS = ('count', 'time_filter', 'time', 'time_thin')


def count_window(t_s: np.ndarray, X: np.ndarray) -> np.ndarray:
    """The mean of the last MONITOR_WINDOW samples that arrived (no restarts: the losses
    here leave no gap of 0.5 s)."""
    return moving_mean(X, MONITOR_WINDOW, 'causal')


def time_window(t_s: np.ndarray, X: np.ndarray) -> np.ndarray:
    return stream_filter_batch(t_s, X)[0]


def lose(n: int, loss: float, bursty: bool, rng: np.random.Generator) -> np.ndarray:
    """Which of n samples arrive: a fraction ``loss`` lost, alone or in bursts (mean 3)."""
    if not bursty:
        return rng.random(n) >= loss
    keep = np.ones(n, dtype=bool)
    start = rng.random(n) < loss / 3.0
    for i in np.flatnonzero(start):
        keep[i : i + rng.geometric(1.0 / 3.0)] = False
    return keep


def onsets(
    posterior, t_s: np.ndarray, features: np.ndarray, counted: bool, thin_rule: float = 0.0
) -> list[float]:
    """When the detector's monitor confirmed an alarm (latch off); ``counted``: its
    persistence counts samples (the rule before), not periods of their stamps; ``thin_rule``:
    its ``min_window_fill`` (0: off, the rule before 2026-12-18)."""
    mon = DetectorMonitor(
        posterior.p1, 'study', MONITOR_RATE_HZ, latch=False, min_window_fill=thin_rule
    )
    if counted:
        mon._alarm = Hysteresis(PERSISTENCE)  # the monitor's own rule, as it was
    out = []
    for t, p in zip(t_s, posterior.p1_batch(features), strict=True):
        before = mon.alarms
        mon.update_posterior(float(t), float(p))
        if mon.alarms > before:
            out.append(float(t))
    return out


def scenario(seed: int, turbulence: str, surface: str | None) -> Scenario:
    faults = (Fault(surface, 'loe', FAULT_AT_S, 0.5),) if surface else ()
    return Scenario(
        duration_s=DURATION_S,
        maneuvers=default_maneuvers(DURATION_S, lateral=True),
        turbulence=turbulence,
        seed=seed,
        imu=ImuModel(noise_std=SMALL_UAV_NOISE_STD),
        faults=faults,
        controller=design_controller('lqr', CRUISE_SPEED_MPS),
        name=f'{surface or "nominal"}_{turbulence}_s{seed}',
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--plot', default='docs/img/sample_loss.png', help='where the plot goes')
    args = parser.parse_args()
    posts = {s: load_posterior(SHIPPED_MODEL_DIR, s).posterior for s in ('elevator', 'aileron')}
    plan = [(s, tb, surf) for s in SEEDS for tb in ('none', 'light') for surf in (None,)]
    plan += [(s, 'none', surf) for s in SEEDS for surf in ('elevator', 'aileron')]
    flights = simulate_batch([scenario(*p) for p in plan], n_jobs=2)
    rng = np.random.default_rng(0)
    rows = []
    for bursty in (False, True):
        for loss in LOSSES:
            for (_seed, tb, surf), f in zip(plan, flights, strict=True):
                for _ in range(PATTERNS_PER_FLIGHT if loss else 1):
                    keep = lose(len(f.t_s), loss, bursty, rng)
                    t, X = f.t_s[keep], f.imu[keep]
                    feats = {'count': count_window(t, X), 'time': time_window(t, X)}
                    for window in VARIANTS:
                        for det, post in posts.items():
                            f_in = feats['count' if window == 'count' else 'time']
                            timed = window in ('time', 'time_thin')
                            fill = MIN_WINDOW_FILL if window == 'time_thin' else 0.0
                            hits = onsets(post, t, f_in, counted=not timed, thin_rule=fill)
                            before = [h for h in hits if h < FAULT_AT_S or surf is None]
                            after = [h for h in hits if h >= FAULT_AT_S and surf == det]
                            rows.append(
                                dict(
                                    bursty=bursty,
                                    loss=loss,
                                    window=window,
                                    detector=det,
                                    turbulence=tb,
                                    fault=surf or '',
                                    nominal_s=DURATION_S if surf is None else FAULT_AT_S,
                                    false_alarms=len(before),
                                    delay_s=after[0] - FAULT_AT_S if after else None,
                                )
                            )
    summary = []
    for bursty in (False, True):
        print(f'\n{"bursts (mean 3)" if bursty else "single samples"} lost')
        print('loss  variant      detector  FA calm  FA light  FA /h (calm)  detected  delay s')
        for loss in LOSSES:
            for window in VARIANTS:
                for det in posts:
                    sel = [
                        r
                        for r in rows
                        if r['bursty'] == bursty
                        and r['loss'] == loss
                        and r['window'] == window
                        and r['detector'] == det
                    ]
                    calm = [r for r in sel if r['turbulence'] == 'none']
                    fa_calm = sum(r['false_alarms'] for r in calm)
                    hours_calm = sum(r['nominal_s'] for r in calm) / 3600.0
                    fa_light = sum(r['false_alarms'] for r in sel if r['turbulence'] == 'light')
                    faulty = [r for r in sel if r['fault'] == det]
                    delays = [r['delay_s'] for r in faulty if r['delay_s'] is not None]
                    med = float(np.median(delays)) if delays else None
                    s = dict(
                        bursty=bursty,
                        loss=loss,
                        window=window,
                        detector=det,
                        false_alarms_calm=fa_calm,
                        calm_hours=round(hours_calm, 3),
                        false_alarms_light=fa_light,
                        detected=len(delays),
                        faulty=len(faulty),
                        median_delay_s=med,
                    )
                    summary.append(s)
                    print(
                        f'{loss:4.1f}  {window:11}  {det:8}  {fa_calm:7d}  {fa_light:8d}  '
                        f'{fa_calm / hours_calm:12.1f}  {len(delays):3d}/{len(faulty):<4d}  '
                        + (f'{med:.2f}' if med is not None else '-')
                    )
    plot(summary, Path(args.plot))
    print(json.dumps(summary))


def plot(summary: list[dict], path: Path) -> None:
    """Aileron false alarms per calm flight-hour and aileron LOEs found, against the loss."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    styles = {
        'count': ('C3', 'o'),
        'time_filter': ('C1', 's'),
        'time': ('C0', 'D'),
        'time_thin': ('C2', 'v'),
    }
    for bursty, dash in ((False, '-'), (True, ':')):
        for variant, (colour, marker) in styles.items():
            rows = [
                r
                for r in summary
                if r['bursty'] == bursty and r['window'] == variant and r['detector'] == 'aileron'
            ]
            loss = [100 * r['loss'] for r in rows]
            label = f'{variant}, {"bursts" if bursty else "single"}'
            fa = [r['false_alarms_calm'] / r['calm_hours'] for r in rows]
            found = [r['detected'] / r['faulty'] for r in rows]
            axes[0].plot(loss, fa, dash, color=colour, marker=marker, label=label)
            axes[1].plot(loss, found, dash, color=colour, marker=marker, label=label)
    axes[0].set(xlabel='IMU samples lost (%)', ylabel='false alarms per flight-hour')
    axes[0].set_title('aileron SVM, calm air, nominal doublets', fontsize=10)
    axes[1].set(xlabel='IMU samples lost (%)', ylabel='fraction found', ylim=(0, 1.05))
    axes[1].set_title('aileron SVM, 50 % aileron LOE', fontsize=10)
    axes[1].legend(fontsize=7, loc='lower left')
    fig.suptitle(
        'count: 25 samples that came; time: the samples of 25 periods; time_thin: and no '
        'verdict on a window under 60 % full (shipped)',
        fontsize=9,
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f'plot: {path}')


if __name__ == '__main__':
    main()
