"""Model artifacts: the three monitors' joblib files and the ``manifest.json`` that vouches
for them.

Loading a joblib file is unpickling it, which runs code: :func:`load_model` opens only a file
whose sha256 matches the manifest, written by the same scikit-learn version, whose features
match ours. :func:`save_models` writes into a scratch folder and swaps it in whole, so a
failure leaves either the old artifacts or the new ones, never a mix.
"""

from __future__ import annotations

from dataclasses import dataclass
import json
import os
from pathlib import Path
import platform
import shutil
import tempfile

import joblib
import numpy as np
import scipy
import sklearn
from swift_msgs_py.names import FEATURE_SETS, INNOVATION_CHANNELS

from swift_fdi.core.posterior import (  # noqa: F401 - the artifact API, re-exported
    FORMAT_VERSION,
    MANIFEST,
    SHIPPED_MODEL_DIR,
    ArtifactError,
    alarm_rules_of,
    artifact_id,
    load_manifest,
    model_entry,
    sha256_of,
    verified_file,
)
from swift_fdi.learn.features import FEATURE_FRAME, FEATURE_UNITS, FEATURES
from swift_fdi.learn.svm import SVMClassifier

#: The innovation features' unit: standard deviations of the innovation.
INNOVATION_UNITS: dict[str, str] = dict.fromkeys(INNOVATION_CHANNELS, '1 (innovation sd)')

#: What label 1 means for each model (label 0 is nominal, or the elevator for the isolator).
CLASS_MEANING: dict[str, list[str]] = {
    'elevator': ['nominal', 'elevator fault'],
    'aileron': ['nominal', 'aileron fault'],
    'isolator': ['elevator fault', 'aileron fault'],
}


def library_versions() -> dict[str, str]:
    """Versions that decide whether a pickle can be trusted to load and behave the same."""
    return {
        'python': platform.python_version(),
        'scikit-learn': sklearn.__version__,
        'numpy': np.__version__,
        'scipy': scipy.__version__,
        'joblib': joblib.__version__,
    }


def save_models(
    models: dict[str, SVMClassifier],
    out_dir: str | Path,
    info: dict,
    feature_set: str = 'imu',
    alarm_rules: dict[str, dict] | None = None,
) -> Path:
    """Write ``<name>.joblib`` for each model and the manifest (``info`` adds the filter,
    sample rate, training data and evaluation) into ``out_dir``, replacing it whole; the
    models take ``feature_set`` (a key of :data:`swift_msgs_py.names.FEATURE_SETS`), the
    detectors named in ``alarm_rules`` that alarm rule
    (:func:`swift_fdi.learn.alarm_rule.calibrate_detectors`)."""
    if feature_set not in FEATURE_SETS:
        raise ArtifactError(f'unknown feature set {feature_set!r}, expected {list(FEATURE_SETS)}')
    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f'.{out.name}.', dir=out.parent))
    try:
        entries = {}
        for name, model in models.items():
            if name not in CLASS_MEANING:
                raise ArtifactError(f'unknown model name {name!r}, expected {list(CLASS_MEANING)}')
            file, post = f'{name}.joblib', f'{name}.posterior.npz'
            joblib.dump(model, tmp / file)
            model.fast_posterior().save(tmp / post)
            entries[name] = {
                'file': file,
                'sha256': sha256_of(tmp / file),
                'posterior_file': post,
                'posterior_sha256': sha256_of(tmp / post),
                'sigma': float(model.sigma),
                'C': float(model.C),
                'classes': [int(c) for c in model.classes_],
                'class_meaning': CLASS_MEANING[name],
                'n_support': model.n_support_,
                'converged': model.converged_,
            }
            if alarm_rules and name in alarm_rules:
                entries[name]['alarm'] = alarm_rules[name]
                alarm_rules_of(entries[name])
        manifest = {
            'format_version': FORMAT_VERSION,
            'models': entries,
            'feature_set': feature_set,
            'features': list(FEATURE_SETS[feature_set]),
            'feature_units': FEATURE_UNITS if feature_set == 'imu' else INNOVATION_UNITS,
            'frame': FEATURE_FRAME,
            'versions': library_versions(),
            **info,
        }
        (tmp / MANIFEST).write_text(json.dumps(manifest, indent=1, sort_keys=True) + '\n')
        old = None
        if out.exists():
            old = out.with_name(f'.{out.name}.old')
            if old.exists():
                shutil.rmtree(old)
            os.replace(out, old)
        os.replace(tmp, out)
        if old is not None:
            shutil.rmtree(old)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def write_alarm_rules(model_dir: str | Path, rules: dict[str, dict]) -> Path:
    """Set the ``alarm`` entry of each detector in ``rules`` in ``model_dir``'s manifest
    (the models and their digests unchanged); the manifest is replaced whole or not at all."""
    path = Path(model_dir) / MANIFEST
    manifest = load_manifest(model_dir)
    for name, rule in rules.items():
        entry = manifest.get('models', {}).get(name)
        if not isinstance(entry, dict):
            raise ArtifactError(f'{model_dir}: the manifest lists no model {name!r}')
        alarm_rules_of({'alarm': rule})
        entry['alarm'] = rule
    tmp = path.with_name(f'.{MANIFEST}.tmp')
    tmp.write_text(json.dumps(manifest, indent=1, sort_keys=True) + '\n')
    os.replace(tmp, path)
    return path


@dataclass
class LoadedModel:
    """A verified model, its manifest entry and the whole manifest."""

    name: str
    model: SVMClassifier
    entry: dict
    manifest: dict

    @property
    def artifact_id(self) -> str:
        """``name@sha256-prefix``, what the monitors report as their ``model``."""
        return artifact_id(self.name, self.entry)


def load_model(model_dir: str | Path, name: str) -> LoadedModel:
    """Model ``name`` of ``model_dir`` after checking digest, versions and features."""
    manifest, entry = model_entry(model_dir, name)
    path = verified_file(model_dir, entry, 'file', 'sha256')  # before unpickling it
    want = manifest.get('versions', {}).get('scikit-learn')
    if want != sklearn.__version__:
        raise ArtifactError(
            f'{path}: written by scikit-learn {want}, this is {sklearn.__version__}; retrain '
            'with swift-fdi train'
        )
    try:
        model = joblib.load(path)
    except Exception as e:  # noqa: BLE001 - any unpickling failure is a bad artifact
        raise ArtifactError(f'{path}: cannot load ({type(e).__name__}: {e})') from None
    if not isinstance(model, SVMClassifier) or getattr(model, 'n_features_in_', None) != len(
        FEATURES
    ):
        raise ArtifactError(f'{path}: not a fitted {len(FEATURES)}-feature SVMClassifier')
    return LoadedModel(name, model, entry, manifest)
