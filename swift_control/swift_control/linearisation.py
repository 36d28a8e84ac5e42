"""Numerical linearisation of the nonlinear SWIFT model at trim, and its modes.

Central finite differences of the 12-state dynamics give ``x_dot = A dx + B du``; the
longitudinal model on ``[u, w, q, theta]`` with the elevator (the paper's Section 2.2) and the
lateral-directional model on ``[v, p, r, phi]`` with aileron and rudder are its sub-blocks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from swift_sim.airframe import AILERON, ELEVATOR, RUDDER, SWIFT, Airframe
from swift_sim.dynamics import PHI, THETA, P, Q, R, U, V, W, state_derivative
from swift_sim.trim import TrimPoint

LONGITUDINAL_STATES: tuple[int, ...] = (U, W, Q, THETA)
LATERAL_STATES: tuple[int, ...] = (V, P, R, PHI)
LONGITUDINAL_NAMES = ('u_mps', 'w_mps', 'q_radps', 'theta_rad')
LATERAL_NAMES = ('v_mps', 'p_radps', 'r_radps', 'phi_rad')


@dataclass(frozen=True)
class LinearModel:
    """``x_dot = A (x - x0) + B (u - u0)`` about the trim point ``trim``."""

    A: np.ndarray
    B: np.ndarray
    trim: TrimPoint

    def longitudinal(self) -> tuple[np.ndarray, np.ndarray]:
        """(A_lon 4x4, B_lon 4x1) on [u, w, q, theta] with the elevator."""
        idx = list(LONGITUDINAL_STATES)
        return self.A[np.ix_(idx, idx)], self.B[np.ix_(idx, [ELEVATOR])]

    def lateral(self) -> tuple[np.ndarray, np.ndarray]:
        """(A_lat 4x4, B_lat 4x2) on [v, p, r, phi] with aileron and rudder."""
        idx = list(LATERAL_STATES)
        return self.A[np.ix_(idx, idx)], self.B[np.ix_(idx, [AILERON, RUDDER])]


def linearise(
    trim_point: TrimPoint,
    airframe: Airframe = SWIFT,
    step_x: float = 1e-6,
    step_u: float = 1e-7,
) -> LinearModel:
    """Jacobians of the nonlinear dynamics at ``trim_point`` by central differences."""
    x0, u0 = np.array(trim_point.x), np.array(trim_point.u)

    def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return state_derivative(x, u, None, airframe)

    A = np.empty((len(x0), len(x0)))
    for j in range(len(x0)):
        dx = np.zeros_like(x0)
        dx[j] = step_x
        A[:, j] = (f(x0 + dx, u0) - f(x0 - dx, u0)) / (2 * step_x)
    B = np.empty((len(x0), len(u0)))
    for j in range(len(u0)):
        du = np.zeros_like(u0)
        du[j] = step_u
        B[:, j] = (f(x0, u0 + du) - f(x0, u0 - du)) / (2 * step_u)
    return LinearModel(A, B, trim_point)


@dataclass(frozen=True)
class Mode:
    """One eigenvalue (or complex pair) with its natural frequency and damping."""

    name: str
    eigenvalue: complex
    wn_radps: float
    zeta: float

    @property
    def period_s(self) -> float:
        """Damped period of an oscillatory mode (inf for a real one)."""
        wd = abs(self.eigenvalue.imag)
        return 2 * np.pi / wd if wd > 0 else float('inf')

    @property
    def time_to_half_or_double_s(self) -> float:
        """ln 2 / |Re(lambda)|: time to halve (stable) or double (unstable)."""
        return float(np.log(2) / abs(self.eigenvalue.real)) if self.eigenvalue.real else np.inf


def _pairs(eigs: np.ndarray) -> list[complex]:
    """One eigenvalue per real root or complex pair, fastest first."""
    kept = [e for e in eigs if e.imag >= 0]
    return sorted(kept, key=lambda e: -abs(e))


def _mode(name: str, e: complex) -> Mode:
    wn = float(abs(e))
    return Mode(name, complex(e), wn, float(-e.real / wn) if wn > 0 else 0.0)


def longitudinal_modes(model: LinearModel) -> list[Mode]:
    """Short period (the faster pair) and phugoid (the slower pair)."""
    A, _ = model.longitudinal()
    pairs = _pairs(np.linalg.eigvals(A))
    osc = [e for e in pairs if e.imag > 0]
    if len(osc) != 2:
        raise ValueError(f'expected two oscillatory longitudinal modes, got {pairs}')
    return [_mode('short period', osc[0]), _mode('phugoid', osc[1])]


def lateral_modes(model: LinearModel) -> list[Mode]:
    """Roll subsidence, Dutch roll and spiral."""
    A, _ = model.lateral()
    pairs = _pairs(np.linalg.eigvals(A))
    osc = [e for e in pairs if e.imag > 0]
    real = sorted((e for e in pairs if e.imag == 0), key=lambda e: -abs(e))
    if len(osc) != 1 or len(real) != 2:
        raise ValueError(f'expected one oscillatory and two real lateral modes, got {pairs}')
    return [_mode('roll', real[0]), _mode('dutch roll', osc[0]), _mode('spiral', real[1])]
