"""swift-fdi alfa-eval on the shipped ALFA flights: leave one flight out, the report, refusals."""

from __future__ import annotations

import json
import math
from pathlib import Path
import subprocess
import sys

import numpy as np

BAGS = Path(__file__).resolve().parents[2] / 'bags'


BIN = Path(sys.executable).parent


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
