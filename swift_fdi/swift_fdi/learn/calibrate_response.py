"""The control-response monitor's thresholds from simulated fault-free flights.

:func:`calibrate` sets them as ``alfa-eval`` sets them from fault-free real flights (calm air
and light turbulence, seeds no evaluation uses); ``swift-fdi calibrate-response`` (part of
``make models``) writes them with :func:`swift_fdi.core.control_response.save_params`.
"""

from __future__ import annotations

import numpy as np

from swift_fdi.core.control_response import DEFAULTS, SIL_CHANNELS, pairs_of
from swift_fdi.core.hysteresis import held_peak
from swift_fdi.core.residual import ResponseParams, cusum, residual_series, statistic
from swift_fdi.offline.batch import stream_filter_batch

#: Threshold = MARGIN x the largest fault-free score in calibration + 1.
MARGIN = 1.5
CALIBRATION_SEEDS = (400, 401, 402, 403, 404, 405)


def flight_scores(flight, params: ResponseParams) -> dict[str, np.ndarray]:
    """Each channel's CUSUM over a simulated flight (its noisy IMU, filtered as the graph
    filters it, against its demands)."""
    filtered, _ = stream_filter_batch(flight.t_s, flight.imu)
    scores = {}
    for ch in SIL_CHANNELS:
        u, y = pairs_of(flight.command, filtered)[ch.name]
        ze, zg = residual_series(ch, u, y, params.forgetting, params.horizon, params.scale_window)
        z = statistic(ze, zg, params.statistic)
        z[: params.warmup] = np.nan
        scores[ch.name] = cusum(z, params.drift)
    return scores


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


def calibrate(flights: list) -> ResponseParams:
    """Thresholds from fault-free flights: :data:`MARGIN` above the largest score held for
    ``persistence`` samples."""
    params = ResponseParams(threshold={c.name: 1.0 for c in SIL_CHANNELS}, **DEFAULTS)
    peaks = {c.name: 0.0 for c in SIL_CHANNELS}
    for f in flights:
        for name, s in flight_scores(f, params).items():
            peaks[name] = max(peaks[name], held_peak(s, params.persistence))
    params.threshold = {n: MARGIN * v + 1.0 for n, v in peaks.items()}
    return params
