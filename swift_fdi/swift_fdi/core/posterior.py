"""The per-sample posterior of a fitted SVM as plain arrays, and the light artifact that holds
them: what the monitor nodes load.

A fitted :class:`swift_fdi.learn.svm.SVMClassifier` reduces to a scaler, support vectors, dual
coefficients, intercept, gamma and Platt's sigmoid. :class:`FastPosterior` evaluates them for
one sample in microseconds (equal to scikit-learn's ``predict_proba`` to 1e-13) and saves
them as ``<name>.posterior.npz`` beside the joblib file, with its own sha256 in the manifest.
A node loads that file with ``allow_pickle=False``: no pickle is ever unpickled in flight,
and neither scikit-learn, joblib nor numba is imported, so a monitor node holds 70 MB
instead of 260.
"""

from __future__ import annotations

from dataclasses import dataclass
import hashlib
import json
from pathlib import Path

import numpy as np
from swift_msgs_py.names import FEATURE_SETS, IMU_CHANNELS

from swift_fdi.core.monitor import PERSISTENCE, THRESHOLD

#: The models shipped with the package (written by ``make models``), what the nodes load by
#: default.
SHIPPED_MODEL_DIR = Path(__file__).resolve().parents[1] / 'models'
#: The shipped models of each feature set (``swift-fdi train --features innovation`` writes
#: the residual ones; ``make models`` both).
SHIPPED_MODEL_DIRS: dict[str, Path] = {
    'imu': SHIPPED_MODEL_DIR,
    'innovation': SHIPPED_MODEL_DIR.parent / 'residual_models',
}
MANIFEST = 'manifest.json'
FORMAT_VERSION = 1
#: The features of the paper's models, in order (the IMU channels, body FRD, SI units); a
#: manifest's ``feature_set`` may name another of :data:`FEATURE_SETS` (as many features).
FEATURES: tuple[str, ...] = IMU_CHANNELS
_ARRAYS = ('mean', 'scale', 'support_vectors', 'dual_coef', 'classes')
_SCALARS = ('intercept', 'gamma', 'platt_a', 'platt_b')


class ArtifactError(ValueError):
    """A model folder, manifest or model file that must not be used, and why."""


