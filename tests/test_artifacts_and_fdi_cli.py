"""Model artifacts (digest, versions, atomic writes) and the swift-fdi train/tune/reproduce
commands, run as a user runs them."""

import json
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest
from swift_fdi.learn.artifacts import (
    MANIFEST,
    ArtifactError,
    load_manifest,
    load_model,
    save_models,
    sha256_of,
)
from swift_fdi.learn.features import FEATURES
from swift_fdi.learn.svm import SVMClassifier
from swift_fdi.paper.report import paper_cases

BIN = Path(sys.executable).parent


def _run(*args, timeout=300):
    return subprocess.run(
        [str(BIN / 'swift-fdi'), *args], capture_output=True, text=True, timeout=timeout
    )


@pytest.fixture(scope='module')
def models():
    rng = np.random.default_rng(5)
    X = np.vstack([rng.normal(0, 1, (80, 6)), rng.normal(1, 1, (80, 6))])
    y = np.repeat([0, 1], 80)
    return {name: SVMClassifier(sigma=2.0).fit(X, y) for name in ('elevator', 'isolator')}, X


def test_saved_models_load_back_identical(tmp_path, models):
    fitted, X = models
    out = save_models(fitted, tmp_path / 'm', {'sample_rate_hz': 50.0})
    manifest = load_manifest(out)
    assert manifest['features'] == list(FEATURES)
    assert manifest['versions']['scikit-learn']
    assert manifest['sample_rate_hz'] == 50.0
    for name, model in fitted.items():
        entry = manifest['models'][name]
        assert entry['sha256'] == sha256_of(out / entry['file'])
        loaded = load_model(out, name)
        np.testing.assert_array_equal(loaded.model.predict_proba(X), model.predict_proba(X))
        assert loaded.artifact_id == f'{name}@{entry["sha256"][:12]}'
    # same models, same bytes
    again = save_models(fitted, tmp_path / 'm2', {'sample_rate_hz': 50.0})
    assert sha256_of(again / 'elevator.joblib') == sha256_of(out / 'elevator.joblib')


def test_a_tampered_file_is_never_unpickled(tmp_path, models):
    out = save_models(models[0], tmp_path / 'm', {})
    with open(out / 'elevator.joblib', 'ab') as f:
        f.write(b'\0')
    with pytest.raises(ArtifactError, match='sha256 .* does not match the manifest'):
        load_model(out, 'elevator')
    load_model(out, 'isolator')  # the untouched one still loads


def test_the_posterior_file_gives_the_models_posterior_without_a_pickle(tmp_path, models):
    from swift_fdi.core.posterior import load_posterior

    fitted, X = models
    out = save_models(fitted, tmp_path / 'm', {'sample_rate_hz': 50.0})
    for name, model in fitted.items():
        loaded = load_posterior(out, name)
        fast = np.array([loaded.posterior.p1(x) for x in X])
        assert np.abs(fast - model.predict_proba(X)[:, 1]).max() < 1e-9
        assert loaded.artifact_id == load_model(out, name).artifact_id
    with np.load(out / 'elevator.posterior.npz', allow_pickle=False) as z:
        assert set(z.files) >= {'support_vectors', 'dual_coef', 'platt_a'}


