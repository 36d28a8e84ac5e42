"""The scorecard end to end: the quick campaign through the CLI (its files, its figures
computed from its flights), Dask equal to joblib, and bad input refused in one line with
nothing written."""

from __future__ import annotations

import json
import math
from pathlib import Path
import subprocess
import sys

import pytest
from swift_fdi.scorecard.campaign import MONITORS, run_campaign
from swift_fdi.scorecard.protocol import QUICK
from swift_fdi.scorecard.report import miss_sentence
from swift_fdi.scorecard.scoring import misses, poisson_upper95, scorecard

BIN = Path(sys.executable).parent
#: What the CLI test flies: the quick campaign with fewer nominal flights and LOE cells only
#: (``--hours 0.15 --kinds loe``): every file and figure, in half its time.
CARD = QUICK.with_(kinds=('loe',), nominal_hours=0.15)
#: One condition, one fault level, a flight of each surface's and one nominal: enough to
#: compare two engines.
TINY = QUICK.with_(
    turbulence=('light',),
    kinds=('loe',),
    loe_levels=(0.5,),
    nominal_hours=0.05,
    fault_flights_per_cell=1,
)


def _cli(*args, timeout=600):
    return subprocess.run(
        [str(BIN / 'swift-fdi'), 'scorecard', *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.fixture(scope='module')
def quick_card(tmp_path_factory):
    out = tmp_path_factory.mktemp('card') / 'quick'
    r = _cli('--quick', '--hours', '0.15', '--kinds', 'loe', '--out', str(out), '--workers', '2')
    assert r.returncode == 0, r.stderr
    return out, json.loads((out / 'scorecard.json').read_text())


def test_quick_campaign_writes_the_documented_files(quick_card):
    out, card = quick_card
    assert {p.name for p in out.iterdir()} == {
        'scorecard.json',
        'report.md',
        'curves.png',
        'heatmap.png',
        'reliability.png',
    }
    assert set(card) >= {'protocol', 'rows', 'nominal', 'calibration'}
    row_keys = {
        'monitor',
        'turbulence',
        'excitation',
        'airspeed_mps',
        'surface',
        'kind',
        'level',
        'flights',
        'detection_rate',
        'delay_median_s',
        'delay_p95_s',
        'oracle_delay_median_s',
        'oracle_delay_p95_s',
        'oracle_detection_rate',
        'isolation_accuracy',
        'kind_accuracy',
        'magnitude_error_p95',
    }
    assert all(row_keys <= set(r) for r in card['rows'])
    asked = json.loads(json.dumps(CARD.to_dict()))
    assert card['protocol'] == {**card['protocol'], **asked}  # the CLI flew what it was asked
    cells = len(CARD.conditions()) * len(CARD.cells())
    assert len(card['rows']) == cells * len(MONITORS)
    assert {r['monitor'] for r in card['nominal']} == {*MONITORS, 'oracle'}
    assert {c['monitor'] for c in card['calibration']} == {
        'elevator_svm',
        'aileron_svm',
        'isolator',
        'estimator',
        'elevator_residual_svm',
        'aileron_residual_svm',
        'residual_isolator',
    }
    # the residual SVMs (features:=innovation) are rows and curves of their own
    assert {c['monitor'] for c in card['curves']} >= {'elevator_residual_svm', 'aileron_svm'}


def test_quick_figures_follow_from_its_flights(quick_card):
    out, card = quick_card
    flown = card['protocol']['flights'] - card['protocol']['left_envelope_total']
    fault_flights = sum(r['flights'] for r in card['rows'] if r['monitor'] == 'elevator_svm')
    nominal = next(
        r for r in card['nominal'] if r['monitor'] == 'oracle' and r['turbulence'] == 'all'
    )
    assert fault_flights + round(nominal['flight_hours'] * 3600 / CARD.duration_s) == flown
    for r in card['rows']:
        if not r['flights']:  # every flight of the cell left the envelope: nothing scored
            assert r['detection_rate'] is None and r['left_envelope'] > 0 and not r['misses']
            continue
        assert 0.0 <= r['detection_rate'] <= 1.0
        if r['delay_median_s'] is not None:
            assert r['delay_median_s'] <= r['delay_p95_s'] + 1e-9
    # the oracle sees a 50 % elevator LOE with the pilot's excitation in every flight
    elev = [r for r in card['rows'] if r['surface'] == 'elevator' and r['level'] == 0.5]
    assert all(r['oracle_detection_rate'] == 1.0 for r in elev)
    # ... and so does the estimator, naming the elevator and an LOE near 50 %
    est = [r for r in elev if r['monitor'] == 'estimator']
    assert est and all(r['detection_rate'] == 1.0 for r in est)
    assert all(r['isolation_accuracy'] == 1.0 and r['magnitude_error_p95'] <= 0.1 for r in est)
    report = (out / 'report.md').read_text()
    for r in (r for r in card['rows'] if r['misses']):
        assert miss_sentence(r) in report
    # each sweep, at the threshold the node runs with (its model's rule, where that is one
    # threshold at every level flown), counts the node's own false alarms
    nominal_fa = {
        r['monitor']: r['false_alarms'] for r in card['nominal'] if r['turbulence'] == 'all'
    }
    rules = card['protocol']['detector_alarm_rules']
    checked = []
    for c in card['curves']:
        thresholds = {thr for thr, _ in rules.get(c['monitor'], {}).values()}
        at = 1.0 if c['parameter'] == 'threshold_scale' else None
        if c['parameter'] == 'threshold' and len(thresholds) == 1:
            (at,) = thresholds
        if at is not None:
            point = next(p for p in c['points'] if p['parameter'] == at)
            assert point['false_alarms'] == nominal_fa[c['monitor']], c['monitor']
            checked.append(c['monitor'])
    # (the paper's elevator model has two, calm and light: 0.7 and 0.999)
    assert {'aileron_svm', 'elevator_residual_svm', 'control_response'} <= set(checked), checked
    # ... and the estimator's, at the budget its threshold is set from
    est_curves = [c for c in card['curves'] if c['monitor'] == 'estimator']
    assert est_curves
    for c in est_curves:
        point = next(p for p in c['points'] if p['parameter'] == CARD.fa_budget_per_hour)
        assert point['false_alarms'] == nominal_fa['estimator']
    # the estimator names the kind and sizes the LOE of what it detects
    for r in card['rows']:
        if r['monitor'] == 'estimator' and r['flights'] and r['detection_rate']:
            assert r['kind_accuracy'] is not None
            assert (r['magnitude_error_p95'] is not None) == (r['kind'] == 'loe')
        elif r['monitor'] != 'estimator':
            assert r['kind_accuracy'] is None and r['magnitude_error_p95'] is None


def test_the_upper_bound_and_the_targets():
    assert poisson_upper95(0, 1.0) == pytest.approx(-math.log(0.05), rel=1e-6)
    assert poisson_upper95(10, 2.0) > 5.0
    row = {
        'targeted': True,
        'flights': 6,
        'oracle_detection_rate': 1.0,
        'detection_rate': 1.0,
        'oracle_delay_median_s': 2.0,
        'delay_median_s': 2.9,
        'isolation_accuracy': 1.0,
    }
    assert misses(row) == []
    assert misses({**row, 'delay_median_s': 3.1}) == ['delay']
    assert misses({**row, 'detection_rate': 0.9, 'isolation_accuracy': 0.5}) == [
        'detection',
        'isolation',
    ]
    assert misses({**row, 'targeted': False, 'detection_rate': 0.0}) == []
    assert misses({**row, 'flights': 0, 'detection_rate': None}) == []  # nothing to score


def test_dask_local_cluster_gives_the_joblib_campaign():
    by_joblib = run_campaign(TINY, workers=1, progress=False)
    by_dask = run_campaign(TINY, workers=2, dask='local', progress=False)
    assert by_dask == by_joblib
    assert scorecard(TINY, by_dask)['rows'] == scorecard(TINY, by_joblib)['rows']


@pytest.mark.parametrize(
    'args, words',
    [
        (['--hours', '0'], 'hours'),
        (['--turbulence', 'gale'], 'turbulence'),
        (['--kinds', 'jam'], 'kinds'),
        (['--seed', '7'], 'seed base'),
        (['--dask', 'tcp://127.0.0.1:9'], 'no Dask scheduler'),
    ],
)
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, args, words):
    out = tmp_path / 'card'
    r = _cli('--quick', '--out', str(out), *args, timeout=120)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and words in r.stderr
    assert not out.exists() and not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    'change, words',
    [({'sample_rate_hz': 21.0}, '21 Hz'), ({'features': ['ax_mps2', 'ay_mps2']}, 'features')],
)
def test_a_model_folder_that_does_not_fit_is_refused(tmp_path, change, words):
    import shutil

    from swift_fdi.core.posterior import SHIPPED_MODEL_DIR

    models = tmp_path / 'models'
    shutil.copytree(SHIPPED_MODEL_DIR, models)
    manifest = json.loads((models / 'manifest.json').read_text())
    manifest.update(change)
    (models / 'manifest.json').write_text(json.dumps(manifest))
    r = _cli('--quick', '--out', str(tmp_path / 'card'), '--model-dir', str(models), timeout=120)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert words in r.stderr and not (tmp_path / 'card').exists()


