"""The monitors' training: the flights they learn from and the three models the nodes use.

The online monitors see what the SIL graph flies: the SWIFT at 15 m/s with both LQR loops
closed (``'lqr'``), elevator 3-2-1-1s and aileron doublets, light or no turbulence, a small
UAV's IMU noise, sampled at :data:`MONITOR_RATE_HZ` and smoothed by the causal moving mean
(an onboard node cannot average the future). Training flights and the unseen evaluation
flights (:mod:`swift_fdi.learn.evaluation`) use different seeds, LOE levels and fault times.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from swift_control.lqr import design_controller
from swift_sim.actuators import Fault
from swift_sim.batch import simulate_batch
from swift_sim.flight import Flight
from swift_sim.imu import SMALL_UAV_NOISE_STD, ImuModel
from swift_sim.scenario import (
    CRUISE_SPEED_MPS,
    PAPER_DURATION_S,
    PAPER_FAULT_TIME_S,
    Scenario,
)

from swift_fdi.core.stream_filter import MONITOR_RATE_HZ, MONITOR_WINDOW
from swift_fdi.learn.features import Dataset, concatenate, flight_dataset
from swift_fdi.learn.svm import SVMClassifier
from swift_fdi.learn.tuning import N_EVALUATIONS, TuneResult, tune

#: Every STRIDE-th filtered sample trains (2.5 Hz): neighbours at 50 Hz carry almost the same
#: information, and the SVM's cost grows with the square of the sample count.
TRAIN_STRIDE = 20
#: Detector labels and the isolator's (the paper's positive class is label 0 in both).
NOMINAL, FAULT = 0, 1
ELEVATOR, AILERON = 0, 1
MODEL_NAMES: tuple[str, ...] = ('elevator', 'aileron', 'isolator')


def monitor_scenario(
    surface: str | None = None,
    loe: float = 0.0,
    seed: int = 0,
    turbulence: str = 'light',
    fault_time_s: float = PAPER_FAULT_TIME_S,
    duration_s: float = PAPER_DURATION_S,
    name: str = '',
) -> Scenario:
    """A flight of the monitors' operating conditions (see the module docstring)."""
    faults = (Fault(surface, 'loe', fault_time_s, loe),) if surface and loe > 0 else ()
    label = f'{surface}_loe{loe * 100:.0f}' if faults else 'nominal'
    return Scenario(
        duration_s=duration_s,
        output_rate_hz=MONITOR_RATE_HZ,
        airspeed_mps=CRUISE_SPEED_MPS,
        faults=faults,
        maneuvers=None,
        turbulence=turbulence,
        imu=ImuModel(noise_std=SMALL_UAV_NOISE_STD),
        seed=seed,
        controller=design_controller('lqr', CRUISE_SPEED_MPS),
        name=name or f'{label}_{turbulence}_s{seed}',
    )


@dataclass(frozen=True)
class FlightPlan:
    """Which flights to fly: ``(surface or None, loe, seed, turbulence, fault_time_s)`` each."""

    flights: tuple[tuple, ...]
    duration_s: float = PAPER_DURATION_S

    def scenarios(self) -> list[Scenario]:
        """The plan as scenarios; fault times scale with a shorter duration."""
        k = self.duration_s / PAPER_DURATION_S
        return [
            monitor_scenario(s, loe, seed, turb, t * k, self.duration_s)
            for s, loe, seed, turb, t in self.flights
        ]


#: Training flights: two nominal, three LOE levels per surface, seeds 101-108. The aileron
#: levels are large because the lateral loop hides a small one: trained on 10-20% the aileron
#: detector found no aileron LOE at all, not even 80% (validation flights, seeds 300-333).
TRAINING_PLAN = FlightPlan(
    (
        (None, 0.0, 101, 'none', PAPER_FAULT_TIME_S),
        (None, 0.0, 102, 'none', PAPER_FAULT_TIME_S),
        ('elevator', 0.25, 103, 'none', 120.0),
        ('elevator', 0.50, 104, 'none', 100.0),
        ('elevator', 0.75, 105, 'none', 120.0),
        ('aileron', 0.40, 106, 'none', 120.0),
        ('aileron', 0.60, 107, 'none', 100.0),
        ('aileron', 0.80, 108, 'none', 120.0),
    )
)