def sha256_of(path: str | Path) -> str:
    """Hex sha256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, 'rb') as f:
        for block in iter(lambda: f.read(1 << 20), b''):
            h.update(block)
    return h.hexdigest()


def load_manifest(model_dir: str | Path) -> dict:
    """The manifest of ``model_dir``, or ArtifactError naming what is wrong with it."""
    path = Path(model_dir) / MANIFEST
    try:
        manifest = json.loads(path.read_text())
    except FileNotFoundError:
        raise ArtifactError(f'{path}: no manifest; train models with swift-fdi train') from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ArtifactError(f'{path}: unreadable manifest ({e})') from None
    if not isinstance(manifest, dict) or manifest.get('format_version') != FORMAT_VERSION:
        raise ArtifactError(f'{path}: not a format-{FORMAT_VERSION} manifest')
    feature_set = manifest.get('feature_set', 'imu')  # manifests before feature sets: imu
    if feature_set not in FEATURE_SETS:
        raise ArtifactError(
            f'{path}: models take feature set {feature_set!r}, this code knows '
            f'{", ".join(FEATURE_SETS)}'
        )
    if manifest.get('features') != list(FEATURE_SETS[feature_set]):
        raise ArtifactError(
            f'{path}: models use features {manifest.get("features")}, this code '
            f'{list(FEATURE_SETS[feature_set])} for feature set {feature_set!r}'
        )
    return manifest


def model_entry(model_dir: str | Path, name: str) -> tuple[dict, dict]:
    """(manifest, entry of model ``name``) of ``model_dir``; ArtifactError when it has none."""
    manifest = load_manifest(model_dir)
    entry = manifest.get('models', {}).get(name)
    if not isinstance(entry, dict) or 'sha256' not in entry:
        raise ArtifactError(f'{model_dir}: the manifest lists no model {name!r}')
    return manifest, entry


def artifact_id(name: str, entry: dict) -> str:
    """``name@sha256-prefix`` of the model file: what the monitors report as their ``model``."""
    return f'{name}@{entry["sha256"][:12]}'


def verified_file(model_dir: str | Path, entry: dict, file_key: str, sha_key: str) -> Path:
    """The file a manifest entry names, after checking its sha256; ArtifactError if not."""
    path = Path(model_dir) / str(entry.get(file_key, ''))
    if file_key not in entry or path.name != entry[file_key] or not path.is_file():
        raise ArtifactError(f'{path}: model file missing')
    digest = sha256_of(path)
    if digest != entry.get(sha_key):
        raise ArtifactError(
            f'{path}: sha256 {digest[:12]}... does not match the manifest '
            f'({str(entry.get(sha_key))[:12]}...); refusing to load it'
        )
    return path


class FastPosterior:
    """A fitted :class:`~swift_fdi.learn.svm.SVMClassifier` as arrays: scaler, support vectors,
    dual coefficients, intercept, gamma and the sigmoid ``P(classes[1]) = 1 / (1 + exp(a f + b))``.
    :meth:`p1` evaluates one sample in a few vectorised numpy operations (15-30 us for
    700-1,300 support vectors: numba's loop is twice as fast, but a node importing numba and
    its LLVM holds 120 MB more)."""

    def __init__(
        self,
        mean: np.ndarray,
        scale: np.ndarray,
        support_vectors: np.ndarray,
        dual_coef: np.ndarray,
        intercept: float,
        gamma: float,
        platt_a: float,
        platt_b: float,
        classes: np.ndarray,
    ) -> None:
        self.mean = np.ascontiguousarray(mean, dtype=float)
        self.scale = np.ascontiguousarray(scale, dtype=float)
        self.support_vectors = np.ascontiguousarray(support_vectors, dtype=float)
        self.dual_coef = np.ascontiguousarray(dual_coef, dtype=float)
        self.intercept = intercept
        self.gamma = gamma
        self.platt_a = platt_a
        self.platt_b = platt_b
        self.classes = np.asarray(classes)
        self.n_features = len(self.mean)

    def p1(self, x: np.ndarray) -> float:
        """Posterior of ``classes[1]`` (a fault, or the aileron) for one finite sample."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_features,):
            raise ValueError(f'sample must have shape ({self.n_features},), got {x.shape}')
        z = (x - self.mean) / self.scale
        d = self.support_vectors - z
        f = self.intercept + self.dual_coef @ np.exp(-self.gamma * np.einsum('ij,ij->i', d, d))
        return float(1.0 / (1.0 + np.exp(self.platt_a * f + self.platt_b)))

    def p1_batch(self, X: np.ndarray, chunk: int = 1024) -> np.ndarray:
        """:meth:`p1` of every row of ``X`` (n, n_features) at once, for the offline replay:
        the squared distances as ``|sv|^2 - 2 z.sv + |z|^2`` (matrix products, ten times
        faster than one row at a time; equal to :meth:`p1` to about 1e-12)."""
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.n_features:
            raise ValueError(f'samples must have shape (n, {self.n_features}), got {X.shape}')
        sv = self.support_vectors
        sv2 = np.einsum('ij,ij->i', sv, sv)
        out = np.empty(len(X))
        for i in range(0, len(X), chunk):
            z = (X[i : i + chunk] - self.mean) / self.scale
            k = z @ sv.T  # becomes the kernel in place: -gamma * |sv - z|^2, then exp
            k *= -2.0
            k += sv2
            k += np.einsum('ij,ij->i', z, z)[:, None]
            np.maximum(k, 0.0, out=k)
            k *= -self.gamma
            np.exp(k, out=k)
            f = self.intercept + k @ self.dual_coef
            out[i : i + chunk] = 1.0 / (1.0 + np.exp(self.platt_a * f + self.platt_b))
        return out

    def save(self, path: str | Path) -> Path:
        """Write the arrays as one ``.npz`` (no pickle)."""
        path = Path(path)
        arrays = {k: getattr(self, k) for k in _ARRAYS}
        scalars = {k: np.array(float(getattr(self, k))) for k in _SCALARS}
        with open(path, 'wb') as f:
            np.savez(f, **arrays, **scalars)
        return path

    @classmethod
    def load(cls, path: str | Path) -> FastPosterior:
        """Read :meth:`save`'s file; ArtifactError when it is not one."""
        try:
            with np.load(path, allow_pickle=False) as z:
                kw = {k: z[k] for k in _ARRAYS} | {k: float(z[k]) for k in _SCALARS}
        except (OSError, KeyError, ValueError) as e:
            raise ArtifactError(f'{path}: not a posterior file ({e})') from None
        post = cls(**kw)
        n_sv = len(post.dual_coef)
        if post.support_vectors.shape != (n_sv, len(FEATURES)) or post.mean.shape != (
            len(FEATURES),
        ):
            raise ArtifactError(f'{path}: arrays of the wrong shape for {len(FEATURES)} features')
        return post


