"""Shared fixtures: trim points and designed controllers are computed once per session; two
small fitted models for the artifact tests. Which tests bring up ROS 2 (the ``ros`` marker)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from swift_control.lqr import design_controller
from swift_fdi.learn.svm import SVMClassifier
from swift_sim.scenario import CLOSED_LOOP_SPEED_MPS, CRUISE_SPEED_MPS
from swift_sim.trim import trim

#: Test files that bring up ROS 2 nodes over DDS with deadlines (launched graphs, a node's
#: process): marked ``ros``. ``make test`` runs the other tests first, on both cores (``pytest
#: -n 2 -m "not ros"``), then these alone, one after another (``-m ros``): a live graph flies in
#: real time, and beside a campaign using both cores it lost the deadlines its tests set (a
#: command-line call took 22 s, the flight passed its fault). The colcon build test
#: (test_packaging.py) starts one node and waits up to 60 s for its first status, no flight:
#: it runs with the others, where its minute of building overlaps them.
ROS_FILES = ('msgs/test_spin_node.py', 'nodes/')


def pytest_collection_modifyitems(config, items):
    """Mark the tests of :data:`ROS_FILES` ``ros``."""
    root = Path(__file__).parent
    for item in items:
        rel = Path(item.fspath).relative_to(root).as_posix()
        if any(rel.startswith(f) for f in ROS_FILES):
            item.add_marker(pytest.mark.ros)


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
