"""swift-fdi alfa-eval on the shipped ALFA flights: leave one flight out, the report, refusals."""

from __future__ import annotations

import json
import math
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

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
    assert set(report['monitors']) == {'response', 'output_hold', 'throttle_hold'}
    # the headline is the physics-based monitor; the held-output checks are labelled as what
    # they are and stay out of it
    assert report['headline'] == 'response'
    assert report['totals'] == report['monitors']['response']['totals']
    text = (out / 'report.md').read_text()
    assert text.count("sees ALFA's emulation") == 2 and 'Headline: response' in text
    for monitor in report['monitors'].values():
        names = [f['name'] for f in monitor['flights']]
        assert len(names) == 3 and all(n.startswith('carbonZ') for n in names)
        for f in monitor['flights']:
            assert f['correct'] == (
                f['first_alarm_s'] is None
                if f['onset_s'] is None
                else f['first_alarm_s'] is not None and f['first_alarm_s'] >= f['onset_s']
            )
    # the output-channel check leaves the fault-free flight quiet
    held = {f['name']: f for f in report['monitors']['output_hold']['flights']}
    assert held['carbonZ_2018-09-11-14-41-38_no_failure']['first_alarm_s'] is None
    # the throttle check is judged on engine failures and fault-free flights: here the one
    # fault-free flight, which it leaves quiet
    engine = {f['name']: f for f in report['monitors']['throttle_hold']['flights']}
    assert engine['carbonZ_2018-09-11-14-41-38_no_failure']['first_alarm_s'] is None
    assert report['monitors']['throttle_hold']['totals']['flights'] == 1
    assert 0.0 <= report['totals']['accuracy'] <= 1.0
    # each headline flight says why from its scores: the alarm's channel over its threshold
    for f in report['monitors']['response']['flights']:
        ev = f['evidence']
        assert (ev['alarm_channel'] is None) == (f['first_alarm_s'] is None)
        assert ev['why'] in text
    assert all('evidence' not in f for f in report['monitors']['output_hold']['flights'])
    # both SVM baselines, leave one flight out over the same three flights
    for key in ('baseline_svm', 'baseline_residual_svm'):
        assert [f['name'] for f in report[key]['flights']] == names
        assert report[key]['totals']['flights'] == 3
    assert "the paper's SVM on the response monitor's residuals (baseline)" in text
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
    has: the output-channel check lists it as unmonitored instead of scoring it, the response
    monitor judges it on the pairs it has, and the report names the missing topic."""
    from swift_fdi.alfa.fit import DEFAULT_DESIGN, fit, prepare
    from swift_fdi.alfa.flights import load_flight
    from swift_fdi.alfa.score import run_flight, totals
    from swift_fdi.alfa.signals import SERVO_TOPIC, flight_signals

    names = (
        'carbonZ_2018-09-11-14-41-38_no_failure',
        'carbonZ_2018-09-11-17-27-13_2_both_ailerons_failure',
    )
    # the one design fit uses unless told (prepare's default is every design nested fits try)
    train = [prepare(flight_signals(load_flight(BAGS / n)), (DEFAULT_DESIGN,)) for n in names]
    held = load_flight(BAGS / 'carbonZ_2018-09-11-14-41-51_elevator_failure')
    del held.topics[SERVO_TOPIC], held.topics['/mavros/nav_info/yaw']
    signals = flight_signals(held)
    assert set(signals.missing) == {SERVO_TOPIC, '/mavros/nav_info/yaw'}
    assert np.isnan(signals.pairs['yaw'][1]).all() and np.isfinite(signals.pairs['pitch'][1]).any()
    out = run_flight(signals, fit(train))
    assert not out['output_hold'].monitored and out['output_hold'].first_alarm_s is None
    assert out['response'].monitored
    t = totals([out['output_hold']])
    assert t['flights'] == 0 and t['unmonitored'] == 1 and math.isnan(t['accuracy'])
    assert totals([out['response']])['flights'] == 1


def test_a_flight_with_no_command_response_pair_is_refused_naming_it():
    """Without any nav_info pair (or with dead measurements only) the headline monitor has
    nothing to judge: the flight is refused by name, never scored as a quiet one."""
    from swift_fdi.alfa.flights import AlfaError, load_flight
    from swift_fdi.alfa.signals import CHANNELS, flight_signals

    name = 'carbonZ_2018-09-11-14-41-51_elevator_failure'
    held = load_flight(BAGS / name)
    for ch in CHANNELS[:-1]:
        del held.topics[f'/mavros/nav_info/{ch.name}']
    assert np.isfinite(flight_signals(held).pairs[CHANNELS[-1].name][1]).any()  # one is enough
    last = held.topics[f'/mavros/nav_info/{CHANNELS[-1].name}']
    for column in last.columns.values():
        column[:] = 0.0  # a dead sensor: the pair is there, its measurement never moves
    with pytest.raises(AlfaError, match=f'{name}: no command/response pair'):
        flight_signals(held)


def test_alfa_eval_the_throttle_has_its_own_margin():
    """The throttle's long healthy idle stretches set its threshold, not the surfaces': a
    training flight whose throttle held ten times longer changes the throttle's threshold
    only (a shared margin slowed every surface)."""
    from swift_fdi.alfa.fit import DEFAULT_DESIGN, fit, prepare
    from swift_fdi.alfa.flights import load_flight
    from swift_fdi.alfa.signals import flight_signals

    names = (
        'carbonZ_2018-09-11-14-41-38_no_failure',
        'carbonZ_2018-09-11-14-41-51_elevator_failure',
        'carbonZ_2018-09-11-17-27-13_2_both_ailerons_failure',
    )
    # the one design fit uses unless told (prepare's default is every design nested fits try)
    train = [prepare(flight_signals(load_flight(BAGS / n)), (DEFAULT_DESIGN,)) for n in names]
    before = fit(train)
    train[0].servo_scores['throttle'] = 10.0 * train[0].servo_scores['throttle'] + 50.0
    after = fit(train)
    assert after.servo_threshold == before.servo_threshold
    assert after.engine_threshold['throttle'] > 2.0 * before.engine_threshold['throttle']
    assert (
        set(before.engine_threshold) == {'throttle'} and 'throttle' not in before.servo_threshold
    )


def _folder(tmp_path, name: str, flights: dict[str, str]) -> Path:
    d = tmp_path / name
    d.mkdir()
    for link, flight in flights.items():
        (d / link).symlink_to(BAGS / flight)
    return d


NOMINAL = 'carbonZ_2018-09-11-14-41-38_no_failure'
ELEVATOR = 'carbonZ_2018-09-11-14-41-51_elevator_failure'
AILERONS = 'carbonZ_2018-09-11-17-27-13_2_both_ailerons_failure'


def test_alfa_eval_fits_on_one_set_and_scores_another_without_refitting(tmp_path):
    """``--train A --test B``: fitted once on A, B scored with that fit; ALFA's flight without
    ground truth is listed and never scored; a flight in both sets is refused."""
    train = _folder(tmp_path, 'train', {NOMINAL: NOMINAL, AILERONS: AILERONS})
    unlabelled = 'carbonZ_2018-01-01-00-00-00_no_ground_truth'
    test = _folder(tmp_path, 'test', {ELEVATOR: ELEVATOR, unlabelled: NOMINAL})
    out = tmp_path / 'eval'
    cmd = [str(BIN / 'swift-fdi'), 'alfa-eval', '--train', str(train), '--test', str(test)]
    r = subprocess.run([*cmd, '--out', str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    report = json.loads((out / 'report.json').read_text())
    assert report['protocol'].startswith('fitted on') and report['headline'] == 'response'
    assert sorted(report['train']['flights']) == sorted([NOMINAL, AILERONS])
    assert report['unscored'] == [unlabelled]
    for monitor in report['monitors'].values():
        assert [f['name'] for f in monitor['flights']] == [ELEVATOR]
    assert 'Not scored (no ground truth)' in (out / 'report.md').read_text()
    overlap = _folder(tmp_path, 'overlap', {NOMINAL: NOMINAL})
    bad = subprocess.run(
        [str(BIN / 'swift-fdi'), 'alfa-eval', '--train', str(train), '--test', str(overlap)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2 and 'in both --train and --test' in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1
    half = subprocess.run(
        [str(BIN / 'swift-fdi'), 'alfa-eval', '--train', str(train)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert half.returncode == 2 and '--train and --test' in half.stderr


def test_alfa_eval_learning_curve(tmp_path):
    """``--learning-curve``: the headline monitor fitted on random sets of each size, the
    flights left out scored; its JSON and plot; sizes that leave nothing out are refused."""
    out = tmp_path / 'curve'
    cmd = [str(BIN / 'swift-fdi'), 'alfa-eval', str(BAGS), '--learning-curve', '--out', str(out)]
    r = subprocess.run(
        [*cmd, '--sizes', '1', '2', '--draws', '3'], capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, r.stderr[-2000:]
    curve = json.loads((out / 'learning_curve.json').read_text())
    assert curve['headline'] == 'response' and curve['flights'] == 3
    assert [s['train_flights'] for s in curve['summary']] == [1, 2]
    assert [s['draws'] for s in curve['summary']] == [3, 3] and len(curve['rows']) == 6
    for row in curve['rows']:
        assert row['flights'] <= 3 - row['train_flights']
        assert row['accuracy'] is None or 0.0 <= row['accuracy'] <= 1.0
    assert (out / 'learning_curve.png').stat().st_size > 0
    bad = subprocess.run([*cmd, '--sizes', '3'], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and 'leave none out' in bad.stderr
    bad = subprocess.run([*cmd, '--draws', '0'], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and 'at least 1 training set' in bad.stderr


def test_the_design_is_chosen_by_a_leave_one_out_within_the_training_flights():
    """fit_nested judges each design on every training flight with a fit on the others (its
    whole-record rule), and those judgements are what the online monitor does on that flight
    with that fit; the design judged right most often is the one fitted."""
    from swift_fdi.alfa.fit import Design, fit, fit_nested, prepare
    from swift_fdi.alfa.flights import load_flight
    from swift_fdi.alfa.score import headline_result, run_flight
    from swift_fdi.alfa.signals import flight_signals

    designs = (Design((), 20.0), Design(('roll',), 30.0))
    train = [
        prepare(flight_signals(load_flight(BAGS / n)), designs)
        for n in (NOMINAL, ELEVATOR, AILERONS)
    ]
    params = fit_nested(train, designs)
    assert [(tuple(r['rate_limited']), r['warmup_s']) for r in params.selection] == [
        tuple(d) for d in designs
    ]
    alarmed = 0
    for design, row in zip(designs, params.selection, strict=True):
        right = 0
        for j, held in enumerate(train):
            inner = fit([p for i, p in enumerate(train) if i != j], design)
            online = run_flight(held.signals, inner)['response']
            right += online.correct
            # the learning curve's whole-record result is the sample-by-sample one
            batch = headline_result(held, inner)
            assert (batch.first_alarm_s, batch.false_alarms, batch.correct) == (
                online.first_alarm_s,
                online.false_alarms,
                online.correct,
            ), (design, held.signals.name)
            alarmed += batch.first_alarm_s is not None
        assert row['judged'] == 3 and row['right'] == right, (design, row, right)
    assert alarmed  # the comparison saw alarms, not only silence
    chosen = params.selection[designs.index(params.design)]
    assert chosen['right'] == max(r['right'] for r in params.selection)
    assert params.response.warmup == int(params.design.warmup_s * 10)
    assert params.to_dict()['design'] == params.design.to_dict()


def _result(onset_s, first_alarm_s, roll, pitch):
    from swift_fdi.alfa.score import FlightResult

    t = np.arange(len(roll)) * 0.1
    scores = {'roll': np.asarray(roll, float), 'pitch': np.asarray(pitch, float)}
    return FlightResult('f', 'aileron', onset_s, first_alarm_s, 0, 1.0, True, scores, t, None)


def test_a_headline_flight_says_why_from_its_scores():
    """The evidence line of a flight is read off its channels' scores: the channel over its
    threshold at the alarm, or for a miss the channel that came closest after the onset."""
    from swift_fdi.alfa.score import response_evidence

    quiet, rises = [0.1, 0.2, 0.3, 0.2, 0.1, 0.1], [0.1, 0.2, 0.4, 0.9, 1.4, 1.6]
    found = response_evidence(_result(0.2, 0.4, rises, quiet))
    assert found['alarm_channel'] == 'roll' and found['why'].startswith('roll over its threshold')
    assert '0.20 s after the onset' in found['why']
    missed = response_evidence(_result(0.2, None, quiet, [0.1, 0.1, 0.3, 0.7, 0.5, 0.2]))
    assert missed['peak_after_onset_channel'] == 'pitch'
    assert missed['peak_after_onset'] == {'roll': 0.3, 'pitch': 0.7}
    assert missed['why'] == (
        'no channel reached its threshold after the onset: the highest, pitch, 0.70 of it, '
        '0.1 s after'
    )
    early = response_evidence(_result(0.4, 0.1, [0.2, 1.3, 1.2, 0.1, 0.1, 0.1], quiet))
    assert early['why'].startswith('alarm 0.3 s before the onset on roll (1.30 of')
    free = response_evidence(_result(None, None, quiet, [0.1, np.nan, 0.6, 0.1, 0.1, 0.1]))
    assert free['why'] == 'no alarm: the highest score, pitch, reached 0.60 of its threshold'


def test_the_baselines_never_see_a_flight_without_ground_truth(tmp_path):
    """The paper's SVM baseline leaves ALFA's unlabelled flight out (it is not fault-free)."""
    from swift_fdi.alfa.baseline import svm_baseline
    from swift_fdi.alfa.flights import flight_folders, load_flight

    unlabelled = 'carbonZ_2018-01-01-00-00-00_no_ground_truth'
    d = _folder(tmp_path, 'f', {NOMINAL: NOMINAL, ELEVATOR: ELEVATOR, unlabelled: NOMINAL})
    results = svm_baseline([load_flight(p) for p in flight_folders(d, alfa_only=True)])
    assert sorted(r.name for r in results) == sorted([NOMINAL, ELEVATOR])


def test_the_residual_baseline_reads_each_folds_chosen_residuals():
    """The residual SVM's features of a flight are the response monitor's normalised
    residuals at the design and grid point a fold chose: the simulation error and gain
    change of each channel, NaN through the design's warm-up."""
    from swift_fdi.alfa.baseline import residual_features
    from swift_fdi.alfa.fit import Design
    from swift_fdi.alfa.flights import load_flight
    from swift_fdi.alfa.signals import RATE_HZ, SCALE_WINDOW_S, flight_signals
    from swift_fdi.core.residual import residual_series

    s = flight_signals(load_flight(BAGS / ELEVATOR))
    for design in (Design(('roll',), 20.0), Design((), 45.0)):
        X = residual_features(s, design, 0.995, 20)
        warm = int(design.warmup_s * RATE_HZ)
        assert X.shape == (len(s.t_s), 6) and np.isnan(X[:warm]).all()
        roll = design.channels()[0]
        ze, zg = residual_series(roll, *s.pairs['roll'], 0.995, 20, int(SCALE_WINDOW_S * RATE_HZ))
        assert np.array_equal(X[warm:, 0], ze[warm:], equal_nan=True)
        assert np.array_equal(X[warm:, 1], zg[warm:], equal_nan=True)
        assert np.isfinite(X[warm:]).mean() > 0.9
    limited, free = (
        residual_features(s, d, 0.995, 20) for d in (Design(('roll',), 20.0), Design((), 20.0))
    )
    assert not np.allclose(limited[200:, 0], free[200:, 0], equal_nan=True)  # the rate limit
