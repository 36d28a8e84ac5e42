"""Shared fixtures: trim points and designed controllers are computed once per session."""

from __future__ import annotations

import pytest
from swift_control.lqr import design_controller
from swift_sim.scenario import CLOSED_LOOP_SPEED_MPS, CRUISE_SPEED_MPS
from swift_sim.trim import trim


@pytest.fixture(scope='session')
def trim_cruise():
    return trim(CRUISE_SPEED_MPS)


@pytest.fixture(scope='session')
def trim_slow():
    return trim(CLOSED_LOOP_SPEED_MPS)


@pytest.fixture(scope='session')
def lqr():
    return design_controller('lqr', CLOSED_LOOP_SPEED_MPS)


@pytest.fixture(scope='session')
def lqr_elevator():
    return design_controller('elevator', CLOSED_LOOP_SPEED_MPS)
