"""The SVM detectors' alarm rule, from a false-alarm budget on calibration flights.

A detector node raises its alarm once P(fault) has been above a threshold for a number of
samples (:class:`~swift_fdi.core.monitor.DetectorMonitor`). The paper's rule, 0.7 for 25
samples, was chosen on a few calm-air flights; in moderate turbulence it gives the residual
elevator model 1.2 false alarms per flight-hour on the scorecard, twelve times the budget.
Here the rule is set from the budget instead, one per turbulence level the flight expects
(the level the effectiveness estimator, whose innovations the models classify, is told):

- **Calibration flights**: nominal flights of every scorecard condition (turbulence level,
  the pilot's excitation or none, both airspeeds), 180 s each, on development seeds from
  :data:`CALIBRATION_SEED` (apart from the training, evaluation and scoring seeds), about
  :data:`CALIBRATION_HOURS_PER_LEVEL` flight-hours per turbulence level (some 2.5 flights a
  second on 2 cores); a flight that leaves the envelope is left out, as the scorecard does.
- **A rule meets the budget** when the one-sided 95 % Poisson upper bound of its false-alarm
  rate on its level's calibration hours is within the budget. With ``3 / budget`` hours or
  more (30 h for 0.1 per hour) that means: no false alarm at all (the "rule of three").
- **Among the rules that meet it** (a grid of thresholds x persistences, fixed before any
  calibration flight was flown), the one that finds most of the detector's own faults on the
  training's evaluation flights of that level (development seeds the models never trained
  on), then the smallest median delay, then the lower threshold. If none meets it, the rule
  with the fewest calibration false alarms, then the same order, and the manifest says
  ``meets_budget: false``.

A rule per level, not one for all: with one rule (the first calibration, 2026-12-21, 57.7 h
over all levels) the elevator model met the budget only at the grid's corner, 0.999 for 200
samples, finding 6 of its 18 evaluation faults, because its false alarms come from a few
moderate-turbulence flights near the stall where the model is off for seconds on end, and a
fault's residual is a transient the controller takes back within seconds. That choice of a
rule per level was made after seeing that calibration run (development flights only).

The same rule, grid and flights set the paper's models' rule too (since 2026-12-22), on the
filtered IMU they classify instead of the innovations (``swift-fdi calibrate-alarm`` flies
the features the model directory's manifest names): in turbulence no rule of the grid keeps
the paper's elevator model within the budget (docs/estimator.md).

The calibration flights are never scored; the scorecard's seeds (>= 1,000,000) are the test.
Choosing the smallest persistence that saw no alarm is itself a selection on the calibration
hours, so the bound is a little optimistic for the rule chosen; the scorecard says how much.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
import math

import numpy as np

from swift_fdi.core.budget import FA_BUDGET_PER_HOUR
from swift_fdi.core.hysteresis import set_indices
from swift_fdi.scorecard.protocol import STANDARD, TURBULENCE_LEVELS, FlightSpec
from swift_fdi.scorecard.scoring import HOUR_S, poisson_upper95

#: First seed of the calibration flights (development seeds).
CALIBRATION_SEED = 607000
#: Calibration flight-hours per turbulence level: at least 3 / budget (30 h at 0.1 per hour,
#: where no false alarm is allowed), with a margin for the flights that leave the envelope.
CALIBRATION_HOURS_PER_LEVEL = 36.0
CALIBRATION_FLIGHT_S = 180.0
#: The grid the rule is chosen from (thresholds on P(fault); persistences in samples).
THRESHOLDS: tuple[float, ...] = (0.7, 0.8, 0.9, 0.95, 0.98, 0.99, 0.995, 0.999)
PERSISTENCES: tuple[int, ...] = (25, 35, 50, 75, 100, 150, 200)


def calibration_plan(
    hours_per_level: float = CALIBRATION_HOURS_PER_LEVEL, seed: int = CALIBRATION_SEED
) -> list[FlightSpec]:
    """Nominal flights of every scorecard condition, ``hours_per_level`` per turbulence
    level, seeds from ``seed`` on."""
    if not (math.isfinite(hours_per_level) and hours_per_level > 0):
        raise ValueError(f'calibration hours must be > 0, got {hours_per_level}')
    specs = []
    for t in TURBULENCE_LEVELS:
        level = [c for c in STANDARD.conditions() if c.turbulence == t]
        per = max(1, math.ceil(hours_per_level * HOUR_S / CALIBRATION_FLIGHT_S / len(level)))
        for cond in level:
            for _ in range(per):
                i = len(specs)
                specs.append(
                    FlightSpec(i, cond, None, seed + i, math.inf, 1.0, CALIBRATION_FLIGHT_S)
                )
    return specs


def posterior_trace(p1_batch: Callable[[np.ndarray], np.ndarray], flight: dict) -> np.ndarray:
    """P(fault) of each sample of ``flight`` (NaN where it has no feature row: no sample
    reaches the node there, and a NaN is never above a threshold)."""
    X = flight['X']
    ok = np.isfinite(X).all(axis=1)
    p = np.full(len(X), np.nan)
    if ok.any():
        p[ok] = p1_batch(X[ok])
    return p


@dataclass(frozen=True)
class RuleScores:
    """Every grid rule's false alarms on the calibration hours and its detections on the
    evaluation flights (arrays of thresholds x persistences)."""

    thresholds: tuple[float, ...]
    persistences: tuple[int, ...]
    calibration_hours: float
    calibration_alarms: np.ndarray
    faults: int
    found: np.ndarray
    delay_median_s: np.ndarray
    evaluation_alarms: np.ndarray
    evaluation_hours: float


def alarm_outcome(
    t_s: np.ndarray, p: np.ndarray, fault_time_s: float, threshold: float, persistence: int
) -> tuple[int, float | None]:
    """The node's hysteresis over a P(fault) trace ``p`` stamped ``t_s``: the alarms it
    raises before ``fault_time_s`` (inf: a nominal flight), and the delay of its first at
    or after it (None: none)."""
    on_t = t_s[set_indices(p > threshold, persistence)]
    after = on_t[on_t >= fault_time_s]
    return int((on_t < fault_time_s).sum()), float(after[0] - fault_time_s) if len(after) else None


def score_rules(
    calibration: Sequence[np.ndarray],
    evaluation: Sequence[tuple[np.ndarray, np.ndarray, float, bool]],
    calibration_hours: float,
    thresholds: Sequence[float] = THRESHOLDS,
    persistences: Sequence[int] = PERSISTENCES,
) -> RuleScores:
    """``calibration``: P(fault) traces of nominal flights; ``evaluation``: (stamps, P(fault),
    fault time (inf: none), whether the fault is this detector's) per flight."""
    shape = (len(thresholds), len(persistences))
    cal = np.zeros(shape, dtype=int)
    found = np.zeros(shape, dtype=int)
    fa = np.zeros(shape, dtype=int)
    delay = np.full(shape, np.nan)
    eval_s = 0.0
    for t, _, t_f, _ in evaluation:
        eval_s += min(t_f, t[-1]) - t[0]
    faults = sum(own for *_, own in evaluation)
    peak = [np.nanmax(p, initial=0.0) for p in calibration]
    for i, thr in enumerate(thresholds):
        above = [p for p, top in zip(calibration, peak, strict=True) if top > thr]
        for j, n in enumerate(persistences):
            cal[i, j] = sum(len(set_indices(p > thr, n)) for p in above)
            delays = []
            for t, p, t_f, own in evaluation:
                before, d = alarm_outcome(t, p, t_f, thr, n)
                fa[i, j] += before
                if own and d is not None:
                    delays.append(d)
            found[i, j] = len(delays)
            if delays:
                delay[i, j] = float(np.median(delays))
    return RuleScores(
        tuple(float(x) for x in thresholds),
        tuple(int(n) for n in persistences),
        float(calibration_hours),
        cal,
        faults,
        found,
        delay,
        fa,
        eval_s / HOUR_S,
    )


def choose_rule(scores: RuleScores, budget_per_hour: float = FA_BUDGET_PER_HOUR) -> dict:
    """The rule the module docstring describes, with what it was chosen from (the
    manifest's ``alarm`` entry of a detector)."""
    upper = np.vectorize(lambda c: poisson_upper95(int(c), scores.calibration_hours))(
        scores.calibration_alarms
    )
    meets = upper <= budget_per_hour
    pool = meets if meets.any() else scores.calibration_alarms == scores.calibration_alarms.min()
    cells = [(i, j) for i, j in zip(*np.nonzero(pool), strict=True)]

    def key(c: tuple[int, int]) -> tuple:
        i, j = c
        d = scores.delay_median_s[i, j]
        return (-scores.found[i, j], math.inf if np.isnan(d) else d, scores.thresholds[i], j)

    i, j = min(cells, key=key)
    d = scores.delay_median_s[i, j]
    return {
        'threshold': scores.thresholds[i],
        'persistence_samples': scores.persistences[j],
        'meets_budget': bool(meets[i, j]),
        'calibration': {
            'hours': round(scores.calibration_hours, 3),
            'false_alarms': int(scores.calibration_alarms[i, j]),
            'fa_per_hour_upper95': float(upper[i, j]),
        },
        'evaluation': {
            'faults': int(scores.faults),
            'found': int(scores.found[i, j]),
            'delay_median_s': None if np.isnan(d) else float(d),
            'false_alarms': int(scores.evaluation_alarms[i, j]),
            'nominal_hours': round(scores.evaluation_hours, 3),
        },
        'grid': {
            'thresholds': list(scores.thresholds),
            'persistence_samples': list(scores.persistences),
            'calibration_false_alarms': scores.calibration_alarms.tolist(),
            'evaluation_found': scores.found.tolist(),
            'evaluation_delay_median_s': [
                [None if np.isnan(x) else round(float(x), 3) for x in row]
                for row in scores.delay_median_s
            ],
        },
    }


CHOSEN_BY = (
    "per turbulence level, the rules whose 95 % upper false-alarm rate on that level's "
    'calibration hours is within the budget (else the fewest calibration false alarms); of '
    'those, most own faults found on the evaluation flights of that level, then the smallest '
    'median delay, then the lower threshold'
)


def _fmt_s(x: float | None) -> str:
    return 'none' if x is None else f'{x:.2f} s'


def calibrate_detectors(
    p1_batch: dict[str, Callable[[np.ndarray], np.ndarray]],
    calibration_flights: list[dict],
    evaluation_flights: list[dict],
    budget_per_hour: float = FA_BUDGET_PER_HOUR,
    log: Callable[[str], None] = print,
) -> dict[str, dict]:
    """Each detector's (``elevator``, ``aileron``) ``alarm`` manifest entry, a rule per
    turbulence level, from the flights of
    :func:`~swift_fdi.learn.residual_training.fly_features` (the features the models classify)."""
    levels = [
        t for t in TURBULENCE_LEVELS if any(f['turbulence'] == t for f in calibration_flights)
    ]
    if not levels:
        raise ValueError('no calibration flight was flown to the end: nothing to calibrate on')
    out = {}
    for surface, p1 in p1_batch.items():
        by_level = {}
        for level in levels:
            cal_f = [f for f in calibration_flights if f['turbulence'] == level]
            hours = sum(f['t_s'][-1] - f['t_s'][0] for f in cal_f) / HOUR_S
            cal = [posterior_trace(p1, f) for f in cal_f]
            ev = [
                (f['t_s'], posterior_trace(p1, f), f['fault_time_s'], f['surface'] == surface)
                for f in evaluation_flights
                if f['turbulence'] == level
            ]
            rule = choose_rule(score_rules(cal, ev, hours), budget_per_hour)
            rule['calibration']['flights'] = len(cal_f)
            by_level[level] = rule
            c, e = rule['calibration'], rule['evaluation']
            log(
                f'{surface}, turbulence {level}: P(fault) > {rule["threshold"]:g} for '
                f'{rule["persistence_samples"]} samples: {c["false_alarms"]} false alarms in '
                f'{c["hours"]:.1f} calibration hours (95 % upper '
                f'{c["fa_per_hour_upper95"]:.3f}/h, budget {budget_per_hour:g}'
                f'{"" if rule["meets_budget"] else ", NOT met"}); {e["found"]} of '
                f'{e["faults"]} evaluation faults found, median delay '
                f'{_fmt_s(e["delay_median_s"])}'
            )
        out[surface] = {
            'budget_per_hour': float(budget_per_hour),
            'seed_first': CALIBRATION_SEED,
            'chosen_by': CHOSEN_BY,
            'by_turbulence': by_level,
        }
    return out
