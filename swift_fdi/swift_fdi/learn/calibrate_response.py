"""The control-response monitor's thresholds from simulated fault-free flights.

:func:`calibrate_budget` (``swift-fdi calibrate-response``, part of ``make models``) sets them
from the false-alarm budget, by the rule the residual SVMs' alarm is set by
(:mod:`swift_fdi.learn.alarm_rule`, one home for it): per turbulence level the flight expects,
on that level's calibration flights (the alarm rule's: every scorecard condition, 36 flight-
hours a level, development seeds from 607,000), the CUSUM thresholds whose 95 % upper
false-alarm rate is within the budget (no false alarm in 36 h); of those, the one that finds
most of its surface's faults on the residual models' evaluation flights of that level
(development seeds from 606,500), then the smaller median delay, then the lower threshold.
Each channel is set alone (pitch rate for elevator faults, roll rate for aileron ones); the
monitor alarms on either, so its own rate is at most their sum.

The rule before it was 1.5 times the largest score of six calm and light flights (seeds
400-405) plus 1: thresholds of 1.0, and on the scorecard 13 false alarms in 20.25
flight-hours, most in calm air.
"""

from __future__ import annotations

import math

import numpy as np
from swift_msgs_py.names import TURBULENCE_LEVELS
from swift_sim.airframe import SURFACES

from swift_fdi.core.budget import FA_BUDGET_PER_HOUR
from swift_fdi.core.control_response import DEFAULTS, PAIRS, SIL_CHANNELS, pairs_of
from swift_fdi.core.residual import ResponseParams, cusum, residual_series, statistic
from swift_fdi.offline.batch import stream_filter_batch
from swift_fdi.scorecard.scoring import HOUR_S

#: The seeds of the rule before the budget's (six calm and light flights): still reserved,
#: so that no campaign reuses them.
CALIBRATION_SEEDS = (400, 401, 402, 403, 404, 405)


def flight_scores(flight, params: ResponseParams) -> dict[str, np.ndarray]:
    """Each channel's CUSUM over a simulated flight (its noisy IMU, filtered as the graph
    filters it, against its demands). The gain statistic runs in the compiled kernel
    (:func:`swift_fdi.offline.residual_batch.gain_statistic`, tested equal to the node's
    class), the others in the node's class."""
    from swift_fdi.offline.residual_batch import gain_statistic

    filtered, _ = stream_filter_batch(flight.t_s, flight.imu)
    scores = {}
    for ch in SIL_CHANNELS:
        u, y = pairs_of(flight.command, filtered)[ch.name]
        if params.statistic == 'gain':
            z = gain_statistic(ch, u, y, params.forgetting, params.scale_window)
        else:
            ze, zg = residual_series(
                ch, u, y, params.forgetting, params.horizon, params.scale_window
            )
            z = statistic(ze, zg, params.statistic)
        z[: params.warmup] = np.nan
        scores[ch.name] = cusum(z, params.drift)
    return scores


#: The CUSUM thresholds the budget rule chooses from (normalised units; the drift is 3).
BUDGET_THRESHOLDS: tuple[float, ...] = (
    1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0, 50.0, 70.0, 100.0, 150.0, 200.0, 300.0,
    500.0, 700.0, 1000.0,
)  # fmt: skip
#: Which surface's faults each channel is for.
CHANNEL_SURFACE = {name: SURFACES[d] for name, (d, _) in PAIRS.items()}


def spec_scores(spec, params: ResponseParams) -> dict | None:
    """Fly a :class:`~swift_fdi.scorecard.protocol.FlightSpec` and return its channels'
    CUSUMs with its stamps, level, fault time (inf: none) and faulty surface; None for a
    flight that left the envelope."""
    from swift_sim.flight import simulate
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        flight = simulate(spec.scenario())
        if not flight.ok:
            return None
        scores = flight_scores(flight, params)
    cell = spec.cell
    return {
        't_s': np.asarray(flight.t_s, dtype=float),
        'turbulence': spec.condition.turbulence,
        'fault_time_s': spec.fault_time_s if cell is not None else math.inf,
        'surface': None if cell is None else cell.surface,
        'scores': scores,
    }


