"""Pilot inputs that excite the surfaces: doublets, 3-2-1-1 sequences and steps.

A fault on a surface that does not move is invisible (the aileron trims at 0 deg, so an LOE on
a still aileron changes nothing); these inputs are added to the command of the controller (or
to the trim, open loop) so that every fault is observable.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
import math

import numpy as np

from swift_sim.airframe import SURFACES

#: Pulse patterns in units of the base pulse width: (duration multiple, sign) segments.
SHAPES: dict[str, tuple[tuple[int, int], ...]] = {
    'doublet': ((1, 1), (1, -1)),
    '3211': ((3, 1), (2, -1), (1, 1), (1, -1)),
    'step': ((1, 1),),
}


@dataclass(frozen=True)
class Maneuver:
    """A pilot input on one ``surface``: ``shape`` from :data:`SHAPES`, starting at ``start_s``,
    amplitude ``amplitude`` (rad, or throttle fraction) and base pulse width ``pulse_s``."""

    surface: str
    shape: str = 'doublet'
    start_s: float = 10.0
    amplitude: float = math.radians(2.0)
    pulse_s: float = 0.5

    def __post_init__(self) -> None:
        if self.surface not in SURFACES:
            raise ValueError(f'maneuver surface {self.surface!r} is not one of {list(SURFACES)}')
        if self.shape not in SHAPES:
            raise ValueError(f'maneuver shape {self.shape!r} is not one of {list(SHAPES)}')
        for name in ('start_s', 'amplitude', 'pulse_s'):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f'maneuver {name} must be finite, got {getattr(self, name)}')
        if self.start_s < 0 or self.pulse_s <= 0:
            raise ValueError('maneuver start_s must be >= 0 s and pulse_s > 0 s')

    @property
    def duration_s(self) -> float:
        """Length of the whole input."""
        return self.pulse_s * sum(n for n, _ in SHAPES[self.shape])

    def signal(self, t_s: np.ndarray) -> np.ndarray:
        """The input at times ``t_s`` (zero outside the maneuver)."""
        out = np.zeros_like(t_s, dtype=float)
        t0 = self.start_s
        for n, sign in SHAPES[self.shape]:
            t1 = t0 + n * self.pulse_s
            out[(t_s >= t0) & (t_s < t1)] = sign * self.amplitude
            t0 = t1
        return out

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return asdict(self)


def periodic(
    surface: str,
    shape: str,
    period_s: float,
    duration_s: float,
    amplitude: float,
    pulse_s: float = 0.5,
    first_s: float = 5.0,
) -> tuple[Maneuver, ...]:
    """The same maneuver repeated every ``period_s`` from ``first_s`` until ``duration_s``."""
    starts = np.arange(first_s, duration_s, period_s)
    return tuple(
        Maneuver(surface, shape, float(s), amplitude, pulse_s)
        for s in starts
        if s + pulse_s * sum(n for n, _ in SHAPES[shape]) <= duration_s
    )


def default_maneuvers(duration_s: float, lateral: bool = True) -> tuple[Maneuver, ...]:
    """Excitation that keeps elevator and aileron moving, small enough to stay near trim:
    an elevator 3-2-1-1 (2 deg, 0.5 s pulses) every 20 s and, staggered by 10 s, an aileron
    doublet (3 deg, 1 s pulses). The aileron gets doublets because their net area is zero:
    a 3-2-1-1's net pulse would leave a bank angle behind each time. ``lateral=False`` leaves
    the aileron still: without a lateral loop the spiral mode diverges after any roll input."""
    elevator = periodic('elevator', '3211', 20.0, duration_s, math.radians(2.0))
    if not lateral:
        return elevator
    return elevator + periodic(
        'aileron', 'doublet', 20.0, duration_s, math.radians(3.0), pulse_s=1.0, first_s=15.0
    )


def excitation_signal(maneuvers: tuple[Maneuver, ...], t_s: np.ndarray) -> np.ndarray:
    """Sum of all maneuvers as an array (len(t_s), 4) in input order."""
    out = np.zeros((len(t_s), len(SURFACES)))
    for m in maneuvers:
        out[:, SURFACES.index(m.surface)] += m.signal(t_s)
    return out
