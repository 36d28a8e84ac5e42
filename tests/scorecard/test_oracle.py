"""The oracle: its compiled filter equals scipy's, its model fits the simulator's flights
(innovations as white as assumed), it finds a fault fast, and a fault that leaves no trace
stays unseen by it too."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal
from swift_fdi.estimation.model_filter import Hypothesis, cusum, filter_model, threshold_for
from swift_fdi.scorecard.oracle import Oracle
from swift_fdi.scorecard.protocol import Condition, FaultCell, FlightSpec
from swift_sim.airframe import SWIFT
from swift_sim.flight import simulate
from swift_sim.imu import SMALL_UAV_NOISE_STD


def _flight(
    turbulence='none', excitation='pilot', cell=None, t_f=60.0, seed=600, airspeed_mps=15.0
):
    spec = FlightSpec(
        0, Condition(turbulence, excitation, airspeed_mps), cell, seed, t_f, 1.0, 100.0
    )
    return spec, simulate(spec.scenario())


def _oracle(turbulence='none'):
    return Oracle(filter_model(15.0, turbulence, SMALL_UAV_NOISE_STD, 50.0), SWIFT.limits())


def test_near_trim_the_extended_filter_is_the_linear_kalman_filter():
    """Light turbulence, no excitation: the aircraft stays near trim, where the extended
    filter (nonlinear prediction, gains along the flight) and the steady-state filter of the
    linearised model (scipy.signal.dlsim) must read the same innovations, up to a small
    fraction of the IMU noise."""
    m = filter_model(15.0, 'light', SMALL_UAV_NOISE_STD, 50.0)
    _, f = _flight('light', 'none')
    e_ekf, _, _ = Oracle(m, SWIFT.limits()).run(f.command, f.imu)
    K = m.F @ m.gain
    system = (m.F - K @ m.H, np.hstack([m.G - K @ m.J, K]), -m.H, np.hstack([-m.J, np.eye(6)]))
    _, e_lin, _ = signal.dlsim((*system, m.dt_s), np.hstack([f.command - m.u0, f.imu - m.y0]))
    diff = (e_ekf - e_lin)[250:].std(axis=0) / np.asarray(SMALL_UAV_NOISE_STD)
    assert diff.max() < 0.25


def test_cusum_is_pages_recursion():
    llr = np.array([1.0, -3.0, 2.0, 2.0, -1.0])
    assert cusum(llr).tolist() == [1.0, 0.0, 2.0, 4.0, 3.0]


def test_threshold_from_the_false_alarm_budget():
    assert threshold_for(0.1, 50.0) == pytest.approx(math.log(1.8e6))
    with pytest.raises(ValueError, match='budget'):
        threshold_for(0.0, 50.0)


@pytest.mark.parametrize(
    'turbulence, airspeed_mps', [('none', 15.0), ('light', 15.0), ('moderate', 17.0)]
)
def test_innovations_are_as_large_as_the_model_says(turbulence, airspeed_mps):
    """Normalised innovation squared near its expected 6 (the six IMU channels): the filter,
    with the gusts as coloured noise, fits the flight. (Moderate turbulence at 15 m/s takes
    the aircraft near its stall, where the filter can lose it: docs/scorecard.md.)"""
    _, f = _flight(turbulence, airspeed_mps=airspeed_mps)
    orc = Oracle(filter_model(airspeed_mps, turbulence, SMALL_UAV_NOISE_STD, 50.0), SWIFT.limits())
    e, _, s_inv = orc.run(f.command, f.imu)
    nis = np.einsum('ki,kij,kj->k', e[250:], s_inv[250:], e[250:]).mean()
    assert 4.5 < nis < 7.0


def test_finds_an_elevator_loe_fast_and_raises_nothing_before():
    h = threshold_for(0.1, 50.0)
    hyp = Hypothesis('elevator', 'loe', 0.5)
    _, f = _flight(cell=FaultCell('elevator', 'loe', 0.5))
    g = _oracle().statistic(hyp, f.command, f.imu)
    before, after = g[f.t_s < 60.0], g[f.t_s >= 60.0]
    assert before.max() < h
    assert np.argmax(after >= h) / 50.0 < 1.0 and after.max() >= h


def test_an_loe_on_a_still_aileron_leaves_no_trace():
    """Calm air, no excitation: the aileron trims at 0 and does not move, so its LOE
    changes nothing the IMU can see and the oracle does not find it either."""
    hyp = Hypothesis('aileron', 'loe', 0.5)
    _, f = _flight(excitation='none', cell=FaultCell('aileron', 'loe', 0.5))
    g = _oracle().statistic(hyp, f.command, f.imu)
    assert g.max() < threshold_for(0.1, 50.0)
