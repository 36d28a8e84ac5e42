"""Plots of simulated flights (matplotlib, PNG): the paper's Figures 6-9 and 18."""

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


def _save(fig: plt.Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
