"""The detector and isolator decisions: persistence, NaN, gaps, stale input, settings."""

from __future__ import annotations

import math

import numpy as np
import pytest
from swift_fdi.core.monitor import DetectorMonitor, IsolatorMonitor
from swift_msgs_py.levels import ERROR, OK, STALE, WARN


def _detector(**kw) -> DetectorMonitor:
    return DetectorMonitor(lambda x: x[0], 'test@0', 50.0, **kw)  # p_fault = first feature


def _feed(m: DetectorMonitor, t0: float, values: list[float]) -> list[int]:
    levels = []
    for i, v in enumerate(values):
        m.update(t0 + i * 0.02, np.array([v, 0, 0, 0, 0, 0.0]))
        levels.append(m.level)
    return levels


def test_one_outlier_raises_nothing_and_persistence_confirms():
    m = _detector(threshold=0.7, persistence=5, latch=False)
    assert _feed(m, 0.0, [0.1] * 10 + [0.99] + [0.1] * 10)[-1] == OK
    assert m.fault_detected_at_s is None
    levels = _feed(m, 1.0, [0.9] * 6)
    assert levels[3] == OK and levels[4] == ERROR  # the fifth sample above confirms
    assert m.fault_detected_at_s == pytest.approx(1.08)
    # back to nominal after as many samples below; the first detection stays on record
    levels = _feed(m, 2.0, [0.1] * 5)
    assert levels[-1] == OK and m.fault_detected_at_s == pytest.approx(1.08)
    assert m.alarms == 1


def test_a_confirmed_fault_latches_until_reset_and_is_confirmed_again_after():
    m = _detector(threshold=0.7, persistence=5)
    assert _feed(m, 0.0, [0.1] * 10 + [0.99] + [0.1] * 10)[-1] == OK  # an outlier: nothing
    assert m.latched_since_s is None and m.status().values['latched_since'] == ''
    assert _feed(m, 1.0, [0.9] * 5)[-1] == ERROR
    # the evidence fades (the controller compensates): the fault stays reported
    levels = _feed(m, 1.1, [0.1] * 100 + [0.9] * 5 + [0.1] * 96)  # back for a moment
    assert set(levels) == {ERROR} and m.alarm
    assert 'latched since 1.08 s' in m.message and m.status().values['latched_since'] == '1.08'
    # degraded input does not hide a confirmed fault: ERROR, naming what was refused
    assert not m.update(5.12, np.full(6, math.nan)) and m.level == ERROR
    assert 'rejected (NaN/Inf)' in m.message
    # no input: STALE over it; the latched ERROR is back with the samples
    assert m.check_stale(7.0) and m.level == STALE
    _feed(m, 7.1, [0.1])  # (a gap: WARN for one sample)
    assert _feed(m, 7.12, [0.1])[-1] == ERROR
    # the reset releases it; a fault still there is confirmed again after `persistence`
    changed, what = m.reset_alarm()
    assert changed and m.level == OK and '1.08' in what and m.latched_since_s is None
    assert m.reset_alarm() == (False, 'nothing was latched')
    levels = _feed(m, 7.14, [0.9] * 5)
    assert levels[3] == OK and levels[4] == ERROR and m.latched_since_s == pytest.approx(7.22)
    assert m.alarms == 2 and m.fault_detected_at_s == pytest.approx(1.08)  # two, not three


def test_nan_is_rejected_counted_and_warned_then_recovers():
    m = _detector()
    _feed(m, 0.0, [0.1] * 3)
    assert m.update(0.06, np.array([math.nan] * 6)) and m.level == WARN
    assert m.rejected == 1 and m.samples == 3
    assert m.update(0.08, np.zeros(6)) and m.level == OK
    m.update(0.10, np.zeros(5))
    assert m.level == WARN and 'shape' in m.message
    assert m.update(0.12, np.zeros(6)) and m.level == OK
    assert m.reject("imu frame_id 'imu_link'") and m.level == WARN and 'imu_link' in m.message
    assert m.rejected == 3 and m.samples == 5


def test_gap_warns_and_stale_after_silence():
    m = _detector(stale_after_s=1.0)
    assert m.level == STALE  # nothing received yet
    _feed(m, 0.0, [0.1] * 3)
    assert m.level == OK
    m.update(0.5, np.zeros(6))  # 0.46 s after the last: more than 5 periods
    assert m.level == WARN and m.gaps == 1
    assert not m.check_stale(1.2)
    assert m.check_stale(1.6) and m.level == STALE
    _feed(m, 2.0, [0.1, 0.1])
    assert m.level == OK


