"""Pilot inputs that excite the surfaces: doublets, 3-2-1-1 sequences and steps; and the
active mode's small multisine.

A fault on a surface that does not move is invisible (the aileron trims at 0 deg, so an LOE on
a still aileron changes nothing); these inputs are added to the command of the controller (or
to the trim, open loop) so that every fault is observable. The pilot's inputs come every 20 s,
so in calm air a fault waits for the next one. :func:`active_maneuvers` adds what an onboard
monitor could ask for itself (the auxiliary signal of active fault diagnosis): a multisine of
at most 1 degree on the elevator and the aileron, all the time, on tones from 0.5 to 1.9 Hz
(below the servo's 3.2 Hz; the controller's answer to them is in the demand the monitors
read), the two surfaces on interleaved tones (so each surface's share of the response is its
own).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import cached_property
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


#: The multisines' tones are harmonics of this (Hz): the signal repeats every 10 s.
MULTISINE_BASE_HZ = 0.1
#: Harmonics of :data:`MULTISINE_BASE_HZ` per surface, interleaved: elevator 0.5-1.7 Hz,
#: aileron 0.7-1.9 Hz.
ACTIVE_HARMONICS = {'elevator': (5, 9, 13, 17), 'aileron': (7, 11, 15, 19)}
#: The active mode's peak deflection on each surface (rad).
ACTIVE_AMPLITUDE_RAD = math.radians(1.0)
#: Seconds over which a multisine fades in from its start (no step into the servo).
MULTISINE_RAMP_S = 1.0


@dataclass(frozen=True)
class Multisine:
    """A sum of equal sines on one ``surface`` on ``harmonics`` of
    :data:`MULTISINE_BASE_HZ`, Schroeder-phased (the phases that keep a multisine's peak
    low), scaled so that its peak is ``amplitude`` (rad), faded in over
    :data:`MULTISINE_RAMP_S` from ``start_s`` and on until the flight ends."""

    surface: str
    harmonics: tuple[int, ...] = (5, 9, 13, 17)
    amplitude: float = ACTIVE_AMPLITUDE_RAD
    start_s: float = 5.0
    shape: str = 'multisine'

    def __post_init__(self) -> None:
        object.__setattr__(self, 'harmonics', tuple(int(h) for h in self.harmonics))
        if self.surface not in SURFACES:
            raise ValueError(f'multisine surface {self.surface!r} is not one of {list(SURFACES)}')
        if self.shape != 'multisine':
            raise ValueError(f'a Multisine has shape multisine, got {self.shape!r}')
        if not self.harmonics or min(self.harmonics) < 1:
            raise ValueError(f'multisine harmonics must be >= 1, got {self.harmonics}')
        if not (math.isfinite(self.amplitude) and math.isfinite(self.start_s)):
            raise ValueError('multisine amplitude and start_s must be finite')
        if self.start_s < 0 or self.amplitude < 0:
            raise ValueError('multisine start_s and amplitude must be >= 0')

    def _unit(self, tau_s: np.ndarray) -> np.ndarray:
        n = len(self.harmonics)
        out = np.zeros_like(tau_s, dtype=float)
        for k, h in enumerate(self.harmonics, start=1):
            phase = -math.pi * k * (k - 1) / n  # Schroeder
            out += np.cos(2 * math.pi * h * MULTISINE_BASE_HZ * tau_s + phase)
        return out

    @cached_property
    def peak_scale(self) -> float:
        """The unit-amplitude tones' peak over one period (the signal repeats exactly)."""
        period = 1.0 / MULTISINE_BASE_HZ
        tau = np.linspace(0.0, period, 20 * max(self.harmonics) * round(period) + 1)
        return float(np.abs(self._unit(tau)).max())

    def signal(self, t_s: np.ndarray) -> np.ndarray:
        """The input at times ``t_s`` (zero before ``start_s``)."""
        t_s = np.asarray(t_s, dtype=float)
        tau = t_s - self.start_s
        ramp = np.clip(tau / MULTISINE_RAMP_S, 0.0, 1.0)
        ramp = 0.5 - 0.5 * np.cos(math.pi * ramp)
        return self.amplitude / self.peak_scale * ramp * self._unit(tau) * (tau >= 0)

    def to_dict(self) -> dict:
        """JSON-ready form (``shape`` tells it from a :class:`Maneuver`)."""
        d = asdict(self)
        d['harmonics'] = list(self.harmonics)
        return d


def maneuver_from_dict(d: dict) -> Maneuver | Multisine:
    """Inverse of either class's ``to_dict``."""
    return Multisine(**d) if d.get('shape') == 'multisine' else Maneuver(**d)


def active_maneuvers(
    duration_s: float, amplitude_rad: float = ACTIVE_AMPLITUDE_RAD
) -> tuple[Maneuver | Multisine, ...]:
    """The pilot's inputs (:func:`default_maneuvers`, both surfaces) and the active mode's
    multisine on the elevator and the aileron (module docstring)."""
    return default_maneuvers(duration_s, lateral=True) + tuple(
        Multisine(s, h, amplitude_rad) for s, h in ACTIVE_HARMONICS.items()
    )


def excitation_signal(maneuvers: tuple[Maneuver | Multisine, ...], t_s: np.ndarray) -> np.ndarray:
    """Sum of all maneuvers as an array (len(t_s), 4) in input order."""
    out = np.zeros((len(t_s), len(SURFACES)))
    for m in maneuvers:
        out[:, SURFACES.index(m.surface)] += m.signal(t_s)
    return out
