"""The scorecard's protocol: campaign seeds never meet training, calibration or threshold
seeds; bad names and budgets are refused; the standard run is as big as promised."""

from __future__ import annotations

import pytest
from swift_fdi.scorecard.protocol import (
    QUICK,
    SCORING_SEED_MIN,
    STANDARD,
    Protocol,
    reserved_seeds,
)


@pytest.mark.parametrize('protocol', [STANDARD, QUICK, STANDARD.with_(seed_base=5_000_000)])
def test_campaign_seeds_are_disjoint_from_every_training_seed(protocol):
    seeds = [s.seed for s in protocol.flights()]
    reserved = reserved_seeds()
    assert max(reserved) < SCORING_SEED_MIN <= min(seeds)
    assert not set(seeds) & reserved
    assert len(set(seeds)) == len(seeds)


def test_a_seed_base_in_the_training_range_is_refused():
    with pytest.raises(ValueError, match='training, calibration'):
        STANDARD.with_(seed_base=101)


@pytest.mark.parametrize(
    'change, word',
    [
        ({'turbulence': ('gale',)}, 'turbulence'),
        ({'kinds': ('jam',)}, 'kinds'),
        ({'nominal_hours': 0.0}, 'hours'),
        ({'excitation': ()}, 'excitation'),
        ({'speed_feedback': 'pitot'}, 'speed feedback'),
    ],
)
def test_unknown_names_and_empty_budgets_are_refused(change, word):
    with pytest.raises(ValueError, match=word):
        Protocol(**change)


def test_standard_campaign_covers_the_grid_and_twenty_hours():
    flights = STANDARD.flights()
    nominal_h = sum(s.duration_s for s in flights if s.cell is None) / 3600
    assert nominal_h >= 20.0
    assert len(STANDARD.conditions()) == 12 and len(STANDARD.cells()) == 18
    times = [s.fault_time_s for s in flights if s.cell is not None]
    assert 60.0 <= min(times) and max(times) <= 150.0
    assert flights == STANDARD.flights()  # the same campaign every time
    kinds = {
        (s.cell.kind, s.fault().value > 0) for s in flights if s.cell and s.cell.kind == 'bias'
    }
    assert kinds == {('bias', True), ('bias', False)}  # both signs drawn


def test_active_flights_are_the_pilot_flights_again_with_the_multisine():
    from swift_sim.excitation import Multisine

    both = QUICK.with_(excitation=('pilot', 'active'))
    specs = both.flights()
    passive = [s for s in specs if s.condition.excitation != 'active']
    active = [s for s in specs if s.condition.excitation == 'active']
    assert passive == QUICK.flights()  # adding the active mode changes no other flight
    assert [s.index for s in specs] == list(range(len(specs)))
    assert len(active) == len(passive)
    for p, a in zip(passive, active, strict=True):
        assert (p.seed, p.cell, p.fault_time_s, p.sign) == (a.seed, a.cell, a.fault_time_s, a.sign)
        assert a.condition.turbulence == p.condition.turbulence
    pilot_m, active_m = passive[0].scenario().maneuvers, active[0].scenario().maneuvers
    extra = [m for m in active_m if m not in pilot_m]
    assert {m.surface for m in extra} == {'elevator', 'aileron'}
    assert all(isinstance(m, Multisine) for m in extra)
    # the standard run's flights stay what they were when the active mode is added
    std = STANDARD.flights()
    assert STANDARD.with_(excitation=('none', 'pilot', 'active')).flights()[: len(std)] == std


@pytest.mark.parametrize(
    'change, word',
    [
        ({'excitation': ('none', 'active')}, 'needs pilot'),
        ({'airspeeds_mps': (0.0,)}, 'airspeeds'),
    ],
)
def test_active_without_pilot_and_a_bad_airspeed_are_refused(change, word):
    with pytest.raises(ValueError, match=word):
        Protocol(**change)


def test_the_speed_feedback_reaches_every_flights_controller_and_only_it_changes():
    """``speed_feedback='airspeed'``: the same flights (seeds, faults, fault times), each with
    the LQR on the airspeed; the standard run's stays inertial."""
    quick = Protocol(turbulence=('moderate',), airspeeds_mps=(15.0,), nominal_hours=0.2)
    pitot = quick.with_(speed_feedback='airspeed')
    a, b = quick.flights(), pitot.flights()
    assert [(f.seed, f.cell, f.fault_time_s) for f in a] == [
        (f.seed, f.cell, f.fault_time_s) for f in b
    ]
    assert {f.scenario().controller.speed for f in a[:3]} == {'inertial'}
    assert {f.scenario().controller.speed for f in b[:3]} == {'airspeed'}
    assert 'airspeed speed feedback' in pitot.to_dict()['controller']
