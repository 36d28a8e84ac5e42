"""Servo and fault models: LOE, stuck, bias, hard-over; a fault changes what it should."""

import math

import numpy as np
import pytest
from swift_sim.actuators import Fault, servo_step
from swift_sim.airframe import AILERON, ELEVATOR, SWIFT
from swift_sim.dynamics import P
from swift_sim.excitation import Maneuver
from swift_sim.flight import simulate
from swift_sim.scenario import Scenario


def _open_loop(*faults, maneuvers=()):
    return simulate(Scenario(faults=faults, maneuvers=maneuvers, duration_s=60.0))


def test_servo_is_a_rate_limited_first_order_lag():
    lim = SWIFT.surface_limit_rad
    pos, dt = 0.0, 0.005
    pos1 = servo_step(pos, 0.01, SWIFT.servo_tau_s, SWIFT.servo_rate_radps, -lim, lim, dt)
    assert pos1 == pytest.approx(0.01 * (1 - math.exp(-dt / SWIFT.servo_tau_s)))
    big = servo_step(pos, 0.4, SWIFT.servo_tau_s, SWIFT.servo_rate_radps, -lim, lim, dt)
    assert big == pytest.approx(SWIFT.servo_rate_radps * dt)  # rate limited
    assert servo_step(lim, 1.0, SWIFT.servo_tau_s, 100.0, -lim, lim, dt) == lim  # position limit


def test_loe_halves_the_surface_deflection(trim_cruise):
    f = _open_loop(Fault('elevator', 'loe', 30.0, 0.5))
    de = f.actual[:, ELEVATOR]
    assert de[f.t_s < 30].mean() == pytest.approx(trim_cruise.u[ELEVATOR])
    assert de[f.t_s > 35].mean() == pytest.approx(0.5 * trim_cruise.u[ELEVATOR], rel=1e-3)
    assert f.command[f.t_s > 35, ELEVATOR] == pytest.approx(trim_cruise.u[ELEVATOR])
    assert not f.label[f.t_s < 30].any() and f.label[f.t_s >= 30].all()


def test_stuck_surface_ignores_its_command():
    man = (Maneuver('elevator', 'doublet', 40.0, math.radians(3.0), 1.0),)
    f = _open_loop(Fault('elevator', 'stuck', 30.0, float('nan')), maneuvers=man)
    after = f.t_s > 30.0
    assert np.ptp(f.command[after, ELEVATOR]) > math.radians(5.0)
    assert np.ptp(f.actual[after, ELEVATOR]) == 0.0


def test_bias_and_hard_over():
    f = _open_loop(Fault('aileron', 'bias', 30.0, math.radians(1.0)))
    assert f.actual[-1, AILERON] == pytest.approx(math.radians(1.0), rel=1e-6)
    f = _open_loop(Fault('elevator', 'hard_over', 30.0, -1.0))
    assert f.status != 'ok'  # a full-up elevator: the aircraft departs
    assert f.actual[-1, ELEVATOR] == pytest.approx(-SWIFT.surface_limit_rad)


def test_aileron_loe_during_aileron_activity_changes_the_roll_response(lqr):
    base = Scenario(airspeed_mps=14.0, controller=lqr, duration_s=90.0, turbulence='light')
    nominal = simulate(base)
    faulty = simulate(base.with_(faults=(Fault('aileron', 'loe', 60.0, 0.15),)))
    before, after = nominal.t_s < 60.0, nominal.t_s >= 60.0
    assert np.array_equal(nominal.state[before], faulty.state[before])
    p_nom, p_fault = nominal.state[after, P], faulty.state[after, P]
    # the same aileron doublets roll the aircraft less
    assert np.abs(p_fault).max() < 0.95 * np.abs(p_nom).max()
    assert np.sqrt(np.mean((p_fault - p_nom) ** 2)) > 1e-3


def test_aileron_loe_on_a_still_aileron_changes_nothing():
    base = Scenario(duration_s=60.0, maneuvers=())
    nominal = simulate(base)
    faulty = simulate(base.with_(faults=(Fault('aileron', 'loe', 30.0, 0.5),)))
    assert np.array_equal(nominal.state, faulty.state)
