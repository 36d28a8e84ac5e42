"""Dryden turbulence (MIL-F-8785C) as in Beard and McLain, Small Unmanned Aircraft, section 4.4.

Body-axis gust velocities from white noise shaped by

    H_u(s) = s_u sqrt(2 V / (pi L_u)) / (s + V / L_u)
    H_v(s) = s_v sqrt(3 V / (pi L_v)) (s + V / (sqrt(3) L_v)) / (s + V / L_v)^2

(H_w like H_v with s_w, L_w), discretised with the bilinear transform at the physics step.
These spectra are one-sided in omega, so the discrete white noise that drives them has
variance pi / Ts (unit-variance noise alone gives only a few per cent of the intensity); the
test suite checks the standard deviations against s_u, s_v, s_w.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np
from swift_msgs_py.names import TURBULENCE_LEVELS


class DrydenParameters(NamedTuple):
    """Scale lengths (m) and intensities (m/s) of the three gust components."""

    L_u_m: float
    L_v_m: float
    L_w_m: float
    sigma_u_mps: float
    sigma_v_mps: float
    sigma_w_mps: float


#: Low altitude (50 m) parameters of Beard and McLain, Table 4.1.
DRYDEN: dict[str, DrydenParameters] = {
    'light': DrydenParameters(200.0, 200.0, 50.0, 1.06, 1.06, 0.7),
    'moderate': DrydenParameters(200.0, 200.0, 50.0, 2.12, 2.12, 1.4),
}
if TURBULENCE_LEVELS != ('none', *DRYDEN):  # the contract's names are the levels here
    raise ImportError(f'swift_msgs_py.names.TURBULENCE_LEVELS {TURBULENCE_LEVELS} != {DRYDEN}')


def dryden_filters(
    airspeed_mps: float, params: DrydenParameters
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Continuous (num, den) of H_u, H_v, H_w for a nominal airspeed."""
    v = airspeed_mps
    lu, lv, lw, su, sv, sw = params
    hu = (np.array([su * np.sqrt(2 * v / (np.pi * lu))]), np.array([1.0, v / lu]))

    def lateral(sigma: float, length: float) -> tuple[np.ndarray, np.ndarray]:
        k = sigma * np.sqrt(3 * v / (np.pi * length))
        num = k * np.array([1.0, v / (np.sqrt(3) * length)])
        den = np.polymul([1.0, v / length], [1.0, v / length])
        return num, den

    return [hu, lateral(sv, lv), lateral(sw, lw)]


@lru_cache(maxsize=32)
def _discrete_filters(
    airspeed_mps: float, level: str, dt_s: float
) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """Bilinear-transform (b, a) of the three filters, cached per airspeed, level and step."""
    from scipy import signal  # here: scipy.signal costs 1.6 s to import, the CLI needs none

    filters = dryden_filters(airspeed_mps, DRYDEN[level])
    return tuple(signal.bilinear(num, den, fs=1.0 / dt_s) for num, den in filters)


def dryden_gusts(
    n_steps: int,
    dt_s: float,
    airspeed_mps: float,
    level: str,
    rng: np.random.Generator,
) -> np.ndarray:
    """Gust velocities (n_steps, 3) in body axes (m/s) for turbulence ``level``."""
    if level not in TURBULENCE_LEVELS:
        raise ValueError(f'turbulence must be one of {list(TURBULENCE_LEVELS)}, got {level!r}')
    gusts = np.zeros((n_steps, 3))
    if level == 'none' or n_steps == 0:
        return gusts
    from scipy import signal

    white = rng.standard_normal((n_steps, 3)) * np.sqrt(np.pi / dt_s)
    for i, (b, a) in enumerate(_discrete_filters(float(airspeed_mps), level, float(dt_s))):
        # start the filter in its stationary state rather than at rest: run a warm-up
        # segment of a few correlation times (L/V) and keep only what follows
        warm = int(np.ceil(10 * DRYDEN[level][i] / airspeed_mps / dt_s))
        pre = rng.standard_normal(warm) * np.sqrt(np.pi / dt_s)
        out = signal.lfilter(b, a, np.concatenate([pre, white[:, i]]))
        gusts[:, i] = out[warm:]
    return gusts
