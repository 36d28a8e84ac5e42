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