def fly_scores(specs, params: ResponseParams, n_jobs: int = 2, desc: str = 'flights') -> list:
    """:func:`spec_scores` of every spec in parallel (joblib), with a progress bar; the
    flights that left the envelope left out."""
    from joblib import Parallel, delayed
    from tqdm.auto import tqdm

    out = Parallel(n_jobs=n_jobs, return_as='generator')(
        delayed(spec_scores)(s, params) for s in specs
    )
    return [f for f in tqdm(out, total=len(specs), desc=desc, leave=False) if f is not None]


def calibrate_budget(
    calibration: list[dict],
    evaluation: list[dict],
    budget_per_hour: float = FA_BUDGET_PER_HOUR,
    log=print,
) -> tuple[ResponseParams, dict]:
    """The parameters with thresholds per turbulence level by the budget rule (module
    docstring; the flights of :func:`fly_scores`), and what each was chosen from (the
    parameter file's ``calibration`` entry). ``threshold`` is the ``light`` level's, the
    node's default."""
    from swift_fdi.learn.alarm_rule import choose_rule, score_rules

    levels = [t for t in TURBULENCE_LEVELS if any(f['turbulence'] == t for f in calibration)]
    if not levels:
        raise ValueError('no calibration flight was flown to the end: nothing to calibrate on')
    params = ResponseParams(threshold={c.name: 1.0 for c in SIL_CHANNELS}, **DEFAULTS)
    by_level: dict[str, dict[str, float]] = {}
    record: dict = {'budget_per_hour': float(budget_per_hour), 'by_turbulence': {}}
    for level in levels:
        cal = [f for f in calibration if f['turbulence'] == level]
        hours = sum(f['t_s'][-1] - f['t_s'][0] for f in cal) / HOUR_S
        by_level[level], record['by_turbulence'][level] = {}, {}
        for ch in SIL_CHANNELS:
            ev = [
                (f['t_s'], f['scores'][ch.name], f['fault_time_s'],
                 f['surface'] == CHANNEL_SURFACE[ch.name])
                for f in evaluation
                if f['turbulence'] == level
            ]  # fmt: skip
            scores = score_rules(
                [f['scores'][ch.name] for f in cal],
                ev,
                hours,
                BUDGET_THRESHOLDS,
                (params.persistence,),
            )
            rule = choose_rule(scores, budget_per_hour)
            rule['calibration']['flights'] = len(cal)
            by_level[level][ch.name] = rule['threshold']
            record['by_turbulence'][level][ch.name] = rule
            c, e = rule['calibration'], rule['evaluation']
            delay = e['delay_median_s']
            log(
                f'{ch.name}, turbulence {level}: CUSUM > {rule["threshold"]:g} for '
                f'{params.persistence} samples: {c["false_alarms"]} false alarms in '
                f'{c["hours"]:.1f} calibration hours (95 % upper '
                f'{c["fa_per_hour_upper95"]:.3f}/h, budget {budget_per_hour:g}'
                f'{"" if rule["meets_budget"] else ", NOT met"}); {e["found"]} of '
                f'{e["faults"]} {CHANNEL_SURFACE[ch.name]} evaluation faults found, median '
                f'delay {"none" if delay is None else f"{delay:.2f} s"}'
            )
    params.threshold_by_turbulence = by_level
    params.threshold = dict(by_level.get('light', by_level[levels[0]]))
    return params, record


def simulated_flights(seeds, faults=(), duration_s: float = 150.0) -> list:
    """Closed-loop (LQR) SIL-like flights: the simulator node's scenario, one per seed,
    turbulence light on odd seeds."""
    from swift_control.lqr import design_controller
    from swift_sim.excitation import default_maneuvers
    from swift_sim.flight import simulate
    from swift_sim.imu import SMALL_UAV_NOISE_STD, ImuModel
    from swift_sim.scenario import CRUISE_SPEED_MPS, Scenario

    ctrl = design_controller('lqr', CRUISE_SPEED_MPS)
    return [
        simulate(
            Scenario(
                duration_s=duration_s,
                airspeed_mps=CRUISE_SPEED_MPS,
                faults=tuple(faults),
                maneuvers=default_maneuvers(duration_s, lateral=True),
                imu=ImuModel(noise_std=SMALL_UAV_NOISE_STD),
                turbulence='light' if seed % 2 else 'none',
                seed=seed,
                controller=ctrl,
                name=f'calibration_{seed}',
            )
        )
        for seed in seeds
    ]
