"""The actuator fault: one type and one validation, used by the inject_fault service, the
CLI, the scenarios and the simulator's kernel.

A fault acts on one actuator from its start time. Kinds, each with the meaning of ``value``:

* ``loe``: loss of effectiveness; the servo receives ``(1 - value) x`` its command (the
  paper's timed gain switch; 0.5 = "50 % LOE"; 0 clears the fault).
* ``stuck``: lock-in-place; the surface stays at ``value`` rad, or where it is at onset when
  ``value`` is NaN (the stuck-surface failures of the ALFA flights).
* ``bias``: ``value`` rad is added to the command (a mis-rigged or drifting servo).
* ``hard_over``: the surface runs to its limit, ``value`` = +1 (upper) or -1 (lower).

Adding a kind means one entry in :data:`FAULT_KINDS` and one rule in :func:`value_error`
here, and its branch in the simulator's kernel (``swift_sim.actuators``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
import math

from swift_msgs_py.names import ACTUATOR_NAMES

#: The fault kinds, in the order of the kernel's integer codes (1, 2, ...; 0 is no fault).
FAULT_KINDS: tuple[str, ...] = ('loe', 'stuck', 'bias', 'hard_over')
#: What ``value`` means for each kind (for messages and help texts).
VALUE_MEANING = {
    'loe': 'loss of effectiveness, 0..1',
    'stuck': 'stuck position, rad (NaN = where it is)',
    'bias': 'bias, rad',
    'hard_over': 'hard-over direction, +1 or -1',
}


def kind_error(kind: object) -> str:
    """Why ``kind`` is not a fault kind ('' when it is)."""
    return '' if kind in FAULT_KINDS else f'{clip_text(kind)} is not one of {list(FAULT_KINDS)}'


def value_error(kind: str, value: float) -> str:
    """Why ``value`` is not a valid value for a fault of ``kind`` ('' when it is)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return f'must be a number, got {clip_text(value)}'
    v = float(value)
    if kind == 'loe' and not (math.isfinite(v) and 0.0 <= v <= 1.0):
        return f'(loss of effectiveness) must be in 0..1, got {v}'
    if kind == 'stuck' and math.isinf(v):
        return f'(stuck position, rad) must be finite or NaN, got {v}'
    if kind == 'bias' and not math.isfinite(v):
        return f'(bias, rad) must be finite, got {v}'
    if kind == 'hard_over' and v not in (-1.0, 1.0):
        return f'(hard-over direction) must be +1 or -1, got {v}'
    return ''


def travel_error(kind: str, value: float, travel: tuple[float, float]) -> str:
    """Why ``value`` is outside what a surface with position limits ``travel`` (lo, hi, rad)
    can do ('' when it is not): a stuck position beyond its stops, a bias larger than its
    whole travel. The schema cannot know an airframe's limits; who knows them asks."""
    lo, hi = travel
    v = float(value)
    if kind == 'stuck' and not math.isnan(v) and not lo <= v <= hi:
        return f'(stuck position) must be within the surface travel {lo:g}..{hi:g} rad, got {v:g}'
    if kind == 'bias' and abs(v) > hi - lo:
        return f'(bias) must be within +-{hi - lo:g} rad (the whole surface travel), got {v:g}'
    return ''


def clip_text(text: object, limit: int = 40) -> str:
    """``repr(text)`` cut to ``limit`` characters, saying how long it was: what a refusal
    echoes of a value it refuses (an 8 MiB string is not echoed back)."""
    r = repr(text)
    return r if len(r) <= limit else f'{r[:limit]}... ({len(r)} characters)'


@dataclass(frozen=True)
class Fault:
    """One actuator fault: ``surface`` (one of :data:`ACTUATOR_NAMES`), ``kind``,
    ``start_s`` (sim seconds) and ``value`` (see the module docstring for its meaning)."""

    surface: str
    kind: str = 'loe'
    start_s: float = 120.0
    value: float = 0.5

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Raise ValueError naming the field that is wrong."""
        if self.surface not in ACTUATOR_NAMES:
            raise ValueError(
                f'fault surface {self.surface!r} is not one of {list(ACTUATOR_NAMES)}'
            )
        why = kind_error(self.kind)
        if why:
            raise ValueError(f'fault kind {why}')
        if not math.isfinite(self.start_s) or self.start_s < 0:
            raise ValueError(f'fault start_s must be a finite time >= 0 s, got {self.start_s}')
        why = value_error(self.kind, self.value)
        if why:
            raise ValueError(f'fault value {why}')

    @property
    def clears(self) -> bool:
        """An LOE of 0 is no fault: asking for it removes the surface's fault."""
        return self.kind == 'loe' and self.value == 0.0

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
