"""Actuator model (first-order servo lag with rate and position limits) and actuator faults.

A fault acts on one input from its start time. Kinds, each with the meaning of ``value``:

* ``loe``: loss of effectiveness; the servo receives ``(1 - value) x`` its command (the paper's
  timed gain switch; 0.5 = "50 % LOE"; 0 = no fault).
* ``stuck``: lock-in-place; the surface stays at ``value`` rad, or where it is at onset when
  ``value`` is NaN (the stuck-surface failures of the ALFA flights).
* ``bias``: ``value`` rad is added to the command (a mis-rigged or drifting servo).
* ``hard_over``: the surface runs to its limit, ``value`` = +1 (upper) or -1 (lower).

Adding a kind means one entry in :data:`FAULT_KINDS`, one branch in :func:`faulted_command`
(faults of the command path) or in :func:`actuators_step` (faults of the surface itself), and
one rule in :meth:`Fault.validate`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
import math

import numba
import numpy as np

from swift_sim.airframe import SURFACES, THROTTLE, Airframe
from swift_sim.jit import JIT

#: Fault kind name -> integer code used inside the compiled kernel.
FAULT_KINDS: dict[str, int] = {'none': 0, 'loe': 1, 'stuck': 2, 'bias': 3, 'hard_over': 4}
NO_FAULT, LOE, STUCK, BIAS, HARD_OVER = range(5)


@dataclass(frozen=True)
class Fault:
    """One actuator fault: ``surface`` (elevator, aileron, rudder, throttle), ``kind``,
    ``start_s`` (sim seconds) and ``value`` (see the module docstring for its meaning)."""

    surface: str
    kind: str = 'loe'
    start_s: float = 120.0
    value: float = 0.5

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Raise ValueError naming the field that is wrong."""
        if self.surface not in SURFACES:
            raise ValueError(f'fault surface {self.surface!r} is not one of {list(SURFACES)}')
        if self.kind not in FAULT_KINDS or self.kind == 'none':
            kinds = [k for k in FAULT_KINDS if k != 'none']
            raise ValueError(f'fault kind {self.kind!r} is not one of {kinds}')
        if not math.isfinite(self.start_s) or self.start_s < 0:
            raise ValueError(f'fault start_s must be a finite time >= 0 s, got {self.start_s}')
        v = self.value
        if self.kind == 'loe' and not (math.isfinite(v) and 0.0 <= v <= 1.0):
            raise ValueError(f'fault value (loss of effectiveness) must be in 0..1, got {v}')
        if self.kind == 'stuck' and math.isinf(v):
            raise ValueError(f'fault value (stuck position, rad) must be finite or NaN, got {v}')
        if self.kind == 'bias' and not math.isfinite(v):
            raise ValueError(f'fault value (bias, rad) must be finite, got {v}')
        if self.kind == 'hard_over' and v not in (-1.0, 1.0):
            raise ValueError(f'fault value (hard-over direction) must be +1 or -1, got {v}')

    def to_dict(self) -> dict:
        """JSON-ready form (NaN becomes None)."""
        d = asdict(self)
        if isinstance(d['value'], float) and math.isnan(d['value']):
            d['value'] = None
        return d

    @classmethod
    def from_dict(cls, d: dict) -> Fault:
        """Inverse of :meth:`to_dict`."""
        value = d.get('value', 0.5)
        return cls(
            surface=d['surface'],
            kind=d.get('kind', 'loe'),
            start_s=float(d.get('start_s', 120.0)),
            value=float('nan') if value is None else float(value),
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
