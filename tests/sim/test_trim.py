"""Trim: residuals at machine precision, figures beside the paper's, bad input refused."""

import numpy as np
import pytest
from swift_fdi.paper.report import paper_results
from swift_sim.dynamics import state_derivative
from swift_sim.trim import trim


@pytest.mark.parametrize('airspeed', [14.0, 15.0, 18.0])
def test_trim_residuals_below_1e_6(airspeed):
    tp = trim(airspeed)
    f = state_derivative(tp.x, tp.u)
    assert np.max(np.abs(f[3:])) < 1e-6  # forces and moments balance
    assert abs(f[2]) < 1e-6  # level: no climb rate
    assert f[0] == pytest.approx(airspeed, rel=1e-9)  # flying north at the trim airspeed


def test_trim_elevator_next_to_paper(trim_cruise, trim_slow):
    # open loop the paper trims at +1.476 deg; our coefficient set gives a few tenths more
    assert 1.0 < trim_cruise.elevator_deg < 2.0
    # the closed-loop operating point trims trailing edge up, like the paper's -10.824 deg
    assert trim_slow.elevator_deg < 0
    assert 0.3 < trim_cruise.throttle < 0.9
    paper = paper_results()['flight']['trim_elevator_deg_open_loop']  # the shipped copy
    assert abs(trim_cruise.elevator_deg - paper) < 0.5


def test_faster_flight_needs_less_alpha_and_more_down_elevator():
    slow, fast = trim(14.0), trim(20.0)
    assert fast.alpha_rad < slow.alpha_rad
    assert fast.elevator_deg > slow.elevator_deg


@pytest.mark.parametrize(
    ('kwargs', 'field'),
    [
        ({'airspeed_mps': -3.0}, 'airspeed_mps'),
        ({'airspeed_mps': float('nan')}, 'airspeed_mps'),
        ({'altitude_m': 0.0}, 'altitude_m'),
        ({'gamma_rad': 2.0}, 'gamma_rad'),
    ],
)
def test_bad_trim_input_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        trim(**kwargs)


def test_below_stall_speed_has_no_trim():
    with pytest.raises(ValueError, match='no trim'):
        trim(9.0)
