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
def flights():
    from swift_fdi.learn.calibrate_response import simulated_flights

    seeds = (612, 622)  # calm air
    return dict(zip(seeds, simulated_flights(list(seeds), duration_s=90.0), strict=True))


@pytest.fixture(scope='module')
def nominal(flights):
    return flights[612]


def _run(flight, imu, t_s=None):
    detectors = {s: load_posterior(SHIPPED_MODEL_DIR, s) for s in ('elevator', 'aileron')}
    return run_offline(
        flight.t_s if t_s is None else t_s,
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


@pytest.mark.parametrize('seed', [612, 622])
@pytest.mark.parametrize('shift', ['twice', 'back'])
def test_bad_stamps_on_every_other_sample_raise_no_actuator_alarm(flights, shift, seed):
    """Every other sample of 10 s stamped like the one before, or 0.5 s back: the filter
    refuses them, and the control-response monitor, whose models see the spacing change,
    restarts instead of reading a changed response (before, it read one: bench/robustness.py).
    The detectors see a mean over half its window, noisier than their models know, and give
    no verdict on it (WARN): on flight 622 the elevator SVM confirmed a fault on it before."""
    nominal = flights[seed]
    t = nominal.t_s.copy()
    seg = np.flatnonzero((t >= 40.0) & (t < 50.0))
    if shift == 'twice':
        t[seg[1::2]] = t[seg[0::2]][: len(seg[1::2])]
    else:
        t[seg[1::2]] -= 0.5
    dirty = _run(nominal, nominal.imu, t)
    assert dirty.dropped == len(seg[1::2])
    for name in ('elevator', 'aileron', 'isolation', 'control_response'):
        assert not (dirty.level[name] == ERROR).any(), name
    assert dirty.response.restarts == 2
    thin = [e for e in dirty.events if 'holds 13 of its 25 samples' in e.status.message]
    assert thin and all(40.0 < e.t_s < 50.5 for e in thin)
    assert dirty.detectors['elevator'].thin > 0.8 * len(seg[0::2])
