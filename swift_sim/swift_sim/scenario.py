"""Scenario: everything that defines one simulated flight, validated, and JSON round-trippable.

A scenario gives duration, rates, operating point, fault schedule, pilot excitation,
turbulence, IMU noise, seed and (optionally) a state-feedback controller. ``simulate`` in
:mod:`swift_sim.flight` turns it into time-stamped arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import math
import numbers

from swift_msgs_py.faults import travel_error

from swift_sim.actuators import Fault, fault_arrays
from swift_sim.airframe import SURFACES, SWIFT
from swift_sim.excitation import Maneuver, Multisine, default_maneuvers, maneuver_from_dict
from swift_sim.feedback import StateFeedback
from swift_sim.imu import ImuModel
from swift_sim.turbulence import TURBULENCE_LEVELS

#: Paper flight: 180 s, fault at 120 s, 15 m/s (Section 4.1).
PAPER_DURATION_S = 180.0
PAPER_FAULT_TIME_S = 120.0
CRUISE_SPEED_MPS = 15.0
#: Second operating point, for the closed-loop test (the paper retrims for it, Section 4.6):
#: slower flight, where the trim elevator is trailing edge up like the paper's -10.824 deg.
CLOSED_LOOP_SPEED_MPS = 14.0
#: Default rates: physics (RK4) and output samples (the IMU; the monitors are trained at it).
PHYSICS_RATE_HZ = 200.0
OUTPUT_RATE_HZ = 50.0
#: Default altitude of the trim condition (m).
ALTITUDE_M = 300.0


@dataclass(frozen=True)
class Scenario:
    """One flight. Times in s, rates in Hz, ``airspeed_mps`` and ``altitude_m`` the trim
    condition the flight starts from. ``controller=None`` means open loop (trim inputs plus
    excitation). ``maneuvers=None`` means :func:`default_maneuvers`: elevator and aileron
    inputs when the controller closes the lateral loop, the elevator alone otherwise (the
    open-loop spiral mode diverges after a roll input: see the README's figures)."""

    duration_s: float = PAPER_DURATION_S
    physics_rate_hz: float = PHYSICS_RATE_HZ
    output_rate_hz: float = OUTPUT_RATE_HZ
    airspeed_mps: float = CRUISE_SPEED_MPS
    altitude_m: float = ALTITUDE_M
    faults: tuple[Fault, ...] = ()
    maneuvers: tuple[Maneuver | Multisine, ...] | None = None
    turbulence: str = 'none'
    imu: ImuModel = field(default_factory=ImuModel)
    seed: int = 0
    controller: StateFeedback | None = None
    name: str = 'flight'

    def __post_init__(self) -> None:
        object.__setattr__(self, 'faults', tuple(self.faults))
        self._validate_numbers()
        if self.maneuvers is None:
            lateral = self.controller is not None and self.controller.closes_lateral_loop
            object.__setattr__(self, 'maneuvers', default_maneuvers(self.duration_s, lateral))
        else:
            object.__setattr__(self, 'maneuvers', tuple(self.maneuvers))
        self.validate()

    def validate(self) -> None:
        """Raise ValueError naming the field that is wrong."""
        self._validate_numbers()
        self._validate_events()

    def _validate_numbers(self) -> None:
        for name in ('duration_s', 'physics_rate_hz', 'output_rate_hz', 'airspeed_mps'):
            v = getattr(self, name)
            if not isinstance(v, numbers.Real) or not math.isfinite(v) or v <= 0:
                raise ValueError(f'scenario {name} must be a finite number > 0, got {v!r}')
        if not math.isfinite(self.altitude_m) or self.altitude_m <= 0:
            raise ValueError(f'scenario altitude_m must be > 0 m, got {self.altitude_m!r}')
        ratio = self.physics_rate_hz / self.output_rate_hz
        if self.output_rate_hz > self.physics_rate_hz or abs(ratio - round(ratio)) > 1e-9:
            raise ValueError(
                f'scenario output_rate_hz ({self.output_rate_hz}) must divide '
                f'physics_rate_hz ({self.physics_rate_hz}) by an integer'
            )
        if self.turbulence not in TURBULENCE_LEVELS:
            raise ValueError(
                f'scenario turbulence must be one of {list(TURBULENCE_LEVELS)}, '
                f'got {self.turbulence!r}'
            )
        if not isinstance(self.seed, numbers.Integral) or self.seed < 0:
            raise ValueError(f'scenario seed must be an integer >= 0, got {self.seed!r}')

    def _validate_events(self) -> None:
        for f in self.faults:
            if not isinstance(f, Fault):
                raise ValueError(f'scenario faults must be Fault objects, got {f!r}')
            lo, hi = SWIFT.limits()
            i = SURFACES.index(f.surface)
            why = travel_error(f.kind, f.value, (float(lo[i]), float(hi[i])))
            if why:
                raise ValueError(f'fault value on the {f.surface} {why}')
            if f.start_s >= self.duration_s:
                raise ValueError(
                    f'fault start_s {f.start_s} s on the {f.surface} is outside the flight '
                    f'(duration_s {self.duration_s} s)'
                )
        fault_arrays(self.faults)  # refuses a second fault on one surface
        for m in self.maneuvers:
            if not isinstance(m, Maneuver | Multisine):
                raise ValueError(
                    f'scenario maneuvers must be Maneuver or Multisine objects, got {m!r}'
                )

    @property
    def n_steps(self) -> int:
        """Physics steps in the flight."""
        return int(round(self.duration_s * self.physics_rate_hz))

    @property
    def decimation(self) -> int:
        """Physics steps per output sample."""
        return int(round(self.physics_rate_hz / self.output_rate_hz))

    def with_(self, **changes) -> Scenario:
        """A copy with some fields changed (and validated)."""
        return replace(self, **changes)

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            'name': self.name,
            'duration_s': self.duration_s,
            'physics_rate_hz': self.physics_rate_hz,
            'output_rate_hz': self.output_rate_hz,
            'airspeed_mps': self.airspeed_mps,
            'altitude_m': self.altitude_m,
            'faults': [f.to_dict() for f in self.faults],
            'maneuvers': [m.to_dict() for m in self.maneuvers],
            'turbulence': self.turbulence,
            'imu': self.imu.to_dict(),
            'seed': self.seed,
            'controller': None if self.controller is None else self.controller.to_dict(),
        }

    @classmethod
    def from_dict(cls, d: dict) -> Scenario:
        """Inverse of :meth:`to_dict`."""
        imu = d.get('imu') or {}
        return cls(
            name=d.get('name', 'flight'),
            duration_s=d['duration_s'],
            physics_rate_hz=d['physics_rate_hz'],
            output_rate_hz=d['output_rate_hz'],
            airspeed_mps=d['airspeed_mps'],
            altitude_m=d['altitude_m'],
            faults=tuple(Fault.from_dict(f) for f in d.get('faults', [])),
            maneuvers=tuple(maneuver_from_dict(m) for m in d.get('maneuvers', [])),
            turbulence=d.get('turbulence', 'none'),
            imu=ImuModel(
                snr_db=imu.get('snr_db'),
                noise_std=None if imu.get('noise_std') is None else tuple(imu['noise_std']),
                bias=tuple(imu.get('bias', (0.0,) * 6)),
                noise_floor_std=None
                if imu.get('noise_floor_std') is None
                else tuple(imu['noise_floor_std']),
                snr_reference=imu.get('snr_reference', 'channel'),
            ),
            seed=int(d.get('seed', 0)),
            controller=None
            if d.get('controller') is None
            else StateFeedback.from_dict(d['controller']),
        )
