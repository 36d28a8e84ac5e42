"""Shared fixtures: trim points and designed controllers are computed once per session; two
small fitted models for the artifact tests."""

from __future__ import annotations

import numpy as np
import pytest
from swift_control.lqr import design_controller
from swift_fdi.learn.svm import SVMClassifier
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


@pytest.fixture(scope='session')
def models():
    rng = np.random.default_rng(5)
    X = np.vstack([rng.normal(0, 1, (80, 6)), rng.normal(1, 1, (80, 6))])
    y = np.repeat([0, 1], 80)
    return {name: SVMClassifier(sigma=2.0).fit(X, y) for name in ('elevator', 'isolator')}, X
