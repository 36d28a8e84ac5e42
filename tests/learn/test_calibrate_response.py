"""The control-response calibration on simulated flights: a 50 % elevator LOE is caught
and a nominal flight stays quiet."""

from __future__ import annotations

import pytest
from swift_fdi.core.control_response import PARAMS_FILE, SIL_CHANNELS, load_params, pairs_of
from swift_fdi.core.posterior import SHIPPED_MODEL_DIR
from swift_fdi.core.residual import (
    ResponseMonitor,
    first_alarm,
)
from swift_fdi.learn.calibrate_response import flight_scores, simulated_flights
from swift_fdi.offline.batch import stream_filter_batch
from swift_sim.actuators import Fault


def test_sil_elevator_loe_is_caught_in_under_a_second_and_nominal_raises_nothing():
    """Calm air, seeds the calibration (400-405) never saw."""
    params = load_params(SHIPPED_MODEL_DIR / PARAMS_FILE)
    faulty = simulated_flights([600], [Fault('elevator', 'loe', 120.0, 0.5)])[0]
    nominal = simulated_flights([602])[0]
    k = first_alarm(flight_scores(faulty, params), params.threshold, params.persistence)
    assert k is not None and 120.0 <= faulty.t_s[k] <= 121.0
    assert (
        first_alarm(flight_scores(nominal, params), params.threshold, params.persistence) is None
    )
    # the node's class on the same samples, sample by sample: the same alarm
    filtered, _ = stream_filter_batch(faulty.t_s, faulty.imu)
    pairs = pairs_of(faulty.command, filtered)
    mon = ResponseMonitor(SIL_CHANNELS, params)
    for i, t in enumerate(faulty.t_s.tolist()):
        mon.update(t, {n: (u[i], y[i]) for n, (u, y) in pairs.items()})
    assert mon.fault_detected_at_s == pytest.approx(faulty.t_s[k])
