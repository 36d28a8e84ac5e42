"""Plots (matplotlib, PNG): flights (the paper's Figures 6-9, 11-13, 17, 18), posteriors against
time (Figures 10, 19) and the Bayesian optimisation (Figure 14)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from swift_sim.dynamics import PD, PHI, THETA, U, W  # noqa: E402
from swift_sim.flight import Flight  # noqa: E402


def _fault_lines(ax: plt.Axes, flight: Flight) -> None:
    for f in flight.scenario.faults:
        ax.axvline(f.start_s, color='tab:red', ls='--', lw=0.8)


def plot_imu(flight: Flight, path: str | Path, title: str = '') -> Path:
    """Body rates and specific forces against time (Figures 7 and 8)."""
    fig, axes = plt.subplots(6, 1, figsize=(9, 10), sharex=True)
    labels = ['a_x (m/s²)', 'a_y (m/s²)', 'a_z (m/s²)', 'p (deg/s)', 'q (deg/s)', 'r (deg/s)']
    for i, ax in enumerate(axes):
        y = flight.imu[:, i] if i < 3 else np.degrees(flight.imu[:, i])
        ax.plot(flight.t_s, y, lw=0.7)
        ax.set_ylabel(labels[i])
        _fault_lines(ax, flight)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel('time (s)')
    fig.suptitle(title or f'IMU, {flight.scenario.name}')
    return _save(fig, path)


def plot_dynamics(flight: Flight, path: str | Path, title: str = '') -> Path:
    """Airspeed, angle of attack, pitch and roll angles, altitude (Figure 9)."""
    x = flight.state
    rel = x[:, U : W + 1] - flight.wind
    series = [
        ('V (m/s)', np.linalg.norm(rel, axis=1)),
        ('alpha (deg)', np.degrees(np.arctan2(rel[:, 2], rel[:, 0]))),
        ('theta (deg)', np.degrees(x[:, THETA])),
        ('phi (deg)', np.degrees(x[:, PHI])),
        ('altitude (m)', -x[:, PD]),
    ]
    fig, axes = plt.subplots(len(series), 1, figsize=(9, 9), sharex=True)
    for ax, (label, y) in zip(axes, series, strict=True):
        ax.plot(flight.t_s, y, lw=0.8)
        ax.set_ylabel(label)
        _fault_lines(ax, flight)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel('time (s)')
    fig.suptitle(title or f'Flight dynamics, {flight.scenario.name}')
    return _save(fig, path)


def plot_surface(
    flights: Sequence[Flight], labels: Sequence[str], path: str | Path, surface: int = 0, title=''
) -> Path:
    """Actual (post-fault) deflection of one surface for several flights (Figures 6, 18)."""
    fig, ax = plt.subplots(figsize=(9, 4))
    for flight, label in zip(flights, labels, strict=True):
        ax.plot(flight.t_s, np.degrees(flight.actual[:, surface]), lw=0.9, label=label)
    if flights:
        _fault_lines(ax, flights[0])
    ax.set_xlabel('time (s)')
    ax.set_ylabel('actual deflection (deg)')
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(title)
    return _save(fig, path)


def plot_posterior(
    t_s: np.ndarray,
    series: dict[str, np.ndarray],
    fault_time_s: float,
    path: str | Path,
    title: str = '',
) -> Path:
    """Posterior probability of nominal against time for one or more models (Figures 10, 19)."""
    fig, ax = plt.subplots(figsize=(9, 4))
    for label, p in series.items():
        ax.plot(t_s, p, lw=0.8, label=label)
    ax.axvline(fault_time_s, color='tab:red', ls='--', lw=0.8, label='fault')
    ax.axhline(0.5, color='grey', ls=':', lw=0.8)
    ax.set_ylim(-0.03, 1.03)
    ax.set_xlabel('time (s)')
    ax.set_ylabel('P(nominal)')
    ax.grid(alpha=0.3)
    ax.legend(loc='lower left')
    ax.set_title(title)
    return _save(fig, path)


def plot_noise(
    t_s: np.ndarray,
    series: dict[str, np.ndarray],
    fault_time_s: float,
    path: str | Path,
    title: str = '',
) -> Path:
    """One feature (q, deg/s) clean, noisy and filtered (Figure 17)."""
    fig, axes = plt.subplots(len(series), 1, figsize=(9, 2.2 * len(series)), sharex=True)
    for ax, (label, y) in zip(np.atleast_1d(axes), series.items(), strict=True):
        ax.plot(t_s, np.degrees(y), lw=0.6)
        ax.axvline(fault_time_s, color='tab:red', ls='--', lw=0.8)
        ax.set_ylabel(f'q (deg/s)\n{label}')
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[-1].set_xlabel('time (s)')
    fig.suptitle(title)
    return _save(fig, path)


def plot_tuning(result, path: str | Path, title: str = '') -> Path:
    """Bayesian optimisation: the GP model of the CV loss over (log10 sigma, log10 C) with the
    evaluated points (Figure 14a) and the best loss against evaluations (Figure 14b)."""
    from swift_fdi.learn.tuning import objective_surface

    gs, gc, z = objective_surface(result)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.5))
    cs = a.contourf(gs, gc, z, levels=20, cmap='viridis')
    fig.colorbar(cs, ax=a, label='predicted CV loss')
    pts = np.array([[h['log10_sigma'], h['log10_C']] for h in result.history])
    a.plot(pts[:, 0], pts[:, 1], 'w.', ms=6, label='evaluated')
    a.plot(np.log10(result.sigma), np.log10(result.C), 'r*', ms=14, label='best')
    a.set_xlabel('log10 sigma (kernel scale)')
    a.set_ylabel('log10 C (box constraint)')
    a.legend(loc='lower right')
    a.set_title('objective function model')
    n = np.arange(1, len(result.history) + 1)
    b.plot(n, [h['loss'] for h in result.history], 'o', ms=4, label='observed')
    b.plot(n, [h['best_loss'] for h in result.history], '-', label='minimum so far')
    b.set_xlabel('function evaluations')
    b.set_ylabel('10-fold CV loss')
    b.grid(alpha=0.3)
    b.legend()
    b.set_title('convergence')
    fig.suptitle(title)
    return _save(fig, path)


def _save(fig: plt.Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
