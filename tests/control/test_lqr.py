"""Linearisation against the nonlinear model, modes, LQR stability, closed-loop recovery."""

import numpy as np
import pytest
from swift_control.linearisation import (
    LATERAL_STATES,
    LONGITUDINAL_STATES,
    lateral_modes,
    linearise,
    longitudinal_modes,
)
from swift_control.lqr import (
    LAT_INPUT_MAX,
    LAT_STATE_MAX,
    LON_INPUT_MAX,
    LON_STATE_MAX,
    bryson,
    closed_loop_matrix,
    design_loop,
)
from swift_sim.actuators import Fault
from swift_sim.airframe import ELEVATOR
from swift_sim.dynamics import THETA, U, W, state_derivative
from swift_sim.flight import simulate
from swift_sim.scenario import Scenario

FLIGHT_STATES = [3, 4, 5, 6, 7, 9, 10, 11]  # u v w phi theta p q r (no position, heading)


def _theta_deg(flight):
    return np.degrees(flight.state[:, THETA])


def test_jacobian_predicts_the_nonlinear_response(trim_cruise):
    model = linearise(trim_cruise)
    rng = np.random.default_rng(1)
    f0 = state_derivative(trim_cruise.x, trim_cruise.u)
    for _ in range(5):
        dx = rng.normal(size=12) * 1e-5
        du = rng.normal(size=4) * 1e-5
        f = state_derivative(trim_cruise.x + dx, trim_cruise.u + du)
        lin = model.A @ dx + model.B @ du
        assert np.allclose(f - f0, lin, atol=5e-8, rtol=1e-3)  # error O(dx^2)


def test_jacobian_has_the_textbook_entries(trim_cruise):
    A = linearise(trim_cruise).A
    g = 9.81
    assert A[U, THETA] == pytest.approx(-g * np.cos(trim_cruise.alpha_rad), rel=1e-5)
    assert A[THETA, 10] == pytest.approx(1.0, abs=1e-9)  # theta_dot / q at wings level
    assert A[6, 9] == pytest.approx(1.0, abs=1e-9)  # phi_dot / p
    assert A[W, THETA] == pytest.approx(-g * np.sin(trim_cruise.alpha_rad), rel=1e-5)


def test_open_loop_modes_are_plausible_for_a_10kg_uav(trim_cruise):
    model = linearise(trim_cruise)
    sp, ph = longitudinal_modes(model)
    assert 3.0 < sp.wn_radps < 15.0 and 0.3 < sp.zeta < 0.9
    assert 0.3 < ph.wn_radps < 1.5 and 0.0 < ph.zeta < 0.4
    # the phugoid's frequency is close to Lanchester's sqrt(2) g / V
    assert ph.wn_radps == pytest.approx(np.sqrt(2) * 9.81 / 15.0, rel=0.25)
    roll, dutch, spiral = lateral_modes(model)
    assert roll.eigenvalue.real < -2.0
    assert dutch.eigenvalue.real < 0 and 1.0 < dutch.wn_radps < 8.0
    # spiral: slow, whichever its sign (the Aerosonde set gives a slowly divergent one)
    assert abs(spiral.eigenvalue.real) < 0.3


def test_the_gains_are_python_controls_lqr(trim_slow):
    """design_loop solves the Riccati equation with scipy as python-control's lqr does: the
    same gain and closed-loop eigenvalues on both sub-models (python-control, imported here
    only, is 3.6 s of start-up the controller node no longer pays)."""
    import control

    model = linearise(trim_slow)
    for (A, B), xmax, umax in (
        (model.longitudinal(), LON_STATE_MAX, LON_INPUT_MAX),
        (model.lateral(), LAT_STATE_MAX, LAT_INPUT_MAX),
    ):
        ours = design_loop(A, B, bryson(xmax), bryson(umax))
        K, _, E = control.lqr(A, B, bryson(xmax), bryson(umax))
        assert np.allclose(ours.K, K, rtol=1e-9, atol=1e-12)
        assert np.allclose(np.sort_complex(ours.closed_loop_eigenvalues), np.sort_complex(E))


