"""Trim: the steady wings-level flight condition at a given airspeed and flight-path angle.

Unknowns angle of attack, elevator and throttle; equations u_dot = w_dot = q_dot = 0 with
theta = alpha + gamma, no sideslip, no rates, aileron and rudder at zero (the airframe is
symmetric, so the lateral equations balance by themselves). Solved with
``scipy.optimize.least_squares`` to machine precision.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
import math

import numpy as np
from scipy import optimize

from swift_sim.airframe import SWIFT, Airframe
from swift_sim.dynamics import N_STATES, PD, THETA, Q, U, W, state_derivative


@dataclass(frozen=True)
class TrimPoint:
    """A trimmed flight condition: state ``x`` (12), inputs ``u`` (4), and its figures."""

    airspeed_mps: float
    altitude_m: float
    gamma_rad: float
    alpha_rad: float
    x: np.ndarray
    u: np.ndarray
    residual: float

    @property
    def elevator_deg(self) -> float:
        """Trim elevator in degrees (positive = trailing edge down)."""
        return math.degrees(self.u[0])

    @property
    def throttle(self) -> float:
        """Trim throttle 0..1."""
        return float(self.u[3])

    def state_in_gust(self, gust_body_mps: np.ndarray) -> np.ndarray:
        """The trim state flown inside a gust (body axes, m/s): the air-relative velocity of
        trim, so its airspeed, angle of attack and sideslip, with the inertial velocity moved
        by the gust. A flight starts so in its stationary gust field: still-air trim there
        meets the gust as a step at t = 0 (a 3.5 m/s tailwind gust of light turbulence takes
        14 m/s trim to 10.9 m/s airspeed, below the 12.4 m/s stall)."""
        x = self.x.copy()
        x[U : W + 1] += np.asarray(gust_body_mps, dtype=float)
        return x

    def summary(self) -> dict:
        """The figures a reader wants, in degrees where that reads better."""
        return {
            'airspeed_mps': self.airspeed_mps,
            'altitude_m': self.altitude_m,
            'alpha_deg': math.degrees(self.alpha_rad),
            'elevator_deg': self.elevator_deg,
            'throttle': self.throttle,
            'residual': self.residual,
        }


def _state(airspeed: float, altitude: float, gamma: float, alpha: float) -> np.ndarray:
    x = np.zeros(N_STATES)
    x[PD] = -altitude
    x[U] = airspeed * math.cos(alpha)
    x[W] = airspeed * math.sin(alpha)
    x[THETA] = alpha + gamma
    return x


def trim(
    airspeed_mps: float = 15.0,
    altitude_m: float = 300.0,
    gamma_rad: float = 0.0,
    airframe: Airframe = SWIFT,
) -> TrimPoint:
    """Trim for steady wings-level flight; raises ValueError if no trim exists there."""
    for name, v in (('airspeed_mps', airspeed_mps), ('altitude_m', altitude_m)):
        if not math.isfinite(v) or v <= 0:
            raise ValueError(f'trim {name} must be a finite number > 0, got {v}')
    if not math.isfinite(gamma_rad) or abs(gamma_rad) > 0.5:
        raise ValueError(f'trim gamma_rad must be within +-0.5 rad, got {gamma_rad}')
    return _trim_cached(float(airspeed_mps), float(altitude_m), float(gamma_rad), airframe)


@lru_cache(maxsize=64)
def _trim_cached(airspeed: float, altitude: float, gamma: float, a: Airframe) -> TrimPoint:
    lo, hi = a.limits()

    def residual(z: np.ndarray) -> np.ndarray:
        alpha, de, dt = z
        f = state_derivative(_state(airspeed, altitude, gamma, alpha), [de, 0.0, 0.0, dt], None, a)
        return np.array([f[U], f[W], f[Q]])

    sol = optimize.least_squares(
        residual,
        x0=[0.08, 0.0, 0.6],
        bounds=([-0.2, lo[0], 0.0], [a.stall_alpha0_rad, hi[0], 1.0]),
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
    )
    alpha, de, dt = sol.x
    x = _state(airspeed, altitude, gamma, alpha)
    u = np.array([de, 0.0, 0.0, dt])
    f = state_derivative(x, u, None, a)
    f_no_pos = np.delete(f, [0, 1, 2])  # position rates are the motion itself
    res = float(np.max(np.abs(f_no_pos)))
    if res > 1e-6:
        raise ValueError(
            f'no trim at {airspeed} m/s (residual {res:.2e}): outside the flight envelope'
        )
    x.flags.writeable = False
    u.flags.writeable = False
    return TrimPoint(airspeed, altitude, gamma, float(alpha), x, u, res)
