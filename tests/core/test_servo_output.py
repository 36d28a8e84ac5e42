"""The servo-output monitor: evidence that a surface output is held, and its refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from swift_fdi.core.servo_output import ServoChannel, ServoOutputMonitor, servo_scores

RATE_HZ = 3.0  # ALFA's rc/out


def _pwm(n: int, rng: np.random.Generator, p_same: float) -> np.ndarray:
    """A healthy output (us): a random walk that stays put with probability ``p_same``."""
    steps = rng.integers(1, 20, n) * rng.choice([-1, 1], n)
    steps[rng.random(n) < p_same] = 0
    return 1500.0 + np.cumsum(steps)


def _run(mon: ServoOutputMonitor, values: dict[str, np.ndarray]) -> float | None:
    for k in range(len(next(iter(values.values())))):
        mon.update(k / RATE_HZ, {n: v[k] for n, v in values.items()})
    return mon.fault_detected_at_s


def _driven(rng: np.random.Generator, drive: np.ndarray, gain: float) -> np.ndarray:
    """A healthy output that follows ``gain`` times its drive's change, quantised to 1 us
    (so a small change of the drive often leaves it still, a large one never), plus a
    rare 1 us jitter."""
    out = np.round(1500.0 + gain * drive)
    jitter = rng.random(len(drive)) < 0.02
    return out + np.cumsum(jitter)


def _found(chans: list[ServoChannel], healthy: dict, held: dict, demand=None, hold=0) -> float:
    """Delay (s) to the first alarm over ``held`` with thresholds set from the monitor's
    own scores over ``healthy`` (1.5x the largest plus 1, as a user would); asserts the
    healthy record raises none and the alarm comes after the hold."""
    dem_h = (
        None
        if demand is None
        else {k: v[: len(next(iter(healthy.values())))] for k, v in demand.items()}
    )
    peaks = servo_scores(chans, healthy, dem_h)
    thr = {c: 1.5 * v[int(10 * RATE_HZ) :].max() + 1.0 for c, v in peaks.items()}
    quiet = ServoOutputMonitor(chans, thr, warmup_s=10.0)
    n = len(next(iter(healthy.values())))
    for k in range(n):
        quiet.update(
            k / RATE_HZ,
            {c: v[k] for c, v in healthy.items()},
            None if dem_h is None else {d: v[k] for d, v in dem_h.items()},
        )
    assert quiet.fault_detected_at_s is None
    mon = ServoOutputMonitor(chans, thr, warmup_s=10.0)
    for k in range(len(next(iter(held.values())))):
        mon.update(
            k / RATE_HZ,
            {c: v[k] for c, v in held.items()},
            None if demand is None else {d: v[k] for d, v in demand.items()},
        )
    at = mon.fault_detected_at_s
    assert at is not None and at >= hold / RATE_HZ
    return at - hold / RATE_HZ


def test_a_held_busy_output_is_found_faster_than_a_held_quiet_one():
    rng = np.random.default_rng(1)
    n, hold = 600, 400
    busy, quiet = _pwm(n, rng, 0.05), _pwm(n, rng, 0.5)
    busy[hold:] = busy[hold]
    quiet[hold:] = quiet[hold]
    chans = [ServoChannel('busy', 0), ServoChannel('quiet', 1)]
    healthy = servo_scores(chans, {'busy': busy[:hold], 'quiet': quiet[:hold]})
    thr = {c: 1.5 * healthy[c].max() + 1.0 for c in healthy}
    found = {}
    for name, held in (('busy', busy), ('quiet', quiet)):
        other = _pwm(n, np.random.default_rng(2), 0.05 if name == 'quiet' else 0.5)
        vals = {name: held, ('quiet' if name == 'busy' else 'busy'): other}
        mon = ServoOutputMonitor(chans, thr, warmup_s=10.0)
        at = _run(mon, vals)
        assert at is not None and at >= hold / RATE_HZ, (name, at)
        assert mon.alarm_channels == [name]
        found[name] = at - hold / RATE_HZ
    assert found['busy'] < found['quiet']
    # healthy: no alarm over the same record before the hold
    mon = ServoOutputMonitor(chans, thr, warmup_s=10.0)
    assert _run(mon, {'busy': busy[:hold], 'quiet': quiet[:hold]}) is None


def test_one_of_a_pair_held_is_found_at_once_and_a_move_clears_it():
    rng = np.random.default_rng(3)
    left = _pwm(300, rng, 0.3)
    right = left.copy()
    left[250:] = left[250]  # right keeps moving
    chans = [ServoChannel('left', 4, ('right',)), ServoChannel('right', 5, ('left',))]
    mon = ServoOutputMonitor(chans, {'left': 8.0, 'right': 8.0}, warmup_s=10.0)
    _run(mon, {'left': left, 'right': right})
    at = mon.fault_detected_at_s
    assert at is not None and 250 / RATE_HZ <= at <= 252 / RATE_HZ
    assert mon.alarm_channels == ['left']
    # alone, the same channel's own stillness builds evidence far more slowly
    solo = ServoOutputMonitor([ServoChannel('left', 4)], {'left': 8.0}, warmup_s=10.0)
    _run(solo, {'left': left})
    assert solo.fault_detected_at_s is None or solo.fault_detected_at_s > at + 1.0
    # the held output moves again: the alarm clears
    assert mon.update(300 / RATE_HZ, {'left': left[-1] + 5.0, 'right': right[-1] + 5.0})
    assert not mon.alarm and mon.score['left'] == 0.0


def test_bad_samples_are_refused_and_change_nothing():
    chans = [ServoChannel('elevator', 1)]
    mon = ServoOutputMonitor(chans, {'elevator': 5.0})
    for k, v in enumerate([1500.0, 1510.0, 1510.0]):
        mon.update(k / RATE_HZ, {'elevator': v})
    before = (mon.samples, dict(mon.score))
    for bad in ({'elevator': math.nan}, {'elevator': math.inf}, {}):
        with pytest.raises(ValueError, match='elevator'):
            mon.update(1.0, bad)
    assert (mon.samples, mon.score) == before
    with pytest.raises(ValueError, match='no threshold'):
        ServoOutputMonitor(chans, {})
    with pytest.raises(ValueError, match='> 0'):
        ServoOutputMonitor(chans, {'elevator': 0.0})
    with pytest.raises(ValueError, match=r"moves_with channels \['b'\]"):
        ServoOutputMonitor([ServoChannel('a', 0, ('b',))], {'a': 1.0})
    with pytest.raises(ValueError, match='demand_step'):
        ServoOutputMonitor([ServoChannel('a', 0, demand='e', demand_step=0.0)], {'a': 1.0})


def test_a_rudder_held_while_its_ailerons_move_hard_is_found_sooner():
    """A rudder mixed from the ailerons: a 1 us aileron move often leaves it still, a large
    one never; held while the ailerons swing, the drive level is what finds it quickly."""
    rng = np.random.default_rng(5)
    n, hold = 900, 600
    # an aileron demand that is sometimes nearly still, sometimes swinging (us)
    swing = np.where((np.arange(n) // 30) % 2 == 0, 1.5, 12.0)
    ail = np.round(1500.0 + np.cumsum(rng.normal(0, 1, n) * swing))
    rud = _driven(rng, ail - 1500.0, 0.5)
    held = rud.copy()
    hold = next(k for k in range(hold, n) if swing[k] > 5.0)  # the ailerons swing
    held[hold:] = held[hold]
    mixed = [ServoChannel('rudder', 3, ('aileron',)), ServoChannel('aileron', 4)]
    alone = [ServoChannel('rudder', 3), ServoChannel('aileron', 4)]
    healthy = {'rudder': rud[:hold], 'aileron': ail[:hold]}
    record = {'rudder': held, 'aileron': ail}
    with_mix = _found(mixed, healthy, record, hold=hold)
    without = _found(alone, healthy, record, hold=hold)
    assert with_mix <= 4.0 / RATE_HZ + 1e-9, with_mix
    assert with_mix < without


def test_an_elevator_held_while_the_pitch_error_grows_is_found_sooner():
    """The loop's demand as the drive: healthy, the elevator follows the pitch error (rad),
    so a still elevator is common when the error hardly changes and rare when it swings."""
    rng = np.random.default_rng(6)
    n = 900
    swing = np.where((np.arange(n) // 25) % 2 == 0, 3e-3, 3e-2)
    err = np.cumsum(rng.normal(0, 1, n) * swing)
    elev = _driven(rng, err, 300.0)  # us per rad
    hold = next(k for k in range(600, n) if swing[k] > 1e-2)
    held = elev.copy()
    held[hold:] = held[hold]
    err_after = err.copy()
    err_after[hold:] = err[hold] + np.cumsum(np.full(n - hold, 0.05))  # pitch runs away
    chans = [ServoChannel('elevator', 1, demand='pitch_error_rad')]
    demand = {'pitch_error_rad': err_after}
    with_demand = _found(chans, {'elevator': elev[:hold]}, {'elevator': held}, demand, hold)
    without = _found(
        [ServoChannel('elevator', 1)], {'elevator': elev[:hold]}, {'elevator': held}, None, hold
    )
    assert with_demand <= 2.0 / RATE_HZ + 1e-9, with_demand
    assert with_demand < without
    # an unknown demand (NaN) is not a bad sample: that message is judged without it
    mon = ServoOutputMonitor(chans, {'elevator': 50.0})
    mon.update(0.0, {'elevator': 1500.0}, {'pitch_error_rad': 0.0})
    mon.update(0.3, {'elevator': 1500.0}, {'pitch_error_rad': math.nan})
    assert mon.samples == 2 and 0.0 < mon.score['elevator'] < 1.0