@pytest.mark.parametrize('damage', ['append', 'truncate'])
def test_a_damaged_posterior_file_is_refused_by_digest(tmp_path, models, damage):
    from swift_fdi.core.posterior import load_posterior

    out = save_models(models[0], tmp_path / 'm', {})
    path = out / 'isolator.posterior.npz'
    data = path.read_bytes()
    path.write_bytes(data + b'\0' if damage == 'append' else data[: len(data) // 2])
    with pytest.raises(ArtifactError, match='isolator.posterior.npz: sha256'):
        load_posterior(out, 'isolator')
    load_posterior(out, 'elevator')


def test_a_detector_node_with_a_tampered_model_exits_in_one_line(tmp_path, models):
    out = save_models(models[0], tmp_path / 'm', {'sample_rate_hz': 50.0})
    with open(out / 'elevator.posterior.npz', 'ab') as f:
        f.write(b'\0')
    r = subprocess.run(
        [str(BIN / 'svm_detector'), '--ros-args', '-p', f'model_dir:={out}'],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1].startswith('error: ') and 'sha256' in r.stderr


@pytest.mark.parametrize(
    ('change', 'msg'),
    [
        (lambda m: m['versions'].update({'scikit-learn': '0.24.2'}), 'written by scikit-learn'),
        (lambda m: m.update({'features': ['ax_mps2']}), 'models use features'),
        (lambda m: m['models'].pop('elevator'), "lists no model 'elevator'"),
        (lambda m: m.update({'format_version': 99}), 'not a format-1 manifest'),
    ],
)
def test_an_incompatible_manifest_is_refused(tmp_path, models, change, msg):
    out = save_models(models[0], tmp_path / 'm', {})
    manifest = json.loads((out / MANIFEST).read_text())
    change(manifest)
    (out / MANIFEST).write_text(json.dumps(manifest))
    with pytest.raises(ArtifactError, match=msg):
        load_model(out, 'elevator')


def test_missing_or_corrupt_manifest(tmp_path, models):
    with pytest.raises(ArtifactError, match='no manifest'):
        load_model(tmp_path, 'elevator')
    out = save_models(models[0], tmp_path / 'm', {})
    (out / MANIFEST).write_text('{"format_version": 1, "mod')
    with pytest.raises(ArtifactError, match='unreadable manifest'):
        load_model(out, 'elevator')


def test_a_failed_save_leaves_the_old_artifacts(tmp_path, models):
    out = save_models(models[0], tmp_path / 'm', {'run': 1})
    before = sorted(p.name for p in out.iterdir())
    with pytest.raises(ArtifactError, match='unknown model name'):
        save_models({**models[0], 'flap': models[0]['elevator']}, out, {'run': 2})
    assert sorted(p.name for p in out.iterdir()) == before
    assert load_manifest(out)['run'] == 1
    assert [p.name for p in tmp_path.iterdir()] == ['m']  # no scratch folder left behind


# -- the command line ------------------------------------------------------------------------


@pytest.fixture(scope='module')
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp('reproduce')
    r = _run('reproduce', '--out', str(out), '--quick')
    assert r.returncode == 0, r.stderr[-2000:]
    return out


def test_reproduce_quick_writes_every_paper_row(reproduction):
    results = json.loads((reproduction / 'results.json').read_text())
    got = [(r['table'], r['case']) for r in results['rows']]
    assert sorted(got) == sorted(paper_cases())
    for r in results['rows']:
        assert {
            'table',
            'case',
            'cm',
            'f1',
            'cv_error',
            'sigma',
            'C',
            'detection_delay_s',
            'n_test',
        } <= r.keys()
        cm = np.array(r['cm'])
        assert cm.shape == (2, 2) and cm.sum() == r['n_test']
        assert 0.0 <= r['f1'] <= 1.0
    rows = {(r['table'], r['case']): r for r in results['rows']}
    # the paper's headline result holds on our simulator: open-loop elevator LOE is separable
    assert rows[('table3_elevator_untuned', 'loe_50')]['f1'] > 0.99
    # tuning starts from the defaults, so it never ends worse in CV loss
    for loe in ('loe_10', 'loe_15', 'loe_20'):
        tuned = rows[('table5_aileron_tuned', loe)]['cv_error']
        assert tuned <= rows[('table4_aileron_untuned', loe)]['cv_error'] + 1e-12
    causal = {r['case'] for r in results['extra_rows']}
    assert causal == {'untuned_causal_moving_mean', 'tuned_causal_moving_mean'}
    ev = results['flight_level']
    assert {'elevator', 'aileron', 'isolator', 'paper_protocol'} <= ev.keys()
    assert ev['elevator']['nominal_hours'] > 0


def test_reproduce_quick_writes_report_and_figures(reproduction):
    report = (reproduction / 'report.md').read_text()
    for table, _ in paper_cases():
        assert f'## {table}' in report
    assert '## Honest evaluation: unseen flights' in report
    figures = sorted(p.name for p in (reproduction / 'figures').glob('*.png'))
    for name in (
        'fig06_elevator_actual.png',
        'fig10_posterior.png',
        'fig14_bo_aileron15.png',
        'fig17_q_noise.png',
        'fig19_posterior.png',
    ):
        assert name in figures
    assert all((reproduction / 'figures' / f).stat().st_size > 10_000 for f in figures)


def test_train_quick_is_deterministic_and_loadable(tmp_path):
    for d in ('a', 'b'):
        r = _run('train', '--out', str(tmp_path / d), '--quick', '--evaluations', '3')
        assert r.returncode == 0, r.stderr[-2000:]
    a, b = load_manifest(tmp_path / 'a'), load_manifest(tmp_path / 'b')
    for name in ('elevator', 'aileron', 'isolator'):
        assert a['models'][name]['sha256'] == b['models'][name]['sha256']
        m = load_model(tmp_path / 'a', name).model
        assert m.n_features_in_ == 6
    assert a['filter'] == {'kind': 'causal', 'window': 25}
    assert a['sample_rate_hz'] == 50.0
    assert len(a['training']['flights']) == 8
    assert a['evaluation']['elevator']['cm']


def test_tune_one_flight(tmp_path):
    flight = tmp_path / 'f.npz'
    r = subprocess.run(
        [
            str(BIN / 'swift-fdi'),
            'simulate',
            '--out',
            str(flight),
            '--surface',
            'elevator',
            '--duration',
            '30',
            '--at',
            '20',
            '--no-maneuvers',
            '--output-rate',
            '10',
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    r = _run('tune', '--flight', str(flight), '--out', str(tmp_path / 't'), '--evaluations', '4')
    assert r.returncode == 0, r.stderr
    result = json.loads((tmp_path / 't' / 'tuning.json').read_text())
    assert len(result['history']) == 4
    assert (tmp_path / 't' / 'tuning.png').stat().st_size > 10_000


@pytest.mark.parametrize(
    ('args', 'msg'),
    [
        (('tune', '--flight', 'missing.npz', '--out', 'x'), 'missing.npz'),
        (('tune', '--flight', 'bad.npz', '--out', 'x'), 'bad.npz: not a swift_sim flight file'),
    ],
)
def test_cli_errors_are_one_line(tmp_path, args, msg):
    (tmp_path / 'bad.npz').write_bytes(b'not a flight')
    r = subprocess.run(
        [str(BIN / 'swift-fdi'), *args], capture_output=True, text=True, cwd=tmp_path
    )
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and 'error' in lines[0] and msg in lines[0]
