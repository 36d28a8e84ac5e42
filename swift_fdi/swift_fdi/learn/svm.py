"""The paper's classifier: a standardised RBF SVM with Platt-scaled posterior probabilities.

MATLAB's ``fitcsvm(..., 'KernelFunction', 'gaussian', 'KernelScale', sigma, 'BoxConstraint', C,
'Standardize', true)`` followed by ``fitSVMPosterior`` is, in scikit-learn,
``Pipeline(StandardScaler, CalibratedClassifierCV(SVC(gamma=1/sigma^2, C), method='sigmoid',
ensemble=False))``: one SVM fitted on all the data and a sigmoid fitted on out-of-fold scores.
:class:`SVMClassifier` wraps that in one estimator whose hyperparameters are the paper's sigma
and C. :class:`FastPosterior` evaluates a fitted model on one sample at a time without
scikit-learn's per-call overhead (what the online monitors need); it gives the same posterior
to rounding.
"""

from __future__ import annotations

import warnings

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.calibration import CalibratedClassifierCV
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import GroupKFold, StratifiedKFold, cross_val_predict
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from swift_fdi.core.posterior import FastPosterior

#: libsvm iteration budget per fit. MATLAB's fitcsvm stops at 1e6 iterations; on the
#: non-separable aileron data an unbounded solve at large C takes 2M iterations (10 s), and
#: stopping at 1e5 changed test accuracy by < 0.01 in our measurements, at 10x less time.
MAX_ITER = 100_000
#: Folds of the out-of-fold scores the sigmoid is fitted on (fitSVMPosterior uses 10).
CALIBRATION_FOLDS = 5
#: libsvm kernel cache, MB: holds the whole kernel matrix of a 3,000-sample flight.
CACHE_MB = 500


def svm(sigma: float, C: float, max_iter: int = MAX_ITER) -> SVC:
    """The RBF SVM with MATLAB's kernel scale ``sigma``: k(x, z) = exp(-||(x - z)/sigma||^2)."""
    if not (np.isfinite(sigma) and sigma > 0 and np.isfinite(C) and C > 0):
        raise ValueError(f'sigma and C must be finite and > 0, got sigma={sigma}, C={C}')
    return SVC(kernel='rbf', gamma=1.0 / sigma**2, C=C, max_iter=max_iter, cache_size=CACHE_MB)


def check_labelled(X: np.ndarray, y: np.ndarray, min_per_class: int = 2) -> tuple:
    """``(X, y)`` as arrays, or a ValueError naming the problem: shapes, NaN/Inf, one class,
    too few samples of a class."""
    X = np.asarray(X, dtype=float)
    y = np.asarray(y)
    if X.ndim != 2 or len(X) == 0:
        raise ValueError(f'X must be a non-empty 2-D array (samples, features), got {X.shape}')
    if y.shape != (len(X),):
        raise ValueError(f'y must have shape ({len(X)},) to match X, got {y.shape}')
    if not np.isfinite(X).all():
        rows = np.flatnonzero(~np.isfinite(X).all(axis=1))
        raise ValueError(f'X contains NaN/Inf in {len(rows)} rows (first row {rows[0]})')
    classes, counts = np.unique(y, return_counts=True)
    if len(classes) != 2:
        raise ValueError(
            f'training needs exactly two classes, got {len(classes)} ({classes.tolist()})'
        )
    if counts.min() < min_per_class:
        raise ValueError(
            f'too few samples: class {classes[counts.argmin()]!r} has {counts.min()}, '
            f'need at least {min_per_class}'
        )
    return X, y


