"""The control-response monitor of the SWIFT graph: its channels and its parameter file.

In the simulator the command/response pairs are the surface demands (the controller's
command plus the pilot's inputs, ``/swift/actuators/demand``) against the body rates they
drive (the filtered IMU): elevator -> pitch rate q, aileron -> roll rate p. A loss of
effectiveness scales the response to the demand: the RLS model's control gain moves off its
slow mean at once (:mod:`swift_fdi.core.residual`).

:func:`swift_fdi.learn.calibrate_response.calibrate` sets the thresholds from simulated
fault-free flights; :func:`save_params` writes them to ``control_response.json`` beside the models
(plain JSON: nothing to unpickle), which the node loads.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from swift_msgs_py.names import TURBULENCE_LEVELS

from swift_fdi.core.residual import ResponseChannel, ResponseParams

#: File name of the calibrated parameters, in a model folder.
PARAMS_FILE = 'control_response.json'
#: The file's ``format`` field, written and checked here only.
PARAMS_FORMAT = 'swift_fdi control response 1'
#: The pairs at the IMU's 50 Hz: (channel, demand column, IMU column of (ax..r) FRD).
SIL_CHANNELS = [ResponseChannel('pitch_rate'), ResponseChannel('roll_rate')]
PAIRS = {'pitch_rate': (0, 4), 'roll_rate': (1, 3)}  # elevator -> q, aileron -> p
#: Fixed choices at 50 Hz: 30 s of warm-up and scale window, the gain-change statistic (the
#: simulation error rose as much in turbulence as after a fault, on calibration seeds),
#: CUSUM drift of 3 normalised units held for 0.1 s.
RATE_HZ = 50.0
DEFAULTS = dict(
    drift=3.0,
    persistence=5,
    warmup=1500,
    forgetting=0.99,
    horizon=10,
    scale_window=1500,
    statistic='gain',
)
#: A demand older than this (sim s) does not describe a sample (the node and the replay).
DEMAND_MAX_AGE_S = 0.1


def pairs_of(demand: np.ndarray, imu_filtered_frd: np.ndarray) -> dict[str, tuple]:
    """The channels' (demand, response) columns from (n, 4) demands and (n, 6) rows."""
    return {n: (demand[:, d], imu_filtered_frd[:, i]) for n, (d, i) in PAIRS.items()}


def save_params(
    params: ResponseParams, path: str | Path, note: str = '', calibration: dict | None = None
) -> Path:
    """Write ``params`` to ``path`` as :func:`load_params` reads them, with what they were
    chosen from (``calibration``, not read back), through a temporary file renamed at the
    end (a reader never sees half a file)."""
    path = Path(path)
    body = {
        'format': PARAMS_FORMAT,
        'channels': [c.name for c in SIL_CHANNELS],
        'note': note,
        **params.to_dict(),
    }
    if calibration is not None:
        body['calibration'] = calibration
    tmp = path.with_name(f'.{path.name}.tmp')
    tmp.write_text(json.dumps(body, indent=1, sort_keys=True) + '\n')
    tmp.replace(path)
    return path


def load_params(path: str | Path) -> ResponseParams:
    """The parameters in ``path``; ValueError naming what is wrong with the file."""
    path = Path(path)
    try:
        body = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f'{path}: cannot read the control-response parameters: {exc}') from None
    if not isinstance(body, dict) or body.get('format') != PARAMS_FORMAT:
        raise ValueError(f'{path}: not a control-response parameter file')
    fields = [k for k in ResponseParams.__dataclass_fields__ if k != 'threshold_by_turbulence']
    try:
        params = ResponseParams(
            **{k: body[k] for k in fields},
            threshold_by_turbulence=body.get('threshold_by_turbulence'),
        )
    except KeyError as exc:
        raise ValueError(f'{path}: missing {exc.args[0]!r}') from None
    sets = {'threshold': params.threshold}
    by = params.threshold_by_turbulence
    if by is not None:
        if not isinstance(by, dict) or set(by) - set(TURBULENCE_LEVELS) or not by:
            raise ValueError(
                f'{path}: threshold_by_turbulence must map levels of {list(TURBULENCE_LEVELS)}'
            )
        sets.update({f'threshold_by_turbulence[{t}]': v for t, v in by.items()})
    for where, thr in sets.items():
        missing = [c.name for c in SIL_CHANNELS if c.name not in (thr or {})]
        if missing:
            raise ValueError(f'{path}: no {where} for {missing}')
        bad = [n for n, v in thr.items() if not (isinstance(v, int | float) and v > 0)]
        if bad:
            raise ValueError(f'{path}: {where} of {bad} must be a number > 0')
    return params
