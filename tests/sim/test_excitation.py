"""The active mode's multisine: its peak is the amplitude asked for, it starts from zero and
fades in, it survives a scenario's round trip, bad values are refused, and in a flight it moves
the surfaces it is on and no other."""

from __future__ import annotations

import math

import numpy as np
import pytest
from swift_sim.airframe import SURFACES
from swift_sim.excitation import (
    ACTIVE_AMPLITUDE_RAD,
    MULTISINE_BASE_HZ,
    Multisine,
    active_maneuvers,
    default_maneuvers,
    excitation_signal,
)
from swift_sim.flight import simulate
from swift_sim.scenario import Scenario


def test_peak_is_the_amplitude_and_it_fades_in_from_zero():
    m = Multisine('aileron', (7, 11, 15, 19), math.radians(0.8), start_s=5.0)
    t = np.arange(0.0, 60.0, 1e-3)
    x = m.signal(t)
    assert np.abs(x).max() == pytest.approx(math.radians(0.8), rel=1e-3)
    assert not x[t < 5.0].any()
    assert np.abs(np.diff(x)).max() < 0.01 * math.radians(0.8)  # no step, at the start either
    # periodic after the ramp: 1 / MULTISINE_BASE_HZ apart the signal repeats
    k = round(1.0 / MULTISINE_BASE_HZ / 1e-3)
    later = t > 7.0
    np.testing.assert_allclose(x[later][:-k], x[later][k:], atol=1e-12)
    # its tones are the harmonics asked for, nothing else
    tail = x[(t >= 10.0) & (t < 50.0)]
    spec = np.abs(np.fft.rfft(tail)) / len(tail)
    freqs = np.fft.rfftfreq(len(tail), 1e-3)
    strong = set(np.round(freqs[spec > 0.1 * spec.max()] / MULTISINE_BASE_HZ).astype(int))
    assert strong == {7, 11, 15, 19}


def test_a_scenario_with_the_active_mode_round_trips():
    sc = Scenario(duration_s=30.0, maneuvers=active_maneuvers(30.0))
    back = Scenario.from_dict(sc.to_dict())
    assert back.maneuvers == sc.maneuvers
    t = np.arange(0.0, 30.0, 0.005)
    np.testing.assert_array_equal(
        excitation_signal(back.maneuvers, t), excitation_signal(sc.maneuvers, t)
    )


@pytest.mark.parametrize(
    'kwargs, word',
    [
        ({'surface': 'canard'}, 'surface'),
        ({'surface': 'elevator', 'harmonics': ()}, 'harmonics'),
        ({'surface': 'elevator', 'amplitude': math.nan}, 'finite'),
        ({'surface': 'elevator', 'start_s': -1.0}, '>= 0'),
    ],
)
def test_bad_values_are_refused(kwargs, word):
    with pytest.raises(ValueError, match=word):
        Multisine(**kwargs)


def test_in_a_flight_it_moves_the_elevator_and_aileron_and_stays_small():
    from swift_control.lqr import design_controller

    ctl = design_controller('lqr', 15.0)
    kw = dict(duration_s=40.0, airspeed_mps=15.0, controller=ctl, seed=673)
    pilot = simulate(Scenario(maneuvers=default_maneuvers(40.0), **kw)).raise_for_status()
    active = simulate(Scenario(maneuvers=active_maneuvers(40.0), **kw)).raise_for_status()
    diff = active.command - pilot.command
    for s in ('elevator', 'aileron'):
        # the surface moves by the multisine (0.5 degree RMS), less the controller's answer
        assert diff[:, SURFACES.index(s)].std() > 0.1 * ACTIVE_AMPLITUDE_RAD
    assert not diff[:, SURFACES.index('throttle')].any()
    # the attitude it adds is small beside the pilot's inputs: below 1 degree at any time
    from swift_sim.dynamics import PHI, THETA

    for i in (THETA, PHI):
        assert np.abs(active.state[:, i] - pilot.state[:, i]).max() < math.radians(1.0)