class SVMClassifier(ClassifierMixin, BaseEstimator):
    """Standardised RBF SVM with Platt posteriors; hyperparameters as MATLAB's.

    Parameters: ``sigma`` kernel scale (in standardised feature units), ``C`` box constraint,
    ``calibration_folds`` for the sigmoid, ``max_iter`` the solver budget, ``random_state``
    for the calibration folds. Fitted: ``pipeline_``, ``classes_``, ``n_features_in_``,
    ``n_support_``, ``converged_`` (false if libsvm stopped at ``max_iter``).
    """

    def __init__(
        self,
        sigma: float = 1.0,
        C: float = 1.0,
        calibration_folds: int = CALIBRATION_FOLDS,
        max_iter: int = MAX_ITER,
        random_state: int = 0,
    ) -> None:
        self.sigma = sigma
        self.C = C
        self.calibration_folds = calibration_folds
        self.max_iter = max_iter
        self.random_state = random_state

    def fit(self, X: np.ndarray, y: np.ndarray) -> SVMClassifier:
        """Fit scaler, SVM and sigmoid on ``X`` (n, features) and labels ``y`` (two classes)."""
        X, y = check_labelled(X, y, min_per_class=self.calibration_folds)
        folds = StratifiedKFold(
            self.calibration_folds, shuffle=True, random_state=self.random_state
        )
        calibrated = CalibratedClassifierCV(
            svm(self.sigma, self.C, self.max_iter), method='sigmoid', ensemble=False, cv=folds
        )
        self.pipeline_ = Pipeline([('scale', StandardScaler()), ('svm', calibrated)])
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter('always', ConvergenceWarning)
            self.pipeline_.fit(X, y)
        self.converged_ = not any(issubclass(w.category, ConvergenceWarning) for w in caught)
        self.classes_ = self.pipeline_.classes_
        self.n_features_in_ = X.shape[1]
        self.n_support_ = int(self._svc.n_support_.sum())
        return self

    @property
    def _svc(self) -> SVC:
        return self.pipeline_[-1].calibrated_classifiers_[0].estimator

    def _check(self, X: np.ndarray) -> np.ndarray:
        if not hasattr(self, 'pipeline_'):
            raise ValueError('this SVMClassifier is not fitted yet: call fit first')
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.n_features_in_:
            raise ValueError(
                f'model expects samples of {self.n_features_in_} features, got shape {X.shape}'
            )
        if not np.isfinite(X).all():
            raise ValueError('X contains NaN/Inf')
        return X

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        """Posterior probability of each class (n, 2), columns in ``classes_`` order."""
        X = self._check(X)
        return self.pipeline_.predict_proba(X)

    def predict(self, X: np.ndarray) -> np.ndarray:
        """The class of higher posterior."""
        proba = self.predict_proba(X)
        return self.classes_[np.argmax(proba, axis=1)]

    def decision_function(self, X: np.ndarray) -> np.ndarray:
        """The SVM score (> 0 towards ``classes_[1]``), before the sigmoid."""
        X = self._check(X)
        return self._svc.decision_function(self.pipeline_[0].transform(X))

    def fast_posterior(self) -> FastPosterior:
        """The fitted model as plain arrays for per-sample evaluation."""
        scaler = self.pipeline_[0]
        svc = self._svc
        calibrator = self.pipeline_[-1].calibrated_classifiers_[0].calibrators[0]
        return FastPosterior(
            mean=scaler.mean_,
            scale=scaler.scale_,
            support_vectors=svc.support_vectors_,
            dual_coef=svc.dual_coef_[0],
            intercept=float(svc.intercept_[0]),
            gamma=float(svc._gamma),
            platt_a=float(calibrator.a_),
            platt_b=float(calibrator.b_),
            classes=self.classes_,
        )


def kfold_loss(
    X: np.ndarray,
    y: np.ndarray,
    sigma: float,
    C: float,
    groups: np.ndarray | None = None,
    n_splits: int = 10,
    seed: int = 0,
    n_jobs: int | None = None,
) -> float:
    """MATLAB ``kfoldLoss``: the share of samples misclassified by an SVM trained without
    their fold (scaler refitted in each fold). With ``groups`` the folds are whole flights
    (GroupKFold, at most one fold per flight), so no flight is in both sides of a split."""
    X, y = check_labelled(X, y, min_per_class=2)
    model = Pipeline([('scale', StandardScaler()), ('svm', svm(sigma, C))])
    if groups is None:
        folds = StratifiedKFold(n_splits, shuffle=True, random_state=seed)
    else:
        n_groups = len(np.unique(groups))
        if n_groups < 2:
            raise ValueError('grouped cross-validation needs at least two flights')
        folds = GroupKFold(min(n_splits, n_groups))
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        pred = cross_val_predict(model, X, y, cv=folds, groups=groups, n_jobs=n_jobs)
    return float(np.mean(pred != y))
