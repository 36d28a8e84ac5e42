"""Garbage from the sensor is a sensor fault, never an actuator alarm: the offline graph (the
nodes' rules) on a nominal flight whose IMU goes beyond its range, dies (all zero) or
freezes raises no detector, isolator or control-response ERROR."""

from __future__ import annotations

import numpy as np
import pytest
from swift_fdi.core.control_response import PARAMS_FILE, load_params
from swift_fdi.core.posterior import SHIPPED_MODEL_DIR, load_posterior
from swift_fdi.offline.pipeline import run_offline
from swift_msgs_py.levels import ERROR


@pytest.fixture(scope='module')
def nominal():
    from swift_fdi.learn.calibrate_response import simulated_flights

    return simulated_flights([612], duration_s=90.0)[0]  # calm air


def _run(flight, imu):
    detectors = {s: load_posterior(SHIPPED_MODEL_DIR, s) for s in ('elevator', 'aileron')}
    return run_offline(
        flight.t_s,
        imu,
        detectors,
        load_posterior(SHIPPED_MODEL_DIR, 'isolator'),
        demand=(flight.t_s, flight.command),
        response_params=load_params(SHIPPED_MODEL_DIR / PARAMS_FILE),
    )


@pytest.mark.parametrize(
    'garbage',
    [
        lambda x: x * 1e6,  # huge finite values
        lambda x: np.zeros_like(x),  # a dead sensor
        lambda x: np.tile(x[:1], (len(x), 1)),  # a frozen driver
        lambda x: x + [0, 0, 0, 1e3, 0, 0],  # a gyro beyond its full scale
    ],
)
def test_garbage_raises_no_actuator_alarm(nominal, garbage):
    imu = nominal.imu.copy()
    seg = (nominal.t_s >= 40.0) & (nominal.t_s < 50.0)
    imu[seg] = garbage(imu[seg])
    clean = _run(nominal, nominal.imu)
    dirty = _run(nominal, imu)
    for name in ('elevator', 'aileron', 'isolation', 'control_response'):
        assert not (clean.level[name] == ERROR).any()  # a flight without alarms ...
        assert not (dirty.level[name] == ERROR).any(), name  # ... stays without
    assert dirty.dropped >= seg.sum() - 25  # all of it, but for a frozen run's first samples
