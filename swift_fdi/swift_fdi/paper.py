"""The paper's flights (Sections 2.3 and 4): 180 s, a fault at 120 s, open or closed loop.

Open loop: trim at 15 m/s, inputs held at trim, calm air, the LOE on the trim deflection makes
the aircraft depart from trim (the paper's Figures 6-9). Closed loop: the paper's elevator LQR
(:func:`swift_control.lqr.design_controller` ``'elevator'``) at the second operating point.
"""

from __future__ import annotations

from swift_control.lqr import design_controller
from swift_sim.actuators import Fault
from swift_sim.scenario import (
    CLOSED_LOOP_SPEED_MPS,
    CRUISE_SPEED_MPS,
    PAPER_DURATION_S,
    PAPER_FAULT_TIME_S,
    Scenario,
)


def paper_scenario(
    surface: str = 'elevator',
    loe: float = 0.5,
    closed_loop: bool = False,
    fault_time_s: float = PAPER_FAULT_TIME_S,
    duration_s: float = PAPER_DURATION_S,
    output_rate_hz: float = 50.0,
    seed: int = 0,
    **changes,
) -> Scenario:
    """One of the paper's flights; ``changes`` override other Scenario fields."""
    faults = (Fault(surface, 'loe', fault_time_s, loe),) if loe > 0 else ()
    loop = 'closed' if closed_loop else 'open'
    fields = {
        'duration_s': duration_s,
        'output_rate_hz': output_rate_hz,
        'airspeed_mps': CLOSED_LOOP_SPEED_MPS if closed_loop else CRUISE_SPEED_MPS,
        'faults': faults,
        'maneuvers': (),
        'turbulence': 'none',
        'seed': seed,
        'controller': design_controller('elevator', CLOSED_LOOP_SPEED_MPS)
        if closed_loop
        else None,
        'name': f'{surface}_loe{round(loe * 100):02d}_{loop}_loop',
    }
    fields.update(changes)
    return Scenario(**fields)
