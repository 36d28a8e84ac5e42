"""The inject_fault request: one result per field, refusals that name the field."""

from __future__ import annotations

import math

import pytest
from swift_msgs_py.faults import Fault

from swift_msgs_py import inject_fault as inj


def test_a_valid_request_is_accepted_for_every_field():
    req, results = inj.validate(
        [('surface', 'elevator'), ('loss_of_effectiveness', 0.5), ('start_time', 120.0)], 10.0
    )
    assert req == Fault('elevator', 'loe', 120.0, 0.5)
    assert len(results) == 3 and all(ok for ok, _ in results)


def test_start_time_absent_means_now_and_an_integer_loe_is_a_number():
    req, _ = inj.validate([('surface', 'aileron'), ('loss_of_effectiveness', 1)], 42.5)
    assert req.start_s == 42.5 and req.value == 1.0


def test_loe_zero_clears():
    req, _ = inj.validate([('surface', 'rudder'), ('loss_of_effectiveness', 0.0)], 0.0)
    assert req.clears


@pytest.mark.parametrize(
    ('params', 'field'),
    [
        ([('surface', 'flap'), ('loss_of_effectiveness', 0.5)], 'surface'),
        ([('surface', 'elevator'), ('loss_of_effectiveness', 1.5)], 'loss_of_effectiveness'),
        ([('surface', 'elevator'), ('loss_of_effectiveness', math.nan)], 'loss_of_effectiveness'),
        ([('surface', 'elevator'), ('loss_of_effectiveness', 'half')], 'loss_of_effectiveness'),
        ([('loss_of_effectiveness', 0.5)], 'surface'),
        ([('surface', 'elevator')], 'loss_of_effectiveness'),
        (
            [('surface', 'elevator'), ('loss_of_effectiveness', 0.5), ('start_time', 3.0)],
            'start_time',
        ),
        ([('surface', 'elevator'), ('loss_of_effectiveness', 0.5), ('colour', 'red')], 'colour'),
        ([('surface', 'elevator'), ('kind', 'melted'), ('loss_of_effectiveness', 0.5)], 'kind'),
        ([('surface', 'elevator'), ('kind', 'hard_over'), ('value', 0.3)], 'value'),
        ([], 'surface'),
    ],
)
def test_a_bad_request_is_refused_everywhere_and_names_the_field(params, field):
    req, results = inj.validate(params, now_s=10.0)
    assert req is None
    assert results and not any(ok for ok, _ in results)
    assert len(results) == max(1, len(params))
    assert all(field in why for _, why in results), results


def test_other_kinds_take_a_value():
    req, _ = inj.validate([('surface', 'aileron'), ('kind', 'stuck'), ('value', math.nan)], 0)
    assert req.kind == 'stuck' and math.isnan(req.value)
    req, _ = inj.validate([('surface', 'aileron'), ('kind', 'hard_over'), ('value', -1)], 0)
    assert req.value == -1.0


def test_request_parameters_round_trip_through_messages():
    params = inj.to_parameters('elevator', 0.5, 120.0)
    got = [(p.name, inj.parameter_value(p.value)) for p in params]
    assert got == [('surface', 'elevator'), ('loss_of_effectiveness', 0.5), ('start_time', 120.0)]


TRAVEL = {s: (-0.44, 0.44) for s in ('elevator', 'aileron', 'rudder')}


@pytest.mark.parametrize(
    ('params', 'field', 'words'),
    [
        ([('kind', 'stuck'), ('value', 1e6)], 'value', 'within the surface travel -0.44..0.44'),
        ([('kind', 'stuck'), ('value', -0.5)], 'value', 'within the surface travel'),
        ([('kind', 'bias'), ('value', 1e300)], 'value', 'within +-0.88 rad'),
        (
            [('loss_of_effectiveness', 0.5), ('start_time', 1e300)],
            'start_time',
            'after the flight',
        ),
    ],
)
def test_a_fault_the_aircraft_cannot_have_is_refused_with_the_range(params, field, words):
    req, results = inj.validate([('surface', 'elevator'), *params], 0.0, TRAVEL, 180.0)
    assert req is None
    why = inj.refusal_reason([r for _, r in results])
    assert why.startswith(field) and words in why, why
    # inside the travel, the same kinds are accepted
    ok, _ = inj.validate([('surface', 'elevator'), ('kind', 'stuck'), ('value', 0.1)], 0.0, TRAVEL)
    assert ok is not None and ok.value == 0.1


def test_a_huge_string_is_not_echoed_back():
    req, results = inj.validate([('surface', 'x' * 8_000_000), ('loss_of_effectiveness', 0.5)], 0)
    assert req is None and max(len(r) for _, r in results) < 300
    assert '8000002 characters' in inj.refusal_reason([r for _, r in results])


def test_a_scenario_refuses_a_stuck_surface_past_its_stop():
    from swift_sim.scenario import Scenario

    with pytest.raises(ValueError, match='within the surface travel'):
        Scenario(faults=(Fault('elevator', 'stuck', 10.0, 1e6),))