def test_a_cell_whose_every_flight_left_the_envelope_keeps_its_row():
    from swift_fdi.scorecard.report import report_lines

    protocol = TINY.with_(kinds=('loe', 'hard_over'), turbulence=('none',))
    results = []
    for spec in protocol.flights():
        if spec.cell is not None and spec.cell.kind == 'hard_over':
            results.append({'index': spec.index, 'status': 'ground_contact', 'end_time_s': 1.0})
        else:
            results.append(None)
    # fly only what is not declared crashed: the scoring must not need the crashed flights
    from swift_fdi.scorecard.campaign import check_models, score_flight

    model_dir = check_models(None, 50.0)
    results = [
        r if r is not None else score_flight(spec, model_dir, protocol.cells())
        for spec, r in zip(protocol.flights(), results, strict=True)
    ]
    card = scorecard(protocol, results)
    gone = [r for r in card['rows'] if r['kind'] == 'hard_over']
    assert gone and all(r['flights'] == 0 and r['left_envelope'] > 0 for r in gone)
    assert any('every flight leave the envelope' in line for line in report_lines(card))


def test_the_active_mode_is_compared_with_the_pilot_inputs_on_the_same_seeds(tmp_path):
    from swift_fdi.scorecard.campaign import check_models, score_flight
    from swift_fdi.scorecard.report import report_lines, write_scorecard

    protocol = TINY.with_(turbulence=('none',), excitation=('pilot', 'active'), loe_levels=(0.2,))
    model_dir = check_models(None, 50.0)
    residual_dir = check_models('', 50.0, 'innovation')
    specs = protocol.flights()
    results = [score_flight(s, model_dir, protocol.cells(), residual_dir) for s in specs]
    card = scorecard(protocol, results)
    (act,) = card['active']
    assert act['nominal_pairs'] == 1
    for surface in ('elevator', 'aileron'):  # the multisine moves both surfaces more
        assert act['cost'][f'{surface}_rate_rms_radps']['ratio'] > 1.0
    assert {(c['surface'], c['level']) for c in act['cells']} == {
        ('elevator', 0.2),
        ('aileron', 0.2),
    }
    for c in act['cells']:
        assert set(c['oracle']) == {'pilot', 'active'}
    # the budget's hours are the passive flights' alone; the active ones have their own rows
    every = [r for r in card['nominal'] if r['turbulence'] == 'all']
    passive_h = sum(
        r['flight_s']
        for s, r in zip(specs, results, strict=True)
        if s.cell is None and s.condition.excitation != 'active'
    )
    assert every and all(r['flight_hours'] == pytest.approx(passive_h / 3600) for r in every)
    assert any(r['excitation'] == 'active' for r in card['nominal'])
    for r in card['nominal']:
        if r['monitor'] != 'oracle':  # how the false alarms spread over the flights
            assert r['most_alarms_in_a_flight'] <= r['false_alarms']
            assert (r['false_alarms'] == 0) == (r['flights_with_alarms'] == 0)
    assert not any(r['targeted'] for r in card['rows'] if r['excitation'] == 'active')
    assert any(line.startswith('## Active mode') for line in report_lines(card))
    out = write_scorecard(card, tmp_path / 'card')
    assert (out / 'active.png').stat().st_size > 0