def fly(plan: FlightPlan, n_jobs: int = 2, progress: bool = True) -> list[Flight]:
    """Fly a plan (in parallel, with a progress bar); a flight that ends early is an error."""
    flights = simulate_batch(plan.scenarios(), n_jobs=n_jobs, progress=progress)
    for f in flights:
        if not f.ok:
            raise RuntimeError(
                f'flight {f.scenario.name} ended early: {f.status} at {f.end_time_s:.1f} s'
            )
    return flights


def fault_surface(flight: Flight) -> str | None:
    """The surface that fails in ``flight`` (None for a nominal flight)."""
    return flight.scenario.faults[0].surface if flight.scenario.faults else None


def monitor_datasets(
    flights: list[Flight], stride: int = TRAIN_STRIDE, window: int = MONITOR_WINDOW
) -> dict[str, Dataset]:
    """The three training sets from flights: each detector learns nominal flights and its own
    surface's fault flights (label 1 from the fault on); the isolator the faulty segments of
    both surfaces' flights (0 = elevator, 1 = aileron). Groups = flight index."""
    per_flight = [
        flight_dataset(f, 'causal', window, group=i).subset(slice(None, None, stride))
        for i, f in enumerate(flights)
    ]
    out: dict[str, Dataset] = {}
    for surface in ('elevator', 'aileron'):
        out[surface] = concatenate(
            [
                d
                for f, d in zip(flights, per_flight, strict=True)
                if fault_surface(f) in (None, surface)
            ]
        )
    faulty = []
    for f, d in zip(flights, per_flight, strict=True):
        s = fault_surface(f)
        if s is not None:
            seg = d.subset(d.y == FAULT)
            label = ELEVATOR if s == 'elevator' else AILERON
            faulty.append(seg.relabelled(np.full(len(seg), label)))
    out['isolator'] = concatenate(faulty)
    return out


@dataclass
class TrainedMonitors:
    """The three fitted models, their tuning results, the training sets they were fitted on
    and the training flights' names."""

    models: dict[str, SVMClassifier]
    tuning: dict[str, TuneResult]
    datasets: dict[str, Dataset]
    flights: list[dict] = field(default_factory=list)
    settings: dict = field(default_factory=dict)


def tune_and_fit(
    data: dict[str, Dataset],
    n_evaluations: int,
    n_splits: int,
    seed: int,
    n_jobs: int,
    progress: bool,
    log: Callable[[str], None],
) -> tuple[dict[str, SVMClassifier], dict[str, TuneResult]]:
    """Each of :data:`MODEL_NAMES` tuned by grouped CV (``n_splits`` folds of whole flights)
    on its dataset, then fitted on all of it; one line logged per model."""
    models, tuning = {}, {}
    for name in MODEL_NAMES:
        d = data[name]
        result = tune(
            d.X,
            d.y,
            d.groups,
            n_evaluations,
            n_splits=n_splits,
            seed=seed,
            n_jobs=n_jobs,
            progress=progress,
            label=f'tune {name}',
        )
        models[name] = SVMClassifier(result.sigma, result.C, random_state=seed).fit(d.X, d.y)
        tuning[name] = result
        log(
            f'{name}: {len(d)} samples from {len(np.unique(d.groups))} flights, sigma '
            f'{result.sigma:.4g}, C {result.C:.4g}, grouped CV loss {result.loss:.4f}, '
            f'{models[name].n_support_} support vectors'
        )
    return models, tuning


def train_monitors(
    flights: list[Flight],
    n_evaluations: int = N_EVALUATIONS,
    seed: int = 0,
    n_jobs: int = 2,
    progress: bool = True,
    log: Callable[[str], None] = print,
) -> TrainedMonitors:
    """Tune each model by grouped (leave-flights-out) CV on the training flights, then fit it
    on all of them."""
    data = monitor_datasets(flights)
    models, tuning = tune_and_fit(data, n_evaluations, 10, seed, n_jobs, progress, log)
    return TrainedMonitors(
        models,
        tuning,
        data,
        [
            {
                'name': f.scenario.name,
                'seed': f.scenario.seed,
                'faults': [x.to_dict() for x in f.scenario.faults],
                'turbulence': f.scenario.turbulence,
            }
            for f in flights
        ],
        {
            'sample_rate_hz': MONITOR_RATE_HZ,
            'filter': {'kind': 'causal', 'window': MONITOR_WINDOW},
            'train_stride': TRAIN_STRIDE,
            'n_evaluations': n_evaluations,
            'seed': seed,
        },
    )
