"""A stream that loses a fifth of its samples, as a loaded live graph's does: the detectors
see the same flight as on the whole stream. Before the filter's window and the persistence
were held in time, the aileron SVM took the nominal doublets of such a stream for faults
(``studies/sample_loss.py`` measures it over many flights)."""

from __future__ import annotations

import numpy as np
import pytest


def _flight(fault):
    from swift_control.lqr import design_controller
    from swift_sim.actuators import Fault
    from swift_sim.excitation import default_maneuvers
    from swift_sim.flight import simulate
    from swift_sim.imu import SMALL_UAV_NOISE_STD, ImuModel
    from swift_sim.scenario import CRUISE_SPEED_MPS, Scenario

    return simulate(
        Scenario(
            duration_s=60.0,
            maneuvers=default_maneuvers(60.0, lateral=True),  # the simulator node's default
            turbulence='none',
            seed=601,
            imu=ImuModel(noise_std=SMALL_UAV_NOISE_STD),
            faults=(Fault(fault, 'loe', 40.0, 0.5),) if fault else (),
            controller=design_controller('lqr', CRUISE_SPEED_MPS),
        )
    )


def _run(f, keep=None):
    from swift_fdi.core.posterior import SHIPPED_MODEL_DIR
    from swift_fdi.offline.pipeline import run_offline
    from swift_fdi.scorecard.campaign import _models

    detectors, isolator, _ = _models(str(SHIPPED_MODEL_DIR))  # loaded once, digest-checked
    keep = np.ones(len(f.t_s), dtype=bool) if keep is None else keep
    # a calm flight, and the detectors told so (their alarm rule is calm air's)
    return run_offline(
        f.t_s[keep], f.imu[keep], detectors, isolator, latch=False, turbulence='none'
    ).detectors


@pytest.mark.parametrize('fault', [None, 'elevator'])
def test_with_a_fifth_of_the_samples_lost_the_detectors_decide_as_on_the_whole_stream(fault):
    f = _flight(fault)
    whole = _run(f)
    # on the whole stream: the elevator LOE found 2 s after it, nothing else
    assert whole['aileron'].alarms == 0
    assert (whole['elevator'].fault_detected_at_s is not None) == (fault == 'elevator')
    rng = np.random.default_rng(5)
    for _ in range(5):
        lossy = _run(f, rng.random(len(f.t_s)) >= 0.2)
        assert lossy['aileron'].alarms == 0, lossy['aileron'].fault_detected_at_s
        if fault is None:
            assert lossy['elevator'].alarms == 0
        else:
            # found within a few seconds of the whole stream's alarm: after the fault the
            # posterior flickers about the threshold, and which of its runs lasts the rule's
            # 0.7 s (calm air's, 35 samples, since 2026-12-22; 0.5 s before, when 2.5 s held)
            # depends on the samples kept (2.52 s in one of these five draws)
            at = lossy['elevator'].fault_detected_at_s
            assert at is not None and abs(at - whole['elevator'].fault_detected_at_s) < 3.0