@dataclass
class LoadedPosterior:
    """A verified posterior, its manifest entry and the whole manifest."""

    name: str
    posterior: FastPosterior
    entry: dict
    manifest: dict

    @property
    def artifact_id(self) -> str:
        """The id of the model it was cut from (:func:`artifact_id`)."""
        return artifact_id(self.name, self.entry)

    @property
    def feature_set(self) -> str:
        """What the model classifies: ``imu`` (the filtered IMU) or ``innovation``."""
        return self.manifest.get('feature_set', 'imu')

    def alarm_rule(self, turbulence: str) -> tuple[float, int]:
        """(threshold on P(fault), persistence in samples) of a detector in flights of the
        expected ``turbulence`` level: the rule its manifest's ``alarm`` entry was calibrated
        to for that level (``swift-fdi calibrate-alarm``), the paper's 0.7 and 25 samples
        for a model without one."""
        return alarm_rule_of(self.entry, turbulence)

    def alarm_rule_shortfall(self, turbulence: str) -> str | None:
        """Why the model's alarm rule for ``turbulence`` does not meet its false-alarm
        budget, as its manifest records (None: it does, or the model has no such record)."""
        alarm = self.entry.get('alarm') or {}
        rule = alarm.get('by_turbulence', {}).get(turbulence, {})
        if rule.get('meets_budget', True):
            return None
        c = rule.get('calibration', {})
        return (
            f'its alarm rule for {turbulence!r} turbulence does not meet the false-alarm budget '
            f'of {alarm.get("budget_per_hour")}/h: {c.get("false_alarms")} false alarms in '
            f'{c.get("hours")} calibration flight-hours (95 % upper '
            f'{c.get("fa_per_hour_upper95", float("nan")):.2f}/h)'
        )


def alarm_rule_of(entry: dict, turbulence: str) -> tuple[float, int]:
    """The ``alarm`` rule of a manifest entry for ``turbulence`` (see
    :meth:`LoadedPosterior.alarm_rule`); ArtifactError naming what is wrong."""
    rules = alarm_rules_of(entry)
    if rules is None:
        return THRESHOLD, PERSISTENCE
    if turbulence not in rules:
        raise ArtifactError(
            f'manifest alarm rule: none for {turbulence!r} turbulence (it has {sorted(rules)})'
        )
    return rules[turbulence]


def alarm_rules_of(entry: dict) -> dict[str, tuple[float, int]] | None:
    """Every turbulence level's (threshold, persistence) of a manifest entry's ``alarm``
    (None: it has none); ArtifactError naming what is wrong with one no detector can run."""
    alarm = entry.get('alarm')
    if alarm is None:
        return None
    levels = alarm.get('by_turbulence') if isinstance(alarm, dict) else None
    if not isinstance(levels, dict) or not levels:
        raise ArtifactError(
            f'manifest alarm rule {alarm!r}: needs by_turbulence, a rule per level'
        )
    rules = {}
    for level, rule in levels.items():
        try:
            thr, n = rule['threshold'], rule['persistence_samples']
        except (TypeError, KeyError):
            raise ArtifactError(
                f'manifest alarm rule for {level!r} turbulence {rule!r}: needs threshold and '
                'persistence_samples'
            ) from None
        ok_thr = isinstance(thr, float | int) and not isinstance(thr, bool) and 0.0 < thr < 1.0
        ok_n = isinstance(n, int) and not isinstance(n, bool) and n >= 1
        if not (ok_thr and ok_n):
            raise ArtifactError(
                f'manifest alarm rule for {level!r} turbulence: threshold {thr!r} must be in '
                f'(0, 1) and persistence_samples {n!r} a whole number >= 1'
            )
        rules[level] = (float(thr), int(n))
    return rules


def load_posterior(model_dir: str | Path, name: str) -> LoadedPosterior:
    """Model ``name``'s posterior from ``model_dir`` after checking manifest and digest (and
    its alarm rule, if it has one)."""
    manifest, entry = model_entry(model_dir, name)
    path = verified_file(model_dir, entry, 'posterior_file', 'posterior_sha256')
    alarm_rules_of(entry)
    return LoadedPosterior(name, FastPosterior.load(path), entry, manifest)
