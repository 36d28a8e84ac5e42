"""Aerodynamic and propulsive forces and moments (paper eqs. 8, 10, 11), compiled with numba.

The coefficient model is Beard and McLain's (Small Unmanned Aircraft, 2012, section 4.2):
lift blended into flat-plate lift past stall with a sigmoid in alpha, drag polar with parasite,
induced and sideslip-squared terms, linear control derivatives, rates non-dimensionalised by
c/(2 Va) (pitch) and b/(2 Va) (roll, yaw). Lift and drag act in the stability frame and are
rotated into body FRD axes. The coefficients themselves live in :mod:`swift_sim.airframe`.
"""

from __future__ import annotations

import math

import numba

from swift_sim.airframe import Airframe
from swift_sim.jit import JIT

#: Airspeed below which the rate terms are not non-dimensionalised (avoids 0/0 at rest).
_MIN_AIRSPEED_MPS = 0.1


@numba.njit(**JIT)
def air_data(ur_mps: float, vr_mps: float, wr_mps: float) -> tuple[float, float, float]:
    """Airspeed (m/s), angle of attack and sideslip (rad) from the body-axis air velocity."""
    va = math.sqrt(ur_mps * ur_mps + vr_mps * vr_mps + wr_mps * wr_mps)
    alpha = math.atan2(wr_mps, ur_mps)
    beta = math.asin(max(-1.0, min(1.0, vr_mps / va))) if va > 0.0 else 0.0
    return va, alpha, beta


@numba.njit(**JIT)
def lift_coefficient(alpha_rad: float, a: Airframe) -> float:
    """Static lift coefficient, linear below stall and flat-plate above (sigmoid blend)."""
    return _lift_coefficient(alpha_rad, math.sin(alpha_rad), math.cos(alpha_rad), a)


@numba.njit(**JIT)
def _lift_coefficient(alpha_rad: float, sa: float, ca: float, a: Airframe) -> float:
    m = a.stall_M
    a0 = a.stall_alpha0_rad
    e1 = math.exp(-m * (alpha_rad - a0))
    e2 = math.exp(m * (alpha_rad + a0))
    sigma = (1.0 + e1 + e2) / ((1.0 + e1) * (1.0 + e2))
    sgn = 1.0 if alpha_rad >= 0.0 else -1.0
    flat = 2.0 * sgn * sa * sa * ca
    return (1.0 - sigma) * (a.C_L_0 + a.C_L_alpha * alpha_rad) + sigma * flat


@numba.njit(**JIT)
def drag_coefficient(alpha_rad: float, beta_rad: float, a: Airframe) -> float:
    """Static drag coefficient: parasite + induced (of the attached-flow lift) + sideslip."""
    ar = a.b_m * a.b_m / a.S_m2
    cl_lin = a.C_L_0 + a.C_L_alpha * alpha_rad
    return a.C_D_p + cl_lin * cl_lin / (math.pi * a.oswald_e * ar) + a.C_D_beta2 * beta_rad**2


@numba.njit(**JIT)
def thrust_n(airspeed_mps: float, throttle: float, a: Airframe) -> float:
    """Propeller thrust along body x (N) for throttle 0..1 at the given airspeed."""
    vp = a.k_motor_mps * throttle
    return 0.5 * a.rho_kgpm3 * a.S_prop_m2 * a.C_prop * (vp * vp - airspeed_mps * airspeed_mps)


@numba.njit(**JIT)
def aero_forces_moments(
    ur: float,
    vr: float,
    wr: float,
    p: float,
    q: float,
    r: float,
    de: float,
    da: float,
    dr: float,
    dt: float,
    a: Airframe,
) -> tuple[float, float, float, float, float, float]:
    """Aerodynamic + thrust force (N, body FRD) and moment (N m) on the airframe.

    ``ur, vr, wr`` is the velocity relative to the air (m/s, body axes), ``p, q, r`` the body
    rates (rad/s), ``de, da, dr`` the actual surface deflections (rad), ``dt`` the throttle.
    """
    va, alpha, beta = air_data(ur, vr, wr)
    qbar_s = 0.5 * a.rho_kgpm3 * va * va * a.S_m2
    if va > _MIN_AIRSPEED_MPS:
        qn = a.c_m * q / (2.0 * va)
        pn = a.b_m * p / (2.0 * va)
        rn = a.b_m * r / (2.0 * va)
    else:
        qn = 0.0
        pn = 0.0
        rn = 0.0
    # sin and cos of alpha from the velocity components: no trigonometric call needed
    uw = math.sqrt(ur * ur + wr * wr)
    ca = ur / uw if uw > 0.0 else 1.0
    sa = wr / uw if uw > 0.0 else 0.0
    lift = qbar_s * (_lift_coefficient(alpha, sa, ca, a) + a.C_L_q * qn + a.C_L_de * de)
    drag = qbar_s * (drag_coefficient(alpha, beta, a) + a.C_D_q * qn + a.C_D_de * de)
    fx = -ca * drag + sa * lift + thrust_n(va, dt, a)
    fz = -sa * drag - ca * lift
    fy = qbar_s * (
        a.C_Y_0 + a.C_Y_beta * beta + a.C_Y_p * pn + a.C_Y_r * rn + a.C_Y_da * da + a.C_Y_dr * dr
    )
    l_mom = (
        qbar_s
        * a.b_m
        * (
            a.C_l_0
            + a.C_l_beta * beta
            + a.C_l_p * pn
            + a.C_l_r * rn
            + a.C_l_da * da
            + a.C_l_dr * dr
        )
    )
    m_mom = qbar_s * a.c_m * (a.C_m_0 + a.C_m_alpha * alpha + a.C_m_q * qn + a.C_m_de * de)
    n_mom = (
        qbar_s
        * a.b_m
        * (
            a.C_n_0
            + a.C_n_beta * beta
            + a.C_n_p * pn
            + a.C_n_r * rn
            + a.C_n_da * da
            + a.C_n_dr * dr
        )
    )
    return fx, fy, fz, l_mom, m_mom, n_mom
