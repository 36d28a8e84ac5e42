"""Actuator model (first-order servo lag with rate and position limits) and actuator faults.

The fault (its kinds, the meaning of its value, its validation) is
:class:`swift_msgs_py.faults.Fault`, the one schema the service, the CLI and the scenarios
share; this module applies it. A kind's effect is one branch in :func:`faulted_command`
(faults of the command path) or in :func:`actuators_step` (faults of the surface itself).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from swift_msgs_py.faults import Fault  # noqa: F401 - the fault type, where the simulator uses it

from swift_msgs_py import faults as fault_schema
from swift_sim.airframe import SURFACES, THROTTLE, Airframe
from swift_sim.jit import JIT

#: Fault kind name -> integer code used inside the compiled kernel ('none' is 0).
FAULT_KINDS: dict[str, int] = {
    'none': 0,
    **{kind: code for code, kind in enumerate(fault_schema.FAULT_KINDS, start=1)},
}
NO_FAULT, LOE, STUCK, BIAS, HARD_OVER = (
    FAULT_KINDS[k] for k in ('none', *fault_schema.FAULT_KINDS)
)


def fault_arrays(faults: list[Fault] | tuple[Fault, ...]) -> tuple[np.ndarray, ...]:
    """Per-input arrays (kind code, start time s, value) for the compiled kernel.

    At most one fault per input: a second one on the same input is a ValueError.
    """
    kind = np.zeros(len(SURFACES), dtype=np.int64)
    start = np.full(len(SURFACES), np.inf)
    value = np.zeros(len(SURFACES))
    for f in faults:
        i = SURFACES.index(f.surface)
        if kind[i] != NO_FAULT:
            raise ValueError(f'faults: more than one fault on the {f.surface}')
        kind[i], start[i], value[i] = FAULT_KINDS[f.kind], f.start_s, f.value
    return kind, start, value


@numba.njit(**JIT)
def faulted_command(kind: int, value: float, cmd: float) -> float:
    """The command the servo receives under an active fault of the command path."""
    if kind == LOE:
        return (1.0 - value) * cmd
    if kind == BIAS:
        return cmd + value
    return cmd


@numba.njit(**JIT)
def servo_step(
    pos: float, cmd: float, tau_s: float, rate: float, lo: float, hi: float, dt_s: float
) -> float:
    """One step of a first-order lag with rate and position limits (exact for a held cmd)."""
    target = min(max(cmd, lo), hi)
    step = (target - pos) * (1.0 - math.exp(-dt_s / tau_s))
    max_step = rate * dt_s
    step = min(max(step, -max_step), max_step)
    return min(max(pos + step, lo), hi)


@numba.njit(**JIT)
def actuators_step(
    pos: np.ndarray,
    cmd: np.ndarray,
    t_s: float,
    kind: np.ndarray,
    start: np.ndarray,
    value: np.ndarray,
    held: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    a: Airframe,
    dt_s: float,
) -> None:
    """Advance the four actuator positions ``pos`` in place over one step.

    ``held`` keeps the stuck position (NaN until the onset, when it is latched) or the
    hard-over direction.
    """
    for i in range(pos.shape[0]):
        tau = a.throttle_tau_s if i == THROTTLE else a.servo_tau_s
        rate = a.throttle_rate_ps if i == THROTTLE else a.servo_rate_radps
        active = kind[i] != NO_FAULT and t_s >= start[i]
        c = faulted_command(kind[i], value[i], cmd[i]) if active else cmd[i]
        new = servo_step(pos[i], c, tau, rate, lo[i], hi[i], dt_s)
        if active and (kind[i] == STUCK or kind[i] == HARD_OVER):
            if math.isnan(held[i]):
                held[i] = pos[i] if math.isnan(value[i]) else value[i]
            if kind[i] == HARD_OVER:
                # the surface slews to its stop at the servo's rate
                target = hi[i] if held[i] > 0.0 else lo[i]
                new = servo_step(pos[i], target, tau, rate, lo[i], hi[i], dt_s)
            else:
                new = held[i]
        pos[i] = new
