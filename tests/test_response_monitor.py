"""The control-response monitor: RLS, the residual statistics, the decision, the SIL
calibration, and the leave-one-flight-out evaluation on the real flights shipped in bags/."""

from __future__ import annotations

import json
import math
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest
from swift_fdi.core.control_response import PARAMS_FILE, SIL_CHANNELS, load_params, pairs_of
from swift_fdi.core.posterior import SHIPPED_MODEL_DIR
from swift_fdi.core.residual import (
    ChannelModel,
    ResponseChannel,
    ResponseMonitor,
    ResponseParams,
    cusum,
    first_alarm,
    residual_series,
    statistic,
)
from swift_fdi.core.rls import RecursiveLeastSquares
from swift_fdi.learn.calibrate_response import flight_scores, simulated_flights
from swift_fdi.offline.batch import stream_filter_batch
from swift_msgs_py.levels import ERROR, OK, WARN
from swift_sim.actuators import Fault

BAGS = Path(__file__).resolve().parents[1] / 'bags'
BIN = Path(sys.executable).parent


def arx_record(n: int, gain_after: float = 1.0, change_at: int | None = None, seed: int = 0):
    """u: a random binary command; y: y_k = 0.8 y_{k-1} + g 0.2 u_{k-1} + 0.05 + noise."""
    rng = np.random.default_rng(seed)
    u = np.repeat(rng.choice([-1.0, 1.0], size=n // 10 + 1), 10)[:n]
    y = np.zeros(n)
    for k in range(1, n):
        g = gain_after if change_at is not None and k >= change_at else 1.0
        y[k] = 0.8 * y[k - 1] + 0.2 * g * u[k - 1] + 0.05 + 0.002 * rng.standard_normal()
    return u, y


# --- RLS ---------------------------------------------------------------------------------
def test_rls_identifies_and_tracks():
    u, y = arx_record(2000, gain_after=0.3, change_at=1000)
    rls = RecursiveLeastSquares(3, forgetting=0.98)
    for k in range(1, 1000):
        rls.update(np.array([y[k - 1], u[k - 1], 1.0]), y[k])
    assert np.allclose(rls.theta, [0.8, 0.2, 0.05], atol=0.02)
    for k in range(1000, 2000):
        rls.update(np.array([y[k - 1], u[k - 1], 1.0]), y[k])
    assert rls.theta[1] == pytest.approx(0.06, abs=0.02)  # follows the new gain


def test_rls_refuses_nan_and_bounds_the_covariance():
    rls = RecursiveLeastSquares(2, forgetting=0.9, max_trace=50.0)
    for _ in range(500):  # no excitation: plain forgetting would blow P up
        rls.update(np.array([0.0, 1.0]), 1.0)
    assert np.trace(rls.P) <= 50.0 + 1e-9
    before = rls.theta.copy()
    with pytest.raises(ValueError, match='NaN'):
        rls.update(np.array([math.nan, 1.0]), 1.0)
    assert np.array_equal(rls.theta, before)
    with pytest.raises(ValueError, match='forgetting'):
        RecursiveLeastSquares(2, forgetting=1.5)


# --- the residual statistics and the decision ---------------------------------------------
def test_a_gain_change_shows_in_both_statistics():
    ch = ResponseChannel('y', na=1, nb=1)
    u, y = arx_record(3000, gain_after=0.4, change_at=2000)
    ze, zg = residual_series(ch, u, y, 0.99, 10, 500)
    before, after = slice(800, 2000), slice(2000, 2200)
    assert np.nanmax(np.abs(zg[after])) > 3 * np.nanmax(np.abs(zg[before]))
    assert np.nanmax(np.abs(ze[after])) > 2 * np.nanpercentile(np.abs(ze[before]), 99)
    unchanged = residual_series(ch, *arx_record(3000), 0.99, 10, 500)[1]
    assert np.nanmax(np.abs(unchanged[2000:2200])) < np.nanmax(np.abs(zg[after])) / 3


def test_monitor_equals_the_vectorised_rule_and_one_outlier_raises_nothing():
    ch = ResponseChannel('y', na=1, nb=1)
    u, y = arx_record(3000, gain_after=0.4, change_at=2000)
    params = ResponseParams(
        {'y': 5.0},
        drift=3.0,
        persistence=3,
        warmup=500,
        forgetting=0.99,
        horizon=10,
        scale_window=500,
        statistic='both',
    )
    mon = ResponseMonitor([ch], params)
    levels = []
    for k in range(len(y)):
        mon.update(k * 0.02, {'y': (u[k], y[k])})
        levels.append(mon.level)
    ze, zg = residual_series(ch, u, y, 0.99, 10, 500)
    z = statistic(ze, zg, 'both')
    z[:500] = np.nan
    k = first_alarm({'y': cusum(z, 3.0)}, params.threshold, 3)
    assert k is not None and 2000 <= k < 2100
    assert mon.fault_detected_at_s == pytest.approx(k * 0.02)
    assert levels[1999] == OK and ERROR in levels[2000:2100]
    # a lone spike in an unchanged record: the CUSUM drifts it away before persistence
    u2, y2 = arx_record(3000)
    y2[1500] += 0.01
    quiet = ResponseMonitor([ch], params)
    for k in range(len(y2)):
        quiet.update(k * 0.02, {'y': (u2[k], y2[k])})
    assert quiet.fault_detected_at_s is None


def test_monitor_input_problems():
    ch = ResponseChannel('y', na=1, nb=1)
    params = ResponseParams({'y': 5.0}, warmup=10, horizon=2, scale_window=20)
    mon = ResponseMonitor([ch], params, stale_after_s=1.0)
    u, y = arx_record(100)
    for k in range(50):
        mon.update(k * 0.02, {'y': (u[k], y[k])})
    assert mon.level == OK
    assert mon.reject(1.0, 'no demand') and mon.level == WARN
    assert mon.update(1.02, {'y': (u[50], y[50])}) and mon.level == OK
    assert mon.check_stale(3.0) and mon.level == 3  # STALE
    with pytest.raises(ValueError, match='no threshold'):
        ResponseMonitor([ch], ResponseParams({}))


# --- the SIL monitor: calibration file and simulated flights --------------------------------
def test_shipped_parameters_and_refused_files(tmp_path):
    params = load_params(SHIPPED_MODEL_DIR / PARAMS_FILE)
    assert set(params.threshold) == {c.name for c in SIL_CHANNELS}
    bad = tmp_path / 'p.json'
    header = json.dumps({'format': 'swift_fdi control response 1'})
    for text, pattern in [('{', 'cannot read'), ('[]', 'not a control'), (header, 'missing')]:
        bad.write_text(text)
        with pytest.raises(ValueError, match=pattern):
            load_params(bad)


def test_sil_elevator_loe_is_caught_in_under_a_second_and_nominal_raises_nothing():
    """Calm air, seeds the calibration (400-405) never saw."""
    params = load_params(SHIPPED_MODEL_DIR / PARAMS_FILE)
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


# --- the ALFA evaluation on the shipped flights -------------------------------------------------
def test_alfa_eval_on_the_shipped_real_flights(tmp_path):
    """Leave one out over the three converted ALFA flights in bags/ (the SIL bags beside them
    are skipped): the whole command, its report, per-flight plots and JSON."""
    out = tmp_path / 'eval'
    r = subprocess.run(
        [str(BIN / 'swift-fdi'), 'alfa-eval', str(BAGS), '--out', str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    report = json.loads((out / 'report.json').read_text())
    assert report['anchor']['accuracy'] == 0.8636 and 'ALFA' in report['dataset']
    assert set(report['monitors']) == {'response', 'servo', 'both', 'engine'}
    for monitor in report['monitors'].values():
        names = [f['name'] for f in monitor['flights']]
        assert len(names) == 3 and all(n.startswith('carbonZ') for n in names)
        for f in monitor['flights']:
            assert f['correct'] == (
                f['first_alarm_s'] is None
                if f['onset_s'] is None
                else f['first_alarm_s'] is not None and f['first_alarm_s'] >= f['onset_s']
            )
    # the held elevator and ailerons show in rc/out within 3 s, the fault-free flight is quiet
    servo = {f['name']: f for f in report['monitors']['servo']['flights']}
    assert servo['carbonZ_2018-09-11-14-41-38_no_failure']['first_alarm_s'] is None
    # the engine monitor is judged on engine failures and fault-free flights: here the one
    # fault-free flight, which it leaves quiet
    engine = {f['name']: f for f in report['monitors']['engine']['flights']}
    assert engine['carbonZ_2018-09-11-14-41-38_no_failure']['first_alarm_s'] is None
    assert report['monitors']['engine']['totals']['flights'] == 1
    for name in (
        'carbonZ_2018-09-11-14-41-51_elevator_failure',
        'carbonZ_2018-09-11-17-27-13_2_both_ailerons_failure',
    ):
        assert 0.0 <= servo[name]['delay_s'] <= 3.0, servo[name]
    # either monitor's alarm is the combined monitor's
    both = report['monitors']['both']['flights']
    for i, f in enumerate(both):
        firsts = [
            report['monitors'][m]['flights'][i]['first_alarm_s'] for m in ('response', 'servo')
        ]
        firsts = [x for x in firsts if x is not None]
        assert f['first_alarm_s'] == (min(firsts) if firsts else None)
    assert 0.0 <= report['totals']['accuracy'] <= 1.0
    assert 'baseline_svm' in report
    assert len(list((out / 'flights').glob('*.png'))) == 3
    assert 'Keipour et al. 2019' in (out / 'report.md').read_text()
    bad = subprocess.run(
        [str(BIN / 'swift-fdi'), 'alfa-eval', str(tmp_path / 'none')],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 2 and 'no such folder' in bad.stderr
    one = tmp_path / 'one'
    one.mkdir()
    (one / 'flight').symlink_to(BAGS / 'carbonZ_2018-09-11-14-41-51_elevator_failure')
    bad = subprocess.run(
        [str(BIN / 'swift-fdi'), 'alfa-eval', str(one), '--no-baseline'],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 2 and 'needs at least 2 ALFA flights, found 1' in bad.stderr


def test_alfa_eval_a_flight_without_servo_outputs_is_judged_by_what_it_has():
    """A flight that did not record rc/out (or a nav_info pair) is evaluated on the topics it
    has: the servo monitor lists it as unmonitored instead of scoring it, 'both' is the
    response monitor's verdict, and the report names the missing topic."""
    from swift_fdi.alfa.fit import fit, prepare
    from swift_fdi.alfa.flights import load_flight
    from swift_fdi.alfa.score import run_flight, totals
    from swift_fdi.alfa.signals import SERVO_TOPIC, flight_signals

    names = (
        'carbonZ_2018-09-11-14-41-38_no_failure',
        'carbonZ_2018-09-11-17-27-13_2_both_ailerons_failure',
    )
    train = [prepare(flight_signals(load_flight(BAGS / n))) for n in names]
    held = load_flight(BAGS / 'carbonZ_2018-09-11-14-41-51_elevator_failure')
    del held.topics[SERVO_TOPIC], held.topics['/mavros/nav_info/yaw']
    signals = flight_signals(held)
    assert set(signals.missing) == {SERVO_TOPIC, '/mavros/nav_info/yaw'}
    assert np.isnan(signals.pairs['yaw'][1]).all() and np.isfinite(signals.pairs['pitch'][1]).any()
    out = run_flight(signals, fit(train))
    assert not out['servo'].monitored and out['servo'].first_alarm_s is None
    assert out['response'].monitored and out['both'].monitored
    assert out['both'].first_alarm_s == out['response'].first_alarm_s
    t = totals([out['servo']])
    assert t['flights'] == 0 and t['unmonitored'] == 1 and math.isnan(t['accuracy'])
    assert totals([out['both']])['flights'] == 1


def test_alfa_eval_the_throttle_has_its_own_margin():
    """The throttle's long healthy idle stretches set its threshold, not the surfaces': a
    training flight whose throttle held ten times longer changes the throttle's threshold
    only (a shared margin slowed every surface)."""
    from swift_fdi.alfa.fit import fit, prepare
    from swift_fdi.alfa.flights import load_flight
    from swift_fdi.alfa.signals import flight_signals

    names = (
        'carbonZ_2018-09-11-14-41-38_no_failure',
        'carbonZ_2018-09-11-14-41-51_elevator_failure',
        'carbonZ_2018-09-11-17-27-13_2_both_ailerons_failure',
    )
    train = [prepare(flight_signals(load_flight(BAGS / n))) for n in names]
    before = fit(train)
    train[0].servo_scores['throttle'] = 10.0 * train[0].servo_scores['throttle'] + 50.0
    after = fit(train)
    assert after.servo_threshold == before.servo_threshold
    assert after.engine_threshold['throttle'] > 2.0 * before.engine_threshold['throttle']
    assert (
        set(before.engine_threshold) == {'throttle'} and 'throttle' not in before.servo_threshold
    )


def test_compiled_gain_statistic_equals_the_node_class():
    """The replay's numba kernel against ChannelModel, with a restart at a NaN sample."""
    from swift_fdi.offline.residual_batch import gain_statistic

    ch = ResponseChannel('q')
    u, y = arx_record(4000, gain_after=0.5, change_at=3000)
    y[1500] = math.nan
    model = ChannelModel(ch, 0.99, 10, 500, 'gain')
    one = np.array([model.update(a, b) for a, b in zip(u, y, strict=True)])
    batch = gain_statistic(ch, u, y, 0.99, 500)
    assert np.array_equal(np.isnan(one), np.isnan(batch))
    assert np.allclose(one[~np.isnan(one)], batch[~np.isnan(batch)], rtol=0, atol=1e-9)


def test_a_rate_limited_channel_follows_large_steps_and_still_finds_a_lost_gain():
    """A bank angle commanded in steps up to its limit and flown at a roll rate limit: the
    linear model's simulation error grows with the step; through the learned rate limit it
    does not, and a halved response rate after a change still shows."""
    rng = np.random.default_rng(4)
    n, change = 3000, 2000
    u = np.repeat(rng.choice([-0.78, -0.3, 0.0, 0.3, 0.78], size=n // 40 + 1), 40)[:n]
    y = np.zeros(n)
    for k in range(1, n):
        rate = 0.06 if k < change else 0.03  # rad per sample; halved: a weaker surface
        target = 0.8 * y[k - 1] + 0.2 * u[k - 1]
        y[k] = y[k - 1] + np.clip(target - y[k - 1], -rate, rate)
        y[k] += 0.002 * rng.standard_normal()
    stats = {}
    for limited in (False, True):
        ch = ResponseChannel('roll', rate_limited=limited)
        ze, _ = residual_series(ch, u, y, 0.99, 10, 300)
        stats[limited] = (np.nanmax(np.abs(ze[500:change])), np.nanmax(np.abs(ze[change:])))
    healthy_raw, healthy_limited = stats[False][0], stats[True][0]
    assert healthy_limited < 0.6 * healthy_raw, stats
    # with the limit learned before the change, the slower roll stands out of the healthy part
    assert stats[True][1] > 2.0 * healthy_limited, stats
    from swift_fdi.offline.residual_batch import gain_statistic

    with pytest.raises(ValueError, match='roll: the compiled kernel has no rate limit'):
        gain_statistic(ResponseChannel('roll', rate_limited=True), u, y, 0.99, 300)
