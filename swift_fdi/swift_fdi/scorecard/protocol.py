"""The scorecard's protocol: which flights are flown, with which seeds, scored how.

Fixed here, and in docs/scorecard.md, before any monitor was tuned on it. A campaign draws its
seeds from ``seed_base`` upwards; every seed below :data:`SCORING_SEED_MIN` belongs to
training, calibration, threshold choice or development (:func:`reserved_seeds` lists those
the project uses), so no campaign shares a seed with them.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
import math

import numpy as np
from swift_control.lqr import design_controller
from swift_sim.actuators import Fault
from swift_sim.excitation import active_maneuvers, default_maneuvers
from swift_sim.feedback import SPEED_FEEDBACK
from swift_sim.imu import SMALL_UAV_NOISE_STD, ImuModel
from swift_sim.scenario import OUTPUT_RATE_HZ, Scenario
from swift_sim.turbulence import TURBULENCE_LEVELS

from swift_fdi.core.budget import FA_BUDGET_PER_HOUR

#: Campaign seeds start here; every seed below is for training, calibration and thresholds.
SCORING_SEED_MIN = 1_000_000
DEFAULT_SEED_BASE = SCORING_SEED_MIN
#: What moves the surfaces besides the controller: nothing, the pilot's inputs (doublets and
#: 3-2-1-1s every 20 s), or those and the active mode's multisine (swift_sim.excitation).
EXCITATIONS: tuple[str, ...] = ('none', 'pilot', 'active')
#: The excitations of the standard run; ``active`` flights are the pilot flights flown again
#: with the multisine added (same seeds), reported beside them without targets.
PASSIVE_EXCITATIONS: tuple[str, ...] = ('none', 'pilot')
FAULT_SURFACES: tuple[str, ...] = ('elevator', 'aileron')
FAULT_KINDS: tuple[str, ...] = ('loe', 'stuck', 'hard_over', 'bias')
#: What the monitors must reach (issue 16), in every cell with LOE >= 20 %, stuck or
#: hard-over, and the pilot's excitation on.
TARGETS = {
    'delay_s_floor': 1.0,
    'delay_vs_oracle': 1.5,
    'detection_vs_oracle': 0.99,
    'isolation_accuracy': 0.98,
    'fa_per_hour_upper95': FA_BUDGET_PER_HOUR,
    'min_loe': 0.20,
    'kind_accuracy': 0.95,
    'magnitude_error': 0.10,  # |LOE estimate - LOE|, 95 % of detected LOE flights, 5 s after
}


@dataclass(frozen=True)
class FaultCell:
    """One kind of fault: ``surface``, ``kind`` and ``level`` (the LOE fraction, else None)."""

    surface: str
    kind: str
    level: float | None = None

    @property
    def name(self) -> str:
        """A short label: ``elevator loe 50 %``, ``aileron stuck``."""
        tail = f' {round(self.level * 100)} %' if self.level is not None else ''
        return f'{self.surface} {self.kind.replace("_", "-")}{tail}'

    @property
    def targeted(self) -> bool:
        """Whether the targets hold in this cell (with the pilot's excitation on)."""
        if self.kind == 'loe':
            return self.level is not None and self.level >= TARGETS['min_loe'] - 1e-9
        return self.kind in ('stuck', 'hard_over')


@dataclass(frozen=True)
class Condition:
    """Where a flight is flown: turbulence level, pilot excitation, trim airspeed."""

    turbulence: str
    excitation: str
    airspeed_mps: float

    @property
    def name(self) -> str:
        t, e, v = self.turbulence, self.excitation, self.airspeed_mps
        return f'{t} turbulence, excitation {e}, {v:g} m/s'


@dataclass(frozen=True)
class FlightSpec:
    """One flight of a campaign: its condition, its fault (None = nominal), its seed."""

    index: int
    condition: Condition
    cell: FaultCell | None
    seed: int
    fault_time_s: float
    sign: float  # hard-over direction and bias sign
    duration_s: float
    #: the forward speed the LQR feeds back (swift_sim.feedback.SPEED_FEEDBACK)
    speed_feedback: str = 'inertial'

    def fault(self) -> Fault | None:
        c = self.cell
        if c is None:
            return None
        value = {
            'loe': c.level,
            'stuck': math.nan,
            'hard_over': self.sign,
            'bias': self.sign * BIAS_RAD,
        }[c.kind]
        return Fault(c.surface, c.kind, self.fault_time_s, value)

    def scenario(self) -> Scenario:
        """The SIL's flight (both LQR loops, the nodes' IMU noise) in this condition."""
        cond = self.condition
        fault = self.fault()
        return Scenario(
            duration_s=self.duration_s,
            output_rate_hz=OUTPUT_RATE_HZ,
            airspeed_mps=cond.airspeed_mps,
            faults=() if fault is None else (fault,),
            maneuvers={
                'none': (),
                'pilot': default_maneuvers(self.duration_s, lateral=True),
                'active': active_maneuvers(self.duration_s),
            }[cond.excitation],
            turbulence=cond.turbulence,
            imu=ImuModel(noise_std=SMALL_UAV_NOISE_STD),
            seed=self.seed,
            controller=design_controller('lqr', cond.airspeed_mps, speed=self.speed_feedback),
            name=f'scorecard_{self.index:05d}',
        )


BIAS_RAD = math.radians(2.0)


@dataclass(frozen=True)
class Protocol:
    """A campaign's design. :data:`STANDARD` is the one the README reports; :data:`QUICK`
    is a small one for tests."""

    turbulence: tuple[str, ...] = TURBULENCE_LEVELS
    excitation: tuple[str, ...] = PASSIVE_EXCITATIONS
    airspeeds_mps: tuple[float, ...] = (15.0, 17.0)
    surfaces: tuple[str, ...] = FAULT_SURFACES
    kinds: tuple[str, ...] = FAULT_KINDS
    loe_levels: tuple[float, ...] = (0.10, 0.20, 0.35, 0.50, 0.75, 0.90)
    fault_flights_per_cell: int = 6
    nominal_hours: float = 21.0
    duration_s: float = 180.0
    fault_window_s: tuple[float, float] = (60.0, 150.0)
    seed_base: int = DEFAULT_SEED_BASE
    fa_budget_per_hour: float = FA_BUDGET_PER_HOUR
    #: the forward speed every flight's LQR feeds back (swift_sim.feedback.SPEED_FEEDBACK):
    #: the standard run's inertial, or a pitot's airspeed
    speed_feedback: str = 'inertial'

    def __post_init__(self) -> None:
        for name, allowed in (
            ('turbulence', TURBULENCE_LEVELS),
            ('excitation', EXCITATIONS),
            ('surfaces', FAULT_SURFACES),
            ('kinds', FAULT_KINDS),
        ):
            bad = [v for v in getattr(self, name) if v not in allowed]
            if bad or not getattr(self, name):
                raise ValueError(f'scorecard {name}: {bad or "none"} not in {list(allowed)}')
        if 'active' in self.excitation and 'pilot' not in self.excitation:
            raise ValueError(
                'scorecard excitation active needs pilot too: its flights are the pilot '
                'flights flown again with the multisine'
            )
        if self.speed_feedback not in SPEED_FEEDBACK:
            raise ValueError(
                f'scorecard speed feedback {self.speed_feedback!r} not in {list(SPEED_FEEDBACK)}'
            )
        if not self.nominal_hours > 0 or not math.isfinite(self.nominal_hours):
            raise ValueError(f'scorecard --hours must be > 0, got {self.nominal_hours}')
        if self.seed_base < SCORING_SEED_MIN:
            raise ValueError(
                f'scorecard seed base {self.seed_base} is below {SCORING_SEED_MIN}: seeds '
                'there are for training, calibration and thresholds'
            )
        if not self.airspeeds_mps or any(
            not (math.isfinite(v) and v > 0) for v in self.airspeeds_mps
        ):
            raise ValueError(f'scorecard airspeeds must be > 0 m/s, got {self.airspeeds_mps}')
        if any(not 0 < lv < 1 for lv in self.loe_levels):
            raise ValueError(f'scorecard LOE levels must be in (0, 1), got {self.loe_levels}')
        lo, hi = self.fault_window_s
        if not 0 <= lo <= hi < self.duration_s:
            raise ValueError(f'scorecard fault window {self.fault_window_s} outside the flight')

    def with_(self, **changes) -> Protocol:
        return replace(self, **changes)

    def conditions(self) -> list[Condition]:
        return [
            Condition(t, e, v)
            for t in self.turbulence
            for e in self.excitation
            for v in self.airspeeds_mps
        ]

    def passive_conditions(self) -> list[Condition]:
        """The conditions flown on seeds of their own (all but ``active``)."""
        return [c for c in self.conditions() if c.excitation != 'active']

    def cells(self) -> list[FaultCell]:
        out = []
        for s in self.surfaces:
            for k in self.kinds:
                if k == 'loe':
                    out += [FaultCell(s, k, lv) for lv in self.loe_levels]
                else:
                    out.append(FaultCell(s, k))
        return out

    def nominal_flights_per_condition(self) -> int:
        """Nominal flights per passive condition (``nominal_hours`` is theirs; the active
        condition repeats the pilot flights on top)."""
        n = len(self.passive_conditions())
        return max(1, math.ceil(self.nominal_hours * 3600.0 / self.duration_s / n))

    def flights(self) -> list[FlightSpec]:
        """Every flight of the campaign, in a fixed order; flight ``i`` of the passive
        conditions has seed ``seed_base + i`` and draws its fault time and sign from that
        seed. The active condition's flights follow: each pilot flight again (its seed, fault
        time and sign: the same gusts and noise), with the multisine, so that the two
        compare flight by flight. Without ``active`` the plan is the one it always was."""
        plan = []
        for cond in self.passive_conditions():
            plan += [(cond, None)] * self.nominal_flights_per_condition()
            for cell in self.cells():
                plan += [(cond, cell)] * self.fault_flights_per_cell
        specs = []
        lo, hi = self.fault_window_s
        for i, (cond, cell) in enumerate(plan):
            seed = self.seed_base + i
            rng = np.random.default_rng([seed, 7])
            t_f, sign = float(rng.uniform(lo, hi)), float(rng.choice([-1.0, 1.0]))
            specs.append(
                FlightSpec(
                    i, cond, cell, seed, round(t_f, 2), sign, self.duration_s,
                    self.speed_feedback,
                )
            )  # fmt: skip
        if 'active' in self.excitation:
            pilot = [s for s in specs if s.condition.excitation == 'pilot']
            specs += [
                replace(
                    s, index=len(specs) + j, condition=replace(s.condition, excitation='active')
                )
                for j, s in enumerate(pilot)
            ]
        return specs

    def to_dict(self) -> dict:
        d = asdict(self)
        d['conditions'] = len(self.conditions())
        d['fault_cells'] = len(self.cells())
        d['nominal_flights_per_condition'] = self.nominal_flights_per_condition()
        d['bias_rad'] = BIAS_RAD
        d['imu_noise_std'] = list(SMALL_UAV_NOISE_STD)
        d['controller'] = (
            f'lqr (both loops) at each airspeed, {self.speed_feedback} speed feedback'
        )
        d['scoring_seed_min'] = SCORING_SEED_MIN
        d['targets'] = TARGETS
        return d


STANDARD = Protocol()
QUICK = Protocol(
    turbulence=('none', 'light'),
    excitation=('pilot',),
    airspeeds_mps=(15.0,),
    kinds=('loe', 'stuck'),
    loe_levels=(0.2, 0.5),
    fault_flights_per_cell=2,
    nominal_hours=0.4,
)


def reserved_seeds() -> set[int]:
    """The seeds the project trains, calibrates and sets thresholds with."""
    from swift_fdi.learn.alarm_rule import calibration_plan
    from swift_fdi.learn.calibrate_response import CALIBRATION_SEEDS
    from swift_fdi.learn.evaluation import EVALUATION_PLAN
    from swift_fdi.learn.residual_training import EVALUATION_SEED, TRAINING_SEED, residual_plan
    from swift_fdi.learn.training import TRAINING_PLAN

    seeds = {f[2] for f in TRAINING_PLAN.flights} | {f[2] for f in EVALUATION_PLAN.flights}
    seeds |= set(CALIBRATION_SEEDS) | set(range(300, 334))  # the aileron validation flights
    seeds |= {0}  # the simulator node's default and the paper's reproduction
    for plan in (residual_plan(TRAINING_SEED), residual_plan(EVALUATION_SEED), calibration_plan()):
        seeds |= {s.seed for s in plan}  # the residual models' training, evaluation, alarm rule
    return seeds
