"""LQR design of the SWIFT controllers, as the paper's Section 2.2.

Longitudinal (the paper's loop): ``delta_e = delta_e_trim - K_lon (x_lon - x_lon_trim)`` on
``x_lon = [u, w, q, theta]``. Lateral-directional (beyond the paper, so that long closed-loop
flights stay up: the open-loop spiral mode diverges): ``[delta_a, delta_r] = -K_lat x_lat`` on
``x_lat = [v, p, r, phi]``. Throttle stays at trim.

Weights by Bryson's rule, ``Q = diag(1 / dx_max^2)``, ``R = diag(1 / du_max^2)``, with the
largest acceptable excursions below (SI units).

The gain is python-control's ``lqr`` computed the way it computes it without slycot: the
Riccati solution of scipy's ``solve_continuous_are``, ``K = R^-1 B^T X``, the eigenvalues of
``A - B K`` (tests/control/test_lqr.py checks the two equal). Importing python-control costs
3.6 s here (it loads scipy.signal and matplotlib), paid at every start of the controller
node and of every process that designs a loop.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from scipy import linalg
from swift_sim.airframe import AILERON, ELEVATOR, RUDDER, SURFACES, SWIFT, Airframe
from swift_sim.dynamics import N_STATES
from swift_sim.feedback import CONTROL_RATE_HZ, StateFeedback
from swift_sim.trim import TrimPoint, trim

from swift_control.linearisation import LATERAL_STATES, LONGITUDINAL_STATES, linearise

#: Bryson's-rule excursions: u, w (m/s), q (rad/s), theta (rad); elevator (rad).
LON_STATE_MAX = (1.0, 1.0, math.radians(10.0), math.radians(5.0))
LON_INPUT_MAX = (math.radians(10.0),)
#: v (m/s), p, r (rad/s), phi (rad); aileron, rudder (rad).
LAT_STATE_MAX = (1.0, math.radians(20.0), math.radians(20.0), math.radians(5.0))
LAT_INPUT_MAX = (math.radians(10.0), math.radians(10.0))

#: Which loops a design closes.
LOOPS = {
    'lqr': ('longitudinal', 'lateral'),
    'elevator': ('longitudinal',),
    'lateral': ('lateral',),
}


def bryson(maxima: tuple[float, ...]) -> np.ndarray:
    """Diagonal weight matrix diag(1 / m^2)."""
    return np.diag(1.0 / np.square(maxima))


@dataclass(frozen=True)
class LqrDesign:
    """Gains, weights and closed-loop eigenvalues of one loop."""

    K: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    closed_loop_eigenvalues: np.ndarray


def design_loop(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> LqrDesign:
    """Continuous-time LQR on one sub-model (python-control's ``lqr``; module docstring)."""
    X = linalg.solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ X)
    return LqrDesign(K, Q, R, np.linalg.eigvals(A - B @ K))


def design_controller(
    kind: str = 'lqr',
    airspeed_mps: float = 14.0,
    altitude_m: float = 300.0,
    airframe: Airframe = SWIFT,
    rate_hz: float = CONTROL_RATE_HZ,
    trim_point: TrimPoint | None = None,
    speed: str = 'inertial',
) -> StateFeedback:
    """The state-feedback law ``kind`` (``lqr``, ``elevator`` = the paper's loop only, or
    ``lateral``) designed at the trim point, ready for :class:`swift_sim.scenario.Scenario`;
    ``speed``: the forward speed it feeds back, the inertial one or the airspeed
    (:data:`swift_sim.feedback.SPEED_FEEDBACK`, checked by :class:`StateFeedback`; the same
    gains: at trim in still air the two are one)."""
    if kind not in LOOPS:
        raise ValueError(f'controller kind must be one of {list(LOOPS)}, got {kind!r}')
    tp = trim_point or trim(airspeed_mps, altitude_m, airframe=airframe)
    model = linearise(tp, airframe)
    K = np.zeros((len(SURFACES), N_STATES))
    info: dict = {'trim': tp.summary(), 'loops': list(LOOPS[kind])}
    if 'longitudinal' in LOOPS[kind]:
        d = design_loop(*model.longitudinal(), bryson(LON_STATE_MAX), bryson(LON_INPUT_MAX))
        K[np.ix_([ELEVATOR], list(LONGITUDINAL_STATES))] = d.K
        info['longitudinal_eigenvalues'] = [str(e) for e in d.closed_loop_eigenvalues]
    if 'lateral' in LOOPS[kind]:
        d = design_loop(*model.lateral(), bryson(LAT_STATE_MAX), bryson(LAT_INPUT_MAX))
        K[np.ix_([AILERON, RUDDER], list(LATERAL_STATES))] = d.K
        info['lateral_eigenvalues'] = [str(e) for e in d.closed_loop_eigenvalues]
    return StateFeedback(
        K=K,
        x_ref=np.array(tp.x),
        u_ref=np.array(tp.u),
        rate_hz=rate_hz,
        name=kind,
        info=info,
        speed=speed,
    )


def closed_loop_matrix(model_A: np.ndarray, model_B: np.ndarray, K: np.ndarray) -> np.ndarray:
    """A - B K of the full model (the position and heading columns of K are zero)."""
    return model_A - model_B @ K
