"""The control-response calibration on simulated flights: with the shipped thresholds a 50 %
elevator LOE is caught and a nominal flight stays quiet; the budget rule picks, per level, the
lowest threshold no calibration flight reached; the per-level file round-trips and a bad one is
refused."""

from __future__ import annotations

import re

import pytest
from swift_fdi.core.control_response import PARAMS_FILE, SIL_CHANNELS, load_params, pairs_of
from swift_fdi.core.posterior import SHIPPED_MODEL_DIR
from swift_fdi.core.residual import (
    ResponseMonitor,
    first_alarm,
)
from swift_fdi.learn.calibrate_response import flight_scores, simulated_flights
from swift_fdi.offline.batch import stream_filter_batch
from swift_sim.actuators import Fault


def test_sil_elevator_loe_is_caught_in_under_a_second_and_nominal_raises_nothing():
    """Calm air (the thresholds of that level), seeds no calibration saw."""
    params = load_params(SHIPPED_MODEL_DIR / PARAMS_FILE).for_turbulence('none')
    faulty = simulated_flights([600], [Fault('elevator', 'loe', 120.0, 0.5)])[0]
    nominal = simulated_flights([602])[0]
    k = first_alarm(flight_scores(faulty, params), params.threshold, params.persistence)
    assert k is not None and 120.0 <= faulty.t_s[k] <= 121.0
    assert (
        first_alarm(flight_scores(nominal, params), params.threshold, params.persistence) is None
    )
    # the node's class on the same samples, sample by sample: the same alarm
    filtered, _ = stream_filter_batch(faulty.t_s, faulty.imu)
    pairs = pairs_of(faulty.command, filtered)
    mon = ResponseMonitor(SIL_CHANNELS, params)
    for i, t in enumerate(faulty.t_s.tolist()):
        mon.update(t, {n: (u[i], y[i]) for n, (u, y) in pairs.items()})
    assert mon.fault_detected_at_s == pytest.approx(faulty.t_s[k])


def _flight(level: str, peak: float, surface=None, fault_at_s=None, n: int = 9000) -> dict:
    """A stand-in for fly_scores' record: a pitch-rate CUSUM holding ``peak`` for 10 samples
    mid-flight (and, with a fault, rising to 400 from its onset), roll rate flat."""
    import math

    import numpy as np

    t = np.arange(n) * 0.02
    pitch = np.zeros(n)
    pitch[4000:4010] = peak
    if fault_at_s is not None:
        pitch[t >= fault_at_s] = 400.0
    return {
        't_s': t,
        'turbulence': level,
        'fault_time_s': math.inf if fault_at_s is None else fault_at_s,
        'surface': surface,
        'scores': {'pitch_rate': pitch, 'roll_rate': np.zeros(n)},
    }


def test_budget_thresholds_are_the_lowest_without_a_calibration_alarm_per_level():
    from swift_fdi.learn.calibrate_response import calibrate_budget

    # 36 h a level: 720 flights of 180 s; calm air's largest held score 24, light's 4
    calibration = [_flight('none', 24.0 if i == 3 else 2.0) for i in range(720)]
    calibration += [_flight('light', 4.0 if i == 5 else 0.0) for i in range(720)]
    evaluation = [_flight(lv, 0.0, 'elevator', 100.0) for lv in ('none', 'light')]
    evaluation += [_flight('none', 0.0, 'aileron', 100.0)]
    params, record = calibrate_budget(calibration, evaluation, log=lambda _: None)
    assert params.threshold_by_turbulence == {
        'none': {'pitch_rate': 30.0, 'roll_rate': 1.0},
        'light': {'pitch_rate': 5.0, 'roll_rate': 1.0},
    }
    assert params.threshold == params.threshold_by_turbulence['light']  # the node's default
    rule = record['by_turbulence']['none']['pitch_rate']
    assert rule['meets_budget'] and rule['calibration']['false_alarms'] == 0
    assert rule['evaluation']['found'] == 1 and rule['evaluation']['faults'] == 1
    # with too few hours no threshold can show the budget: said so, the fewest alarms kept
    short, rec = calibrate_budget(calibration[:20], evaluation, log=lambda _: None)
    assert short.threshold_by_turbulence['none']['pitch_rate'] == 30.0
    assert not rec['by_turbulence']['none']['pitch_rate']['meets_budget']


def test_per_level_thresholds_round_trip_and_a_bad_file_is_refused(tmp_path):
    import json

    from swift_fdi.core.control_response import DEFAULTS, save_params
    from swift_fdi.core.residual import ResponseParams

    by = {
        'none': {'pitch_rate': 30.0, 'roll_rate': 2.0},
        'light': {'pitch_rate': 5.0, 'roll_rate': 1.0},
    }
    params = ResponseParams(dict(by['light']), threshold_by_turbulence=by, **DEFAULTS)
    path = save_params(params, tmp_path / PARAMS_FILE, 'test', calibration={'x': 1})
    back = load_params(path)
    assert back == params
    assert back.for_turbulence('none').threshold == by['none']
    with pytest.raises(ValueError, match='moderate'):
        back.for_turbulence('moderate')
    body = json.loads(path.read_text())
    for change, words in (
        ({'gale': by['none']}, 'must map levels'),
        ({'none': {'pitch_rate': 3.0}}, "threshold_by_turbulence[none] for ['roll_rate']"),
        ({'none': {'pitch_rate': 0.0, 'roll_rate': 1.0}}, 'must be a number > 0'),
    ):
        path.write_text(json.dumps({**body, 'threshold_by_turbulence': change}))
        with pytest.raises(ValueError, match=re.escape(words)):
            load_params(path)


@pytest.mark.parametrize(
    'args, words',
    [
        (['--hours', '0'], ['--hours']),
        (['--budget', '-1'], ['--budget']),
        (['--jobs', '0'], ['--jobs']),
        (['--out', '/nonexistent/folder/control_response.json'], ['/nonexistent/folder']),
    ],
)
def test_calibrate_response_refuses_in_one_line_and_writes_nothing(tmp_path, capsys, args, words):
    from swift_fdi.cli import main

    out = tmp_path / PARAMS_FILE
    argv = ['calibrate-response', '--out', str(out), *args]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and all(w in err for w in words), err
    assert not out.exists() and not list(tmp_path.iterdir())
