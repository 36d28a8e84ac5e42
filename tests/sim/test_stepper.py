"""The stepped simulator (the node's) equals the batch one, and faults change in flight."""

from __future__ import annotations

import math

import numpy as np
import pytest


@pytest.mark.parametrize('speed', ['inertial', 'airspeed'])
def test_stepped_flight_equals_the_batch_simulation(speed):
    """The node's stepper under the Python law (the controller node's) flies the compiled
    kernel's flight, on either forward-speed feedback (the airspeed: the stepper's pitot)."""
    from swift_control.lqr import design_controller
    from swift_sim.actuators import Fault
    from swift_sim.airframe import SWIFT
    from swift_sim.flight import simulate
    from swift_sim.imu import SMALL_UAV_NOISE_STD, ImuModel
    from swift_sim.scenario import Scenario
    from swift_sim.stepper import FlightStepper

    lqr = design_controller('lqr', 14.0, speed=speed)
    sc = Scenario(
        duration_s=20.0,
        airspeed_mps=14.0,
        faults=(Fault('elevator', 'loe', 10.0, 0.5),),
        turbulence='light',
        imu=ImuModel(noise_std=SMALL_UAV_NOISE_STD),
        seed=3,
        controller=lqr,
    )
    ref = simulate(sc)
    st = FlightStepper(sc)
    lo, hi = SWIFT.limits()
    rows, clean = [], []
    while not st.finished:
        s = st.step(lqr.command(st.x, lo, hi, st.airspeed_mps))
        rows.append(s.imu)
        clean.append(s.imu_clean)
    assert len(rows) == len(ref)
    assert np.abs(np.array(clean) - ref.imu_clean).max() < 1e-9
    assert np.abs(np.array(rows) - ref.imu).max() < 1e-9
    with pytest.raises(RuntimeError, match='over'):
        st.step(None)


def test_stepper_faults_can_change_in_flight():
    from swift_sim.actuators import Fault
    from swift_sim.imu import ImuModel
    from swift_sim.scenario import Scenario
    from swift_sim.stepper import FlightStepper

    st = FlightStepper(Scenario(duration_s=2.0, maneuvers=(), imu=ImuModel(noise_std=(0,) * 6)))
    st.set_fault(Fault('elevator', 'loe', 0.5, 0.5))
    assert [f.surface for f in st.faults()] == ['elevator']
    s = None
    while st.t_s < 1.0:
        s = st.step(None)
    assert s.fault_active[0] and s.actual[0] == pytest.approx(0.5 * st.u_trim[0], rel=0.05)
    st.set_fault(Fault('elevator', 'loe', 1.0, 0.0))  # LOE 0 clears
    assert st.faults() == []
    with pytest.raises(ValueError, match='command'):
        st.step(np.array([0.0, math.nan, 0, 0]))
