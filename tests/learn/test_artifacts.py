"""Model artifacts: digests, versions, atomic writes; nothing is unpickled unchecked."""

import json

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


@pytest.mark.parametrize(
    ('change', 'msg'),
    [
        (lambda m: m['versions'].update({'scikit-learn': '0.24.2'}), 'written by scikit-learn'),
        (lambda m: m.update({'features': ['ax_mps2']}), 'models use features'),
        (lambda m: m['models'].pop('elevator'), "lists no model 'elevator'"),
        (lambda m: m.update({'format_version': 99}), 'not a format-1 manifest'),
        (lambda m: m.update({'feature_set': 'lidar'}), "feature set 'lidar'"),
        (lambda m: m.update({'feature_set': 'innovation'}), "for feature set 'innovation'"),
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


def test_the_manifest_records_the_feature_set_and_the_loaded_model_says_it(tmp_path, models):
    """Residual models name their features (the normalised innovations), a model loaded
    from them says so, and a feature set the code does not know is never written."""
    from swift_fdi.core.posterior import load_posterior
    from swift_msgs_py.names import INNOVATION_CHANNELS

    out = save_models(models[0], tmp_path / 'r', {}, feature_set='innovation')
    manifest = load_manifest(out)
    assert manifest['feature_set'] == 'innovation'
    assert manifest['features'] == list(INNOVATION_CHANNELS)
    assert load_posterior(out, 'elevator').feature_set == 'innovation'
    assert load_posterior(save_models(models[0], tmp_path / 'i', {}), 'elevator').feature_set == (
        'imu'
    )
    with pytest.raises(ArtifactError, match="unknown feature set 'lidar'"):
        save_models(models[0], tmp_path / 'x', {}, feature_set='lidar')
    assert not (tmp_path / 'x').exists()
