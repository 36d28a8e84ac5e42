"""The SVM detectors' alarm rule from the false-alarm budget: the grid's counts follow the
node's hysteresis, the rule chosen is the fastest that meets the budget, the calibration flies
the features the models classify, and the manifest's rule is what the replay and the nodes
run."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from swift_fdi.core.posterior import (
    SHIPPED_MODEL_DIRS,
    ArtifactError,
    alarm_rule_of,
    load_posterior,
    sha256_of,
)
from swift_fdi.core.stream_filter import StreamFilter
from swift_fdi.learn.alarm_rule import (
    CALIBRATION_SEED,
    calibration_plan,
    choose_rule,
    score_rules,
)
from swift_fdi.learn.artifacts import load_manifest, write_alarm_rules
from swift_fdi.learn.residual_training import FEATURE_FLIGHTS, flight_filtered_imu
from swift_fdi.scorecard.protocol import (
    SCORING_SEED_MIN,
    STANDARD,
    Condition,
    FaultCell,
    FlightSpec,
)
from swift_msgs_py.names import FEATURE_SETS
from swift_sim.flight import simulate

RATE_HZ = 50.0


def _trace(n: int, runs: list[tuple[int, int]], high: float = 0.97) -> np.ndarray:
    """P(fault) 0.1 everywhere but ``high`` over each (start, length) run."""
    p = np.full(n, 0.1)
    for start, length in runs:
        p[start : start + length] = high
    return p


def test_the_grid_counts_alarms_as_the_hysteresis_does():
    # calibration: one nominal run of 40 samples above 0.95 (not above 0.99)
    cal = [_trace(3000, [(1000, 40)])]
    t = np.arange(3000) / RATE_HZ
    # evaluation: an own fault at 20 s whose posterior rises 0.2 s later, and a flight of the
    # other surface's fault that looks the same (its alarm is no detection of this one's)
    own = (t, _trace(3000, [(1010, 1990)]), 20.0, True)
    other = (t, _trace(3000, [(1010, 1990)]), 20.0, False)
    s = score_rules(cal, [own, other], 1.0, thresholds=(0.95, 0.99), persistences=(25, 50))
    assert s.calibration_alarms.tolist() == [[1, 0], [0, 0]]
    assert s.faults == 1 and s.found.tolist() == [[1, 1], [0, 0]]
    # the alarm at the 25th (50th) sample above: 0.2 s + 24 (49) periods after the fault
    assert s.delay_median_s[0].tolist() == pytest.approx([0.2 + 24 / RATE_HZ, 0.2 + 49 / RATE_HZ])
    assert np.isnan(s.delay_median_s[1]).all()
    assert s.evaluation_hours == pytest.approx(2 * 20.0 / 3600.0)


def test_the_fastest_rule_within_the_budget_is_chosen():
    cal = [_trace(9000, [(100, 30), (5000, 60)])]
    t = np.arange(9000) / RATE_HZ
    ev = [(t, _trace(9000, [(2000, 7000)]), 40.0, True)]
    s = score_rules(cal, ev, 40.0, thresholds=(0.9,), persistences=(25, 50, 75))
    rule = choose_rule(s, budget_per_hour=0.1)
    # 25 samples: 2 alarms in 40 h (upper 0.16/h), 50: 1 (0.12/h), 75: none (0.075/h)
    assert s.calibration_alarms.tolist() == [[2, 1, 0]]
    assert (rule['threshold'], rule['persistence_samples']) == (0.9, 75)
    assert rule['meets_budget'] and rule['calibration']['false_alarms'] == 0
    assert rule['calibration']['fa_per_hour_upper95'] <= 0.1
    # a budget nothing meets: the fewest calibration alarms, and it says so
    rule = choose_rule(score_rules(cal, ev, 1.0, (0.9,), (25, 50)), budget_per_hour=0.1)
    assert rule['persistence_samples'] == 50 and not rule['meets_budget']
    assert alarm_rule_of({'alarm': {'by_turbulence': {'light': rule}}}, 'light') == (0.9, 50)


def test_the_calibration_flights_are_nominal_development_flights_of_every_condition():
    plan = calibration_plan(2.0)
    assert all(s.cell is None and s.duration_s == 180.0 for s in plan)
    assert {s.condition for s in plan} == set(STANDARD.conditions())
    seeds = [s.seed for s in plan]
    assert seeds[0] == CALIBRATION_SEED and max(seeds) < SCORING_SEED_MIN
    assert len(set(seeds)) == len(seeds)
    for level in ('none', 'light', 'moderate'):  # the hours asked for, at each level
        assert sum(s.condition.turbulence == level for s in plan) * 180.0 >= 2.0 * 3600.0
    with pytest.raises(ValueError, match='hours'):
        calibration_plan(0.0)


@pytest.mark.parametrize('features', ['innovation', 'imu'])
def test_the_shipped_detectors_carry_a_rule_per_level_set_from_the_budget(features):
    for surface in ('elevator', 'aileron'):
        d = load_posterior(SHIPPED_MODEL_DIRS[features], surface)
        alarm = d.entry['alarm']
        assert alarm['budget_per_hour'] == 0.1 and alarm['seed_first'] == CALIBRATION_SEED
        assert set(alarm['by_turbulence']) == {'none', 'light', 'moderate'}
        for level, rule in alarm['by_turbulence'].items():
            assert d.alarm_rule(level) == (rule['threshold'], rule['persistence_samples'])
            assert rule['calibration']['hours'] >= 30.0
            assert rule['meets_budget'] == (rule['calibration']['fa_per_hour_upper95'] <= 0.1)
        with pytest.raises(ArtifactError, match="'gale' turbulence"):
            d.alarm_rule('gale')
        for level, rule in alarm['by_turbulence'].items():  # what the node logs, if anything
            said = d.alarm_rule_shortfall(level)
            assert (said is None) == rule['meets_budget'] and (said is None or level in said)
    # a model without a rule (as the paper's were until 2026-12-22) has the paper's
    entry = {k: v for k, v in d.entry.items() if k != 'alarm'}
    assert alarm_rule_of(entry, 'moderate') == (0.7, 25)


@pytest.mark.parametrize(
    'alarm, word',
    [
        ({'by_turbulence': {'light': {'threshold': 0.9}}}, 'persistence_samples'),
        ({'by_turbulence': {'light': {'threshold': 1.5, 'persistence_samples': 50}}}, '1.5'),
        ({'by_turbulence': {'none': {'threshold': 0.9, 'persistence_samples': 2.5}}}, '2.5'),
        ({'by_turbulence': {'none': 'fast'}}, 'needs threshold'),
        ({'threshold': 0.9, 'persistence_samples': 50}, 'by_turbulence'),
    ],
)
def test_a_bad_rule_is_refused_and_the_manifest_left_as_it_was(tmp_path, alarm, word):
    d = tmp_path / 'm'
    shutil.copytree(SHIPPED_MODEL_DIRS['innovation'], d)
    before = (d / 'manifest.json').read_bytes()
    with pytest.raises(ArtifactError, match=word):
        write_alarm_rules(d, {'elevator': alarm})
    assert (d / 'manifest.json').read_bytes() == before
    # written by hand into the manifest, the model refuses to load
    m = json.loads(before)
    m['models']['elevator']['alarm'] = alarm
    (d / 'manifest.json').write_text(json.dumps(m))
    with pytest.raises(ArtifactError, match=word):
        load_posterior(d, 'elevator')


def test_writing_a_rule_changes_the_manifest_only(tmp_path):
    d = tmp_path / 'm'
    shutil.copytree(SHIPPED_MODEL_DIRS['innovation'], d)
    digests = {p.name: sha256_of(p) for p in d.iterdir() if p.name != 'manifest.json'}
    rule = {'by_turbulence': {'light': {'threshold': 0.95, 'persistence_samples': 60}}}
    write_alarm_rules(d, {'aileron': rule})
    assert load_posterior(d, 'aileron').alarm_rule('light') == (0.95, 60)
    assert load_manifest(d)['models']['aileron']['alarm'] == rule
    assert {p.name: sha256_of(p) for p in d.iterdir() if p.name != 'manifest.json'} == digests


@pytest.mark.parametrize(
    'args, words',
    [
        (['--model-dir', str(SHIPPED_MODEL_DIRS['innovation']), '--hours', '0'], ['--hours']),
        (['--model-dir', '/nonexistent/models'], ['/nonexistent/models']),
        (['--model-dir', str(SHIPPED_MODEL_DIRS['innovation']), '--budget', '-1'], ['--budget']),
    ],
)
def test_calibrate_alarm_refuses_in_one_line_and_writes_nothing(capsys, args, words):
    from swift_fdi.cli import main

    before = (SHIPPED_MODEL_DIRS['innovation'] / 'manifest.json').read_bytes()
    assert main(['calibrate-alarm', *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and all(w in err for w in words), err
    assert (SHIPPED_MODEL_DIRS['innovation'] / 'manifest.json').read_bytes() == before


def test_each_feature_set_has_its_calibration_flights():
    assert set(FEATURE_FLIGHTS) == set(FEATURE_SETS)


def test_the_papers_models_are_calibrated_on_the_imu_the_filter_node_gives_them():
    spec = FlightSpec(0, Condition('light', 'pilot', 15.0), FaultCell('elevator', 'loe', 0.3),
                      607_123, 6.0, 1.0, 12.0)  # fmt: skip
    rec = flight_filtered_imu(spec)
    flight = simulate(spec.scenario())
    node = StreamFilter()
    online = np.array([node.update(t, x) for t, x in zip(flight.t_s, flight.imu, strict=True)])
    np.testing.assert_allclose(rec['X'], online, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(rec['t_s'], flight.t_s)
    assert (rec['surface'], rec['fault_time_s'], rec['turbulence']) == ('elevator', 6.0, 'light')


@pytest.mark.slow
def test_calibrate_alarm_sets_the_papers_models_rules_in_their_manifest_only(tmp_path, capsys):
    from swift_fdi.cli import main

    d = tmp_path / 'models'
    shutil.copytree(SHIPPED_MODEL_DIRS['imu'], d)
    m = load_manifest(d)
    for entry in m['models'].values():  # as the paper's models were shipped before
        entry.pop('alarm', None)
    (d / 'manifest.json').write_text(json.dumps(m))
    digests = {p.name: sha256_of(p) for p in d.iterdir() if p.name != 'manifest.json'}
    assert main(['calibrate-alarm', '--model-dir', str(d), '--hours', '0.05']) == 0
    out = capsys.readouterr().out
    assert 'imu features' in out
    assert {p.name: sha256_of(p) for p in d.iterdir() if p.name != 'manifest.json'} == digests
    for surface in ('elevator', 'aileron'):
        loaded = load_posterior(d, surface)
        alarm = loaded.entry['alarm']
        assert set(alarm['by_turbulence']) == {'none', 'light', 'moderate'}
        for level, rule in alarm['by_turbulence'].items():
            assert loaded.alarm_rule(level) == (rule['threshold'], rule['persistence_samples'])
            assert f'{surface}, turbulence {level}: P(fault) > {rule["threshold"]:g}' in out
