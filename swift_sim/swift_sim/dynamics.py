"""Rigid-body 6-DOF equations of motion of the paper (eqs. 1-11) and a fixed-step RK4.

State (12, SI): NED position ``pn, pe, pd`` (m), body FRD velocity ``u, v, w`` (m/s), Euler
angles ``phi, theta, psi`` (rad, 3-2-1), body rates ``p, q, r`` (rad/s). Inputs: the actual
deflections ``delta = (elevator, aileron, rudder, throttle)`` (rad, rad, rad, 0..1), held over a
step, and the wind (gust) velocity in body axes (m/s).

Euler kinematics (eq. 2) uses the correct second row ``(0, cos phi, -sin phi)``; the paper
prints ``-r sin(phi)``. Moments use the full inertia with Ixz (eq. 9), written out with
Beard and McLain's Gamma coefficients.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from swift_sim.aerodynamics import aero_forces_moments
from swift_sim.airframe import SWIFT, Airframe
from swift_sim.jit import JIT

STATE_NAMES: tuple[str, ...] = (
    'pn_m',
    'pe_m',
    'pd_m',
    'u_mps',
    'v_mps',
    'w_mps',
    'phi_rad',
    'theta_rad',
    'psi_rad',
    'p_radps',
    'q_radps',
    'r_radps',
)
N_STATES = 12
PN, PE, PD, U, V, W, PHI, THETA, PSI, P, Q, R = range(N_STATES)


@numba.njit(**JIT)
def _aero(x: np.ndarray, delta: np.ndarray, wind: np.ndarray, a: Airframe) -> tuple:
    """Aerodynamic + thrust force and moment for state x (air-relative velocity)."""
    return aero_forces_moments(
        x[U] - wind[0],
        x[V] - wind[1],
        x[W] - wind[2],
        x[P],
        x[Q],
        x[R],
        delta[0],
        delta[1],
        delta[2],
        delta[3],
        a,
    )


@numba.njit(**JIT)
def _add_gravity(f: tuple, sphi: float, cphi: float, sth: float, cth: float, a: Airframe):
    """Add the weight (eqs. 5-7) to an aerodynamic (force, moment) tuple, body axes."""
    mg = a.mass_kg * a.gravity_mps2
    return f[0] - mg * sth, f[1] + mg * cth * sphi, f[2] + mg * cth * cphi, f[3], f[4], f[5]


@numba.njit(**JIT)
def forces_moments(
    x: np.ndarray, delta: np.ndarray, wind: np.ndarray, a: Airframe
) -> tuple[float, float, float, float, float, float]:
    """Total external force (incl. gravity, N) and moment (N m), both in body axes."""
    sphi, cphi = math.sin(x[PHI]), math.cos(x[PHI])
    sth, cth = math.sin(x[THETA]), math.cos(x[THETA])
    return _add_gravity(_aero(x, delta, wind, a), sphi, cphi, sth, cth, a)


@numba.njit(**JIT)
def specific_force(x: np.ndarray, delta: np.ndarray, wind: np.ndarray, a: Airframe) -> tuple:
    """What an accelerometer at the c.g. reads (m/s^2, body FRD): non-gravitational force / m.

    In level flight this is about (0, 0, -g): the lift pushes up, i.e. along -z in FRD.
    """
    f = _aero(x, delta, wind, a)
    return f[0] / a.mass_kg, f[1] / a.mass_kg, f[2] / a.mass_kg


@numba.njit(**JIT)
def derivatives(
    x: np.ndarray, delta: np.ndarray, wind: np.ndarray, a: Airframe, out: np.ndarray
) -> None:
    """Write dx/dt of the 12-state model into ``out``."""
    u, v, w = x[U], x[V], x[W]
    phi, theta, psi = x[PHI], x[THETA], x[PSI]
    p, q, r = x[P], x[Q], x[R]
    sphi, cphi = math.sin(phi), math.cos(phi)
    sth, cth = math.sin(theta), math.cos(theta)
    spsi, cpsi = math.sin(psi), math.cos(psi)
    f = _add_gravity(_aero(x, delta, wind, a), sphi, cphi, sth, cth, a)
    fx, fy, fz, l_mom, m_mom, n_mom = f
    # eq. (1): NED velocity = R(phi, theta, psi) body velocity
    out[PN] = (
        cth * cpsi * u
        + (sphi * sth * cpsi - cphi * spsi) * v
        + (cphi * sth * cpsi + sphi * spsi) * w
    )
    out[PE] = (
        cth * spsi * u
        + (sphi * sth * spsi + cphi * cpsi) * v
        + (cphi * sth * spsi - sphi * cpsi) * w
    )
    out[PD] = -sth * u + sphi * cth * v + cphi * cth * w
    # eq. (3): body-axis force equation
    m = a.mass_kg
    out[U] = r * v - q * w + fx / m
    out[V] = p * w - r * u + fy / m
    out[W] = q * u - p * v + fz / m
    # eq. (2), with the corrected second row
    tth = sth / cth
    out[PHI] = p + (q * sphi + r * cphi) * tth
    out[THETA] = q * cphi - r * sphi
    out[PSI] = (q * sphi + r * cphi) / cth
    # eq. (9): omega_dot = I^-1 (M - omega x I omega), I = [[Jx,0,-Jxz],[0,Jy,0],[-Jxz,0,Jz]]
    jx, jy, jz, jxz = a.Jx_kgm2, a.Jy_kgm2, a.Jz_kgm2, a.Jxz_kgm2
    gam = jx * jz - jxz * jxz
    g1 = jxz * (jx - jy + jz) / gam
    g2 = (jz * (jz - jy) + jxz * jxz) / gam
    g3 = jz / gam
    g4 = jxz / gam
    g5 = (jz - jx) / jy
    g6 = jxz / jy
    g7 = ((jx - jy) * jx + jxz * jxz) / gam
    g8 = jx / gam
    out[P] = g1 * p * q - g2 * q * r + g3 * l_mom + g4 * n_mom
    out[Q] = g5 * p * r - g6 * (p * p - r * r) + m_mom / jy
    out[R] = g7 * p * q - g1 * q * r + g4 * l_mom + g8 * n_mom


@numba.njit(**JIT)
def rk4_step(
    x: np.ndarray,
    delta: np.ndarray,
    wind: np.ndarray,
    a: Airframe,
    dt_s: float,
    work: np.ndarray,
) -> None:
    """Advance ``x`` in place by one classical Runge-Kutta step; ``work`` is a (5, 12) buffer."""
    k1, k2, k3, k4, xt = work[0], work[1], work[2], work[3], work[4]
    derivatives(x, delta, wind, a, k1)
    for i in range(N_STATES):
        xt[i] = x[i] + 0.5 * dt_s * k1[i]
    derivatives(xt, delta, wind, a, k2)
    for i in range(N_STATES):
        xt[i] = x[i] + 0.5 * dt_s * k2[i]
    derivatives(xt, delta, wind, a, k3)
    for i in range(N_STATES):
        xt[i] = x[i] + dt_s * k3[i]
    derivatives(xt, delta, wind, a, k4)
    for i in range(N_STATES):
        x[i] += dt_s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


def state_derivative(
    x: np.ndarray,
    delta: np.ndarray,
    wind_body_mps: np.ndarray | None = None,
    airframe: Airframe = SWIFT,
) -> np.ndarray:
    """dx/dt for one state and input (a convenience wrapper around the compiled kernel)."""
    out = np.empty(N_STATES)
    wind = np.zeros(3) if wind_body_mps is None else np.asarray(wind_body_mps, dtype=float)
    derivatives(np.asarray(x, dtype=float), np.asarray(delta, dtype=float), wind, airframe, out)
    return out


def rotation_body_to_ned(phi_rad: float, theta_rad: float, psi_rad: float) -> np.ndarray:
    """Direction cosine matrix from body FRD to NED (the matrix of eq. 1)."""
    sphi, cphi = np.sin(phi_rad), np.cos(phi_rad)
    sth, cth = np.sin(theta_rad), np.cos(theta_rad)
    spsi, cpsi = np.sin(psi_rad), np.cos(psi_rad)
    return np.array(
        [
            [cth * cpsi, sphi * sth * cpsi - cphi * spsi, cphi * sth * cpsi + sphi * spsi],
            [cth * spsi, sphi * sth * spsi + cphi * cpsi, cphi * sth * spsi - sphi * cpsi],
            [-sth, sphi * cth, cphi * cth],
        ]
    )


def inertia_matrix(airframe: Airframe = SWIFT) -> np.ndarray:
    """Body inertia tensor (kg m^2) with the Beard-McLain sign of the product Ixz."""
    a = airframe
    return np.array(
        [[a.Jx_kgm2, 0.0, -a.Jxz_kgm2], [0.0, a.Jy_kgm2, 0.0], [-a.Jxz_kgm2, 0.0, a.Jz_kgm2]]
    )
