"""Equations of motion: conservation laws with aerodynamics and thrust off, kinematics, IMU."""

import math

import numpy as np
import pytest
from swift_sim.airframe import SWIFT
from swift_sim.dynamics import (
    PD,
    PHI,
    THETA,
    P,
    Q,
    R,
    U,
    V,
    W,
    forces_moments,
    inertia_matrix,
    rk4_step,
    rotation_body_to_ned,
    specific_force,
    state_derivative,
)

NO_AIR = SWIFT._replace(rho_kgpm3=0.0)  # no aerodynamic force and no thrust


def _fly(x, airframe, seconds, dt=0.005):
    x = np.array(x, dtype=float)
    work = np.empty((5, 12))
    delta = np.array([0.1, -0.1, 0.05, 0.7])
    wind = np.zeros(3)
    out = [x.copy()]
    for _ in range(int(seconds / dt)):
        rk4_step(x, delta, wind, airframe, dt, work)
        out.append(x.copy())
    return np.array(out)


def _tumbling_state():
    x = np.zeros(12)
    x[PD] = -500.0
    x[U], x[V], x[W] = 15.0, 1.0, -2.0
    x[PHI], x[THETA] = 0.3, 0.2
    x[P], x[Q], x[R] = 0.8, -0.5, 0.3
    return x


def test_energy_is_conserved_in_a_vacuum():
    xs = _fly(_tumbling_state(), NO_AIR, 5.0)
    J = inertia_matrix(NO_AIR)
    m, g = NO_AIR.mass_kg, NO_AIR.gravity_mps2
    kin = 0.5 * m * np.sum(xs[:, U : W + 1] ** 2, axis=1)
    rot = 0.5 * np.einsum('ni,ij,nj->n', xs[:, P : R + 1], J, xs[:, P : R + 1])
    pot = m * g * (-xs[:, PD])
    energy = kin + rot + pot
    assert np.ptp(energy) / energy[0] < 1e-8
    assert xs[-1, PD] > xs[0, PD]  # and it falls


def test_angular_momentum_is_conserved_without_torque():
    xs = _fly(_tumbling_state(), NO_AIR, 5.0)
    J = inertia_matrix(NO_AIR)
    h_ned = [rotation_body_to_ned(x[PHI], x[THETA], x[8]) @ (J @ x[P : R + 1]) for x in xs[::100]]
    h_ned = np.array(h_ned)
    assert np.max(np.abs(h_ned - h_ned[0])) < 1e-8 * np.linalg.norm(h_ned[0])


def test_free_fall_accelerometer_reads_zero_and_level_flight_reads_minus_g(trim_cruise):
    x = _tumbling_state()
    assert np.allclose(specific_force(x, np.zeros(4), np.zeros(3), NO_AIR), 0.0)
    ax, ay, az = specific_force(trim_cruise.x, trim_cruise.u, np.zeros(3), SWIFT)
    # level flight: lift balances weight, read along -z (FRD); thrust balances drag
    assert az == pytest.approx(-SWIFT.gravity_mps2 * math.cos(trim_cruise.alpha_rad), rel=1e-6)
    assert ay == pytest.approx(0.0, abs=1e-12)


def test_euler_kinematics_second_row_is_q_cos_phi_minus_r_sin_phi():
    x = np.zeros(12)
    x[PD] = -100.0
    x[U] = 15.0
    x[PHI] = math.radians(30.0)
    x[Q], x[R] = 0.2, 0.1
    f = state_derivative(x, [0.0, 0.0, 0.0, 0.5], None, NO_AIR)
    phi = x[PHI]
    assert f[THETA] == pytest.approx(0.2 * math.cos(phi) - math.sin(phi) * 0.1, abs=1e-12)
    # the paper's printed "-r sin(phi)" would scale the r term by r again
    assert f[THETA] != pytest.approx(0.2 * math.cos(phi) - 0.1 * 0.1 * math.sin(phi), abs=1e-6)


def test_rate_equations_match_the_inertia_tensor_form():
    """Eq. (9), omega_dot = I^-1 (M - omega x I omega), with Ixz, in real air with a moment."""
    x = _tumbling_state()
    delta = np.array([0.05, 0.1, -0.05, 0.6])
    wind = np.zeros(3)
    f = state_derivative(x, delta, wind, SWIFT)
    moment = np.array(forces_moments(x, delta, wind, SWIFT)[3:])
    J = inertia_matrix(SWIFT)
    w = x[P : R + 1]
    expected = np.linalg.solve(J, moment - np.cross(w, J @ w))
    assert np.allclose(f[P : R + 1], expected, rtol=1e-12, atol=1e-12)
    # and Ixz matters: without it the yaw acceleration differs
    f_plain = state_derivative(x, delta, wind, SWIFT._replace(Jxz_kgm2=0.0))
    assert abs(f_plain[R] - f[R]) > 1e-3