def test_a_thin_window_gives_no_verdict_and_the_full_stream_decides_again():
    """Every other sample lost or refused upstream (a 25 Hz stream): the filtered mean is
    over 13 of its 25 samples, noisier than the models know, so however high p_fault goes
    the detector says WARN and raises nothing; the full stream confirms again."""
    m = _detector(threshold=0.7, persistence=25)
    assert set(_feed(m, 0.0, [0.1] * 5)) == {OK}  # the warm-up is not thin
    _feed(m, 0.1, [0.1] * 45)
    levels = []
    for i in range(100):  # 4 s at 25 Hz, p_fault 0.9 from 0.6 s on
        m.update(1.0 + 0.04 * i, np.array([0.1 if i < 15 else 0.9, 0, 0, 0, 0, 0.0]))
        levels.append(m.level)
    assert ERROR not in levels and levels[-1] == WARN, levels
    assert 'holds 13 of its 25 samples' in m.message and m.thin > 80
    assert m.status().values['thin_samples'] == str(m.thin)
    # at 50 Hz again: the window refills (15 of 25 after 0.12 s), then 25 periods confirm
    levels = _feed(m, 5.0, [0.9] * 40)
    assert levels[3] == WARN and ERROR in levels
    assert 5.5 <= m.fault_detected_at_s <= 5.7, m.fault_detected_at_s


def test_detector_refuses_bad_settings():
    for kw in (
        {'threshold': 1.5},
        {'persistence': 0},
        {'stale_after_s': 0.0},
        {'window': 2.5},
        {'window': 0},
        {'min_window_fill': 1.5},
    ):
        with pytest.raises(ValueError):
            _detector(**kw)


def test_isolator_decides_on_the_episode_mean():
    iso = IsolatorMonitor(lambda x: x[0], 'iso@0', latch=False)
    assert iso.update(0.0, np.full(6, 0.9)) is False  # no fault reported: nothing to do
    iso.set_detectors(('elevator',))
    assert iso.level == WARN
    for v in (0.9, 0.2, 0.1, 0.1):
        iso.update(1.0, np.array([v, 0, 0, 0, 0, 0]))
    assert iso.surface == 'elevator' and iso.level == ERROR
    assert float(iso.status().values['p_elevator']) == pytest.approx(1 - 0.325)
    iso.set_detectors(())
    assert iso.level == OK and 'elevator' in iso.message


def test_the_isolator_latches_its_surface_and_the_episode_goes_on():
    """A detector that clears and raises again does not start a new episode (the mean keeps
    its samples), so the surface does not flip on a few samples; reset releases it."""
    iso = IsolatorMonitor(lambda x: x[0], 'iso@0')
    iso.set_detectors(('elevator',))
    for v in (0.1, 0.2, 0.1, 0.2):
        iso.update(1.0, np.array([v, 0, 0, 0, 0, 0]))
    assert iso.level == ERROR and iso.surface == 'elevator'
    iso.set_detectors(())
    assert iso.level == ERROR and 'latched since 1.00 s' in iso.message
    assert iso.status().values['latched_since'] == '1'
    iso.set_detectors(('aileron',))  # raised again: two aileron-looking samples
    for v in (0.9, 0.9):
        iso.update(2.0, np.array([v, 0, 0, 0, 0, 0]))
    assert iso.surface == 'elevator'  # mean 0.4 over the one episode (unlatched: aileron)
    iso.set_detectors(())
    changed, _ = iso.reset_alarm()
    assert changed and iso.level == OK and iso.surface == '' and iso.latched_since_s is None


def test_commands_that_stop_suspend_the_verdict_and_it_is_earned_again():
    m = _detector(threshold=0.7, persistence=5, commands_timeout_s=0.5)
    # no command heard yet (an IMU-only graph): the rule is off, the alarm works
    assert _feed(m, 0.0, [0.9] * 5)[-1] == ERROR
    m = _detector(threshold=0.7, persistence=5, commands_timeout_s=0.5)
    for i in range(10):
        m.commands_heard(i * 0.02)
    assert _feed(m, 0.0, [0.1] * 10)[-1] == OK
    # the controller dies at 0.18 s: 0.5 s later the detector says so, with no verdict
    m.received(0.6)
    assert not m.check_stale(0.6)
    m.received(0.7)
    assert m.check_stale(0.7) and m.level == WARN
    assert 'no actuator commands' in m.message
    # what the aircraft does open loop looks like a fault to the closed-loop model: no alarm
    assert set(_feed(m, 0.7, [0.99] * 50)) == {WARN} and m.alarms == 0
    # commands back: the persistence starts over
    assert m.commands_heard(1.69) and m.level == OK
    levels = _feed(m, 1.70, [0.99] * 5)
    assert levels[:4] == [OK] * 4 and levels[4] == ERROR
    m.configure(commands_timeout_s=0.0)  # off
    with pytest.raises(ValueError, match='commands_timeout'):
        m.configure(commands_timeout_s=-1.0)
