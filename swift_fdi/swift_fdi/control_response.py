"""The control-response monitor of the SWIFT graph: its channels, calibration and file.

In the simulator the command/response pairs are the surface demands (the controller's
command plus the pilot's inputs, ``/swift/actuators/demand``) against the body rates they
drive (the filtered IMU): elevator -> pitch rate q, aileron -> roll rate p. A loss of
effectiveness scales the response to the demand: the RLS model's control gain moves off its
slow mean at once (:mod:`swift_fdi.residual`).

:func:`calibrate` sets the thresholds from simulated fault-free flights (calm air and light
turbulence, seeds no evaluation uses) as ``alfa-eval`` sets them from fault-free real
flights; :func:`save_params` writes them to ``control_response.json`` beside the models
(plain JSON: nothing to unpickle), which the node loads.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from swift_fdi.features import stream_filter_batch
from swift_fdi.residual import (
    ResponseChannel,
    ResponseParams,
    cusum,
    held_peak,
    residual_series,
    statistic,
)

#: File name of the calibrated parameters, in a model folder.
PARAMS_FILE = 'control_response.json'
#: The pairs at the IMU's 50 Hz: (channel, demand column, IMU column of (ax..r) FRD).
SIL_CHANNELS = [ResponseChannel('pitch_rate'), ResponseChannel('roll_rate')]
PAIRS = {'pitch_rate': (0, 4), 'roll_rate': (1, 3)}  # elevator -> q, aileron -> p
#: Fixed choices at 50 Hz: 30 s of warm-up and scale window, the gain-change statistic (the
#: simulation error rose as much in turbulence as after a fault, on calibration seeds),
#: CUSUM drift of 3 normalised units held for 0.1 s.
RATE_HZ = 50.0
DEFAULTS = dict(drift=3.0, persistence=5, warmup=1500, forgetting=0.99, horizon=10,
                scale_window=1500, statistic='gain')  # fmt: skip
#: A demand older than this (sim s) does not describe a sample (the node and the replay).
DEMAND_MAX_AGE_S = 0.1
#: Threshold = MARGIN x the largest fault-free score in calibration + 1.
MARGIN = 1.5
CALIBRATION_SEEDS = (400, 401, 402, 403, 404, 405)


def pairs_of(demand: np.ndarray, imu_filtered_frd: np.ndarray) -> dict[str, tuple]:
    """The channels' (demand, response) columns from (n, 4) demands and (n, 6) rows."""
    return {n: (demand[:, d], imu_filtered_frd[:, i]) for n, (d, i) in PAIRS.items()}


def flight_scores(flight, params: ResponseParams) -> dict[str, np.ndarray]:
    """Each channel's CUSUM over a simulated flight (its noisy IMU, filtered as the graph
    filters it, against its demands)."""
    filtered, _ = stream_filter_batch(flight.t_s, flight.imu)
    scores = {}
    for ch in SIL_CHANNELS:
        u, y = pairs_of(flight.command, filtered)[ch.name]
        ze, zg = residual_series(ch, u, y, params.forgetting, params.horizon,
                                 params.scale_window)  # fmt: skip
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


def save_params(params: ResponseParams, path: str | Path, note: str = '') -> Path:
    path = Path(path)
    body = {'format': 'swift_fdi control response 1', 'channels': [c.name for c in SIL_CHANNELS],
            'note': note, **params.to_dict()}  # fmt: skip
    path.write_text(json.dumps(body, indent=1, sort_keys=True) + '\n')
    return path


def load_params(path: str | Path) -> ResponseParams:
    """The parameters in ``path``; ValueError naming what is wrong with the file."""
    path = Path(path)
    try:
        body = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f'{path}: cannot read the control-response parameters: {exc}') from None
    if not isinstance(body, dict) or body.get('format') != 'swift_fdi control response 1':
        raise ValueError(f'{path}: not a control-response parameter file')
    fields = ResponseParams.__dataclass_fields__
    try:
        params = ResponseParams(**{k: body[k] for k in fields})
    except KeyError as exc:
        raise ValueError(f'{path}: missing {exc.args[0]!r}') from None
    missing = [c.name for c in SIL_CHANNELS if c.name not in params.threshold]
    if missing:
        raise ValueError(f'{path}: no threshold for {missing}')
    return params
