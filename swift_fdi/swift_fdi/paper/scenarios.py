"""The paper's flights (Sections 2.3 and 4): 180 s, a fault at 120 s, open or closed loop.

Open loop: trim at 15 m/s, inputs held at trim, calm air; the LOE on the trim deflection makes
the aircraft depart from trim (the paper's Figures 6-9). Closed loop: the paper's elevator LQR
(:func:`swift_control.lqr.design_controller` ``'elevator'``) at the second operating point.

Aileron flights differ from the paper by necessity: our airframe trims at 0 deg aileron (as the
paper's) and has no rolling asymmetry, so an LOE on a still aileron changes nothing, and any
open-loop roll input diverges through the spiral mode. The aileron flights therefore close the
lateral loop (``'lateral'`` LQR, the elevator stays at trim as in the paper), fly aileron
doublets every 20 s and light turbulence, so that the aileron moves and its LOE shows.

Samples: 210 Hz physics and a 21 Hz record give 3,780 samples per 180 s flight, the size the
paper's tables imply (test sets of 765-837 samples = 20%).
"""

from __future__ import annotations

import math

from swift_control.lqr import design_controller
from swift_sim.actuators import Fault
from swift_sim.excitation import periodic
from swift_sim.imu import ImuModel
from swift_sim.scenario import (
    CLOSED_LOOP_SPEED_MPS,
    CRUISE_SPEED_MPS,
    PAPER_DURATION_S,
    PAPER_FAULT_TIME_S,
    Scenario,
)

PAPER_SAMPLE_RATE_HZ = 21.0
PAPER_PHYSICS_RATE_HZ = 210.0
#: The paper's noise test (Section 4.5).
PAPER_SNR_DB = 20.0


def aileron_doublets(duration_s: float) -> tuple:
    """Aileron doublets (3 deg, 1 s pulses) every 20 s from 15 s: what makes an aileron LOE
    observable (see the module docstring)."""

    return periodic('aileron', 'doublet', 20.0, duration_s, math.radians(3.0), 1.0, 15.0)


def paper_scenario(
    surface: str = 'elevator',
    loe: float = 0.5,
    closed_loop: bool = False,
    fault_time_s: float = PAPER_FAULT_TIME_S,
    duration_s: float = PAPER_DURATION_S,
    output_rate_hz: float = 50.0,
    physics_rate_hz: float = 200.0,
    snr_db: float | None = None,
    seed: int = 0,
    airspeed_mps: float | None = None,
    imu: ImuModel | None = None,
    **changes,
) -> Scenario:
    """One of the paper's flights; ``airspeed_mps`` moves the trim point (and the closed
    loop's design point) off the paper's; ``imu`` replaces the SNR noise model; ``changes``
    override other Scenario fields."""
    faults = (Fault(surface, 'loe', fault_time_s, loe),) if loe > 0 else ()
    loop = 'closed' if closed_loop else 'open'
    control_rate_hz = physics_rate_hz / round(physics_rate_hz / 50.0)
    if airspeed_mps is None:
        airspeed_mps = CLOSED_LOOP_SPEED_MPS if closed_loop else CRUISE_SPEED_MPS
    airspeed = airspeed_mps
    controller = (
        design_controller('elevator', airspeed, rate_hz=control_rate_hz) if closed_loop else None
    )
    fields = {
        'duration_s': duration_s,
        'physics_rate_hz': physics_rate_hz,
        'output_rate_hz': output_rate_hz,
        'airspeed_mps': airspeed,
        'faults': faults,
        'maneuvers': (),
        'turbulence': 'none',
        'imu': ImuModel(snr_db=snr_db) if imu is None else imu,
        'seed': seed,
        'controller': controller,
        'name': f'{surface}_loe{round(loe * 100):02d}_{loop}_loop',
    }
    if surface == 'aileron':
        fields['controller'] = design_controller('lateral', airspeed, rate_hz=control_rate_hz)
        fields['maneuvers'] = aileron_doublets(duration_s)
        fields['turbulence'] = 'light'
    fields.update(changes)
    return Scenario(**fields)


def paper_flight_scenario(surface: str, loe: float, **kw) -> Scenario:
    """A paper flight sampled as the paper's tables imply (21 Hz, 3,780 samples in 180 s)."""
    return paper_scenario(
        surface,
        loe,
        output_rate_hz=PAPER_SAMPLE_RATE_HZ,
        physics_rate_hz=PAPER_PHYSICS_RATE_HZ,
        **kw,
    )