def test_lqr_closed_loop_is_stable_also_with_half_the_elevator(lqr, trim_slow):
    model = linearise(trim_slow)
    for gain in (1.0, 0.5):  # nominal, and the 50 % LOE as a gain on the elevator column
        B = model.B.copy()
        B[:, ELEVATOR] *= gain
        Acl = closed_loop_matrix(model.A, B, lqr.K)
        eig = np.linalg.eigvals(Acl[np.ix_(FLIGHT_STATES, FLIGHT_STATES)])
        assert eig.real.max() < 0, eig
    lon = np.array([complex(e) for e in lqr.info['longitudinal_eigenvalues']])
    lat = np.array([complex(e) for e in lqr.info['lateral_eigenvalues']])
    assert lon.real.max() < 0 and lat.real.max() < 0
    assert np.count_nonzero(lqr.K[ELEVATOR]) == len(LONGITUDINAL_STATES)
    assert np.count_nonzero(lqr.K[1:3]) == 2 * len(LATERAL_STATES)


def test_elevator_loe_open_loop_departs_and_oscillates():
    sc = Scenario(faults=(Fault('elevator', 'loe', 120.0, 0.5),), maneuvers=())
    f = simulate(sc).raise_for_status()
    before, after = f.t_s < 120.0, f.t_s >= 120.0
    theta = _theta_deg(f)
    assert np.ptp(theta[before]) < 1e-6  # trimmed flight stays trimmed
    assert np.ptp(theta[after]) > 1.0  # departs from trim
    q = f.state[after, 10]
    sign_changes = np.count_nonzero(np.diff(np.sign(q[np.abs(q) > 1e-4])))
    assert sign_changes >= 3  # and oscillates (the phugoid)


def test_elevator_loe_closed_loop_recovers_within_20_s(lqr_elevator):
    sc = Scenario(
        airspeed_mps=14.0,
        controller=lqr_elevator,
        faults=(Fault('elevator', 'loe', 120.0, 0.5),),
        maneuvers=(),
    )
    f = simulate(sc).raise_for_status()
    theta = _theta_deg(f)
    settled = f.t_s >= 140.0
    disturbed = (f.t_s >= 120.0) & (f.t_s < 140.0)
    assert np.ptp(theta[disturbed]) > 0.05  # the fault is felt
    assert np.ptp(theta[settled]) < 0.02  # and is over by 140 s
    assert np.abs(f.state[settled, 10]).max() < 1e-3  # q back to zero


def test_a_law_on_the_airspeed_needs_one_and_an_unknown_speed_is_refused():
    from swift_control.lqr import design_controller
    from swift_sim.airframe import SWIFT
    from swift_sim.feedback import StateFeedback

    with pytest.raises(ValueError, match='speed feedback must be one of'):
        design_controller('lqr', 15.0, speed='groundspeed')
    law = design_controller('lqr', 15.0, speed='airspeed')
    with pytest.raises(ValueError, match='speed feedback must be one of'):
        StateFeedback(law.K, law.x_ref, law.u_ref, speed='pitot')
    lo, hi = SWIFT.limits()
    for missing in (None, float('nan')):
        with pytest.raises(ValueError, match='feeds back the airspeed'):
            law.command(law.x_ref, lo, hi, missing)
    # the same gains either way; at trim in still air the same command
    inertial = design_controller('lqr', 15.0)
    assert np.array_equal(law.K, inertial.K)
    u_trim = law.x_ref[U]
    assert np.array_equal(
        law.command(law.x_ref, lo, hi, u_trim), inertial.command(law.x_ref, lo, hi)
    )
    # 1 m/s of airspeed lost: the law on the airspeed pitches down, the inertial one cannot see it
    slow = law.command(law.x_ref, lo, hi, u_trim - 1.0)
    assert slow[ELEVATOR] != inertial.command(law.x_ref, lo, hi)[ELEVATOR]
