"""The servo-output monitor (swift_fdi/servo_output.py): evidence that a surface output is
held, learned from the same flight; pairs; refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from swift_fdi.servo_output import ServoChannel, ServoOutputMonitor, servo_scores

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
    chans = [ServoChannel('left', 4, 'right'), ServoChannel('right', 5, 'left')]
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
    with pytest.raises(ValueError, match='partner'):
        ServoOutputMonitor([ServoChannel('a', 0, 'b')], {'a': 1.0})
